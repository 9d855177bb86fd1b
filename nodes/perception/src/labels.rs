//! Between the simulator's types and the network's numbers: waypoints to
//! label vectors and back, the scale the network learns them in, and rgb8
//! images to the network's input (channels first, values in [0, 1]).

use crate::architecture::{coords, LABEL_SCALE_M};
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

/// The units the network learns each label value in: it regresses
/// `(label - mean) / std` per value, and the exported model undoes that in
/// its last layer, so the file gives metres.
///
/// Standardised per value ([`LabelScale::fit`]), every waypoint coordinate
/// weighs in the L2 loss by its own spread: the first waypoint's lateral
/// offset (spread about 1 m) counts as much as the fifth's (about 5 m), where
/// in metres the far waypoints' larger errors drown the near ones, which are
/// what a controller steers by. [`LabelScale::uniform`] is one scale for all
/// values, the plain L2 loss in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelScale {
    /// Per output, the value subtracted.
    pub mean: Vec<f32>,
    /// Per output, the divisor (positive).
    pub std: Vec<f32>,
}

/// The smallest spread a standardised value is divided by, metres.
pub const MIN_LABEL_STD_M: f32 = 0.05;

impl LabelScale {
    /// Zero mean and `LABEL_SCALE_M` for each of `outputs` values.
    pub fn uniform(outputs: usize) -> LabelScale {
        LabelScale { mean: vec![0.0; outputs], std: vec![LABEL_SCALE_M; outputs] }
    }

    /// The mean and standard deviation (at least [`MIN_LABEL_STD_M`]) of
    /// each value over `labels`, `outputs` values per sample.
    pub fn fit(labels: &[f32], outputs: usize) -> Result<LabelScale, PerceptionError> {
        let n = labels.len() / outputs.max(1);
        if outputs == 0 || n == 0 || labels.len() != n * outputs || labels.iter().any(|v| !v.is_finite()) {
            return Err(PerceptionError::Dataset(format!("cannot fit a label scale to {} values in samples of {outputs}", labels.len())));
        }
        let mut mean = vec![0.0f64; outputs];
        for row in labels.chunks_exact(outputs) {
            mean.iter_mut().zip(row).for_each(|(m, v)| *m += *v as f64);
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut var = vec![0.0f64; outputs];
        for row in labels.chunks_exact(outputs) {
            var.iter_mut().zip(row).zip(&mean).for_each(|((s, v), m)| *s += (*v as f64 - m).powi(2));
        }
        Ok(LabelScale {
            mean: mean.iter().map(|m| *m as f32).collect(),
            std: var.iter().map(|s| ((s / n as f64).sqrt() as f32).max(MIN_LABEL_STD_M)).collect(),
        })
    }

    /// Values per sample.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// True for a scale of no values.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Labels (metres) to the network's units, in place.
    pub fn normalise(&self, y: &mut [f32]) {
        for row in y.chunks_exact_mut(self.len().max(1)) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
                *v = (*v - m) / s;
            }
        }
    }

    /// The network's units back to metres, in place.
    pub fn denormalise(&self, y: &mut [f32]) {
        for row in y.chunks_exact_mut(self.len().max(1)) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
                *v = *v * s + m;
            }
        }
    }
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

    #[test]
    fn a_fitted_scale_standardises_each_value_and_undoes_it() {
        // Two values per sample: one spread over [0, 4] around 2, one constant.
        let labels = [0.0, 7.0, 4.0, 7.0, 2.0, 7.0, 2.0, 7.0];
        let s = LabelScale::fit(&labels, 2).unwrap();
        assert_eq!(s.mean, vec![2.0, 7.0]);
        assert!((s.std[0] - 2f32.sqrt()).abs() < 1e-6, "{:?}", s.std);
        assert_eq!(s.std[1], MIN_LABEL_STD_M, "a constant value is not divided by zero");
        let mut y = labels.to_vec();
        s.normalise(&mut y);
        assert!((y[0] + 2f32.sqrt()).abs() < 1e-6 && y[1] == 0.0, "{y:?}");
        s.denormalise(&mut y);
        assert!(y.iter().zip(&labels).all(|(a, b)| (a - b).abs() < 1e-6), "{y:?}");
        let mut u = vec![10.0, -5.0];
        LabelScale::uniform(2).normalise(&mut u);
        assert_eq!(u, vec![1.0, -0.5]);
        assert!(LabelScale::fit(&labels[..3], 2).is_err());
        assert!(LabelScale::fit(&[f32::NAN, 1.0], 2).is_err());
        assert!(LabelScale::fit(&[], 2).is_err());
    }
}
