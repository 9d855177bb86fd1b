//! Between the simulator's types and the network's numbers: waypoints to
//! label vectors and back, and rgb8 images to the network's input (channels
//! first, values in [0, 1]).

use crate::architecture::coords;
use crate::PerceptionError;
use oil_core::{VehicleKind, Waypoint, Waypoints, NUM_WAYPOINTS};

/// The label vector of `waypoints`: (x, y) or (x, y, z) per waypoint, metres.
pub fn label(vehicle: VehicleKind, waypoints: &Waypoints) -> Vec<f32> {
    let c = coords(vehicle);
    waypoints.0.iter().flat_map(|w| [w.x, w.y, w.z].into_iter().take(c)).collect()
}

/// Waypoints from a network output (the car's z is 0).
pub fn waypoints(vehicle: VehicleKind, out: &[f32]) -> Result<Waypoints, PerceptionError> {
    let c = coords(vehicle);
    if out.len() != NUM_WAYPOINTS * c || out.iter().any(|v| !v.is_finite()) {
        return Err(PerceptionError::Onnx(format!(
            "the network gave {} values ({}finite); a {vehicle} needs {} finite values",
            out.len(),
            if out.iter().all(|v| v.is_finite()) { "" } else { "not all " },
            NUM_WAYPOINTS * c
        )));
    }
    let mut w = Waypoints::default();
    for (i, p) in out.chunks(c).enumerate() {
        w.0[i] = Waypoint { x: p[0], y: p[1], z: if c == 3 { p[2] } else { 0.0 } };
    }
    Ok(w)
}

/// Distance between each predicted waypoint and the true one, metres: in
/// (x, y) for the car, (x, y, z) for the UAV — the coordinates the network regresses.
pub fn waypoint_errors(vehicle: VehicleKind, predicted: &Waypoints, truth: &Waypoints) -> [f64; NUM_WAYPOINTS] {
    let three = coords(vehicle) == 3;
    let mut e = [0.0; NUM_WAYPOINTS];
    for (k, (p, g)) in predicted.0.iter().zip(&truth.0).enumerate() {
        let dz = if three { p.z - g.z } else { 0.0 };
        e[k] = (((p.x - g.x).powi(2) + (p.y - g.y).powi(2) + dz.powi(2)) as f64).sqrt();
    }
    e
}

/// An rgb8 image (row-major, 3 bytes per pixel) as the network's input.
pub fn image_input(rgb: &[u8], height: usize, width: usize, out: &mut Vec<f32>) -> Result<(), PerceptionError> {
    if rgb.len() != height * width * 3 {
        return Err(PerceptionError::Image(format!(
            "{} bytes for a {height}x{width} rgb8 image (needs {})",
            rgb.len(),
            height * width * 3
        )));
    }
    let plane = height * width;
    let start = out.len();
    out.resize(start + 3 * plane, 0.0);
    for (i, px) in rgb.chunks_exact(3).enumerate() {
        for c in 0..3 {
            out[start + c * plane + i] = px[c] as f32 / 255.0;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_round_trip_and_images_go_channels_first() {
        let mut w = Waypoints::default();
        for i in 0..NUM_WAYPOINTS {
            w.0[i] = Waypoint { x: i as f32, y: -(i as f32), z: 0.5 };
        }
        let l = label(VehicleKind::Car, &w);
        assert_eq!(l.len(), 10);
        let back = waypoints(VehicleKind::Car, &l).unwrap();
        assert_eq!(back.0[3].x, 3.0);
        assert_eq!(back.0[3].z, 0.0);
        assert_eq!(waypoints(VehicleKind::Uav, &label(VehicleKind::Uav, &w)).unwrap(), w);
        assert!(waypoints(VehicleKind::Car, &[0.0; 9]).is_err());
        assert!(waypoints(VehicleKind::Car, &[f32::NAN; 10]).is_err());
        let mut x = Vec::new();
        image_input(&[255, 0, 51, 0, 255, 0], 1, 2, &mut x).unwrap();
        assert_eq!(x, vec![1.0, 0.0, 0.0, 1.0, 0.2, 0.0]);
        assert!(image_input(&[0; 5], 1, 2, &mut x).is_err());
        let mut off = w;
        off.0[1].y += 3.0;
        off.0[1].x += 4.0;
        off.0[2].z += 1.0;
        assert_eq!(waypoint_errors(VehicleKind::Car, &off, &w), [0.0, 5.0, 0.0, 0.0, 0.0]);
        assert_eq!(waypoint_errors(VehicleKind::Uav, &off, &w), [0.0, 5.0, 1.0, 0.0, 0.0]);
    }
}
