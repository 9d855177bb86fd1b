//! Ground-truth waypoints with the paper's encoding: points ahead along the
//! lane centre (car) or the racing line through the next gates (UAV), each
//! given by its offset along the vehicle's viewing axis (x, forward) and along
//! the axis's normal (y, left), plus the height difference (z) for the UAV.
//! The frame is the vehicle's position and heading (yaw only), so the encoding
//! does not change when the vehicle rolls or pitches.

use crate::geometry::ClosedPath;
use nalgebra::Vector3;
use oil_core::{Waypoint, Waypoints, NUM_WAYPOINTS};
use serde::{Deserialize, Serialize};

/// Where along the path the waypoints lie.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaypointConfig {
    /// Arc length from the vehicle's projection to the first waypoint, metres.
    pub first_m: f32,
    /// Arc length between consecutive waypoints, metres.
    pub spacing_m: f32,
}

impl Default for WaypointConfig {
    fn default() -> Self {
        WaypointConfig { first_m: 5.0, spacing_m: 5.0 }
    }
}

/// Expresses the world point `p` in the frame at `origin` with heading `yaw`.
pub fn to_vehicle_frame(p: &Vector3<f32>, origin: &Vector3<f32>, yaw: f32) -> Waypoint {
    let rel = p - origin;
    let (s, c) = yaw.sin_cos();
    Waypoint { x: c * rel.x + s * rel.y, y: -s * rel.x + c * rel.y, z: rel.z }
}

/// The waypoints along `path` ahead of arc length `s`, seen from `origin` with heading `yaw`.
pub fn waypoints_along(path: &ClosedPath, s: f32, origin: &Vector3<f32>, yaw: f32, cfg: &WaypointConfig) -> Waypoints {
    let mut wps = [Waypoint::default(); NUM_WAYPOINTS];
    for (k, w) in wps.iter_mut().enumerate() {
        let p = path.point_at(s + cfg.first_m + k as f32 * cfg.spacing_m);
        *w = to_vehicle_frame(&p, origin, yaw);
    }
    Waypoints(wps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_encoding() {
        // Vehicle at (10, 5) facing +y (yaw 90 degrees): a point 3 m further along +y
        // and 2 m towards -x is 3 m ahead and 2 m to the left.
        let w = to_vehicle_frame(&Vector3::new(8.0, 8.0, 1.0), &Vector3::new(10.0, 5.0, 0.0), std::f32::consts::FRAC_PI_2);
        assert!((w.x - 3.0).abs() < 1e-5 && (w.y - 2.0).abs() < 1e-5 && (w.z - 1.0).abs() < 1e-6, "{w:?}");
        // Facing -x (yaw 180 degrees): a point at +x is behind.
        let w = to_vehicle_frame(&Vector3::new(1.0, 0.0, 0.0), &Vector3::zeros(), std::f32::consts::PI);
        assert!((w.x + 1.0).abs() < 1e-5 && w.y.abs() < 1e-5);
    }

    #[test]
    fn along_a_straight_path() {
        let raw = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(200.0, 0.0, 0.0),
            Vector3::new(200.0, 100.0, 0.0),
            Vector3::new(0.0, 100.0, 0.0),
        ];
        let path = ClosedPath::resample(&raw, 0.5);
        // 1.5 m left of the centre at x = 20, heading along the path.
        let wps = waypoints_along(&path, 20.0, &Vector3::new(20.0, 1.5, 0.0), 0.0, &WaypointConfig::default());
        for (k, w) in wps.0.iter().enumerate() {
            assert!((w.x - 5.0 * (k as f32 + 1.0)).abs() < 1e-3, "{w:?}");
            assert!((w.y + 1.5).abs() < 1e-4, "{w:?}");
        }
    }
}
