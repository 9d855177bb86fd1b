//! The PID teachers of OIL: cheap, imperfect controllers that follow the
//! waypoints. Each teacher's character — precise and slow, fast but
//! crash-prone in tight turns, or in between — comes only from its gains,
//! target speeds and look-ahead, all read from params/*.yaml.
//!
//! Teachers see exactly what every other policy sees (an
//! [`oil_core::Observation`]), so they can drive from ground truth, from the
//! perception network or over ROS 2 topics alike.
//!
//! # Example
//!
//! ```
//! use oil_core::{Waypoint, Waypoints};
//! use oil_teacher::{corner_speed, waypoint_curvature};
//!
//! // Straight ahead: no curvature, so the teacher may cruise.
//! let straight = Waypoints(std::array::from_fn(|i| Waypoint { x: 5.0 * (i + 1) as f32, y: 0.0, z: 0.0 }));
//! assert!(waypoint_curvature(&straight) < 1e-6);
//! assert_eq!(corner_speed(20.0, 8.0, waypoint_curvature(&straight)), 20.0);
//! // A 50 m radius turn at 8 m/s^2 of lateral acceleration: 20 m/s.
//! assert!((corner_speed(30.0, 8.0, 1.0 / 50.0) - 20.0).abs() < 1e-3);
//! ```

#![warn(missing_docs)]

mod car;
mod pid;
mod uav;

pub use car::{CarTeacher, CarTeacherConfig};
pub use pid::Pid;
pub use uav::{UavTeacher, UavTeacherConfig};

use oil_core::Waypoints;

/// Curvature (1/m) of the path the waypoints trace, estimated from the largest
/// heading change between consecutive waypoint segments, counting the segment
/// from the vehicle to the first waypoint.
pub fn waypoint_curvature(wps: &Waypoints) -> f32 {
    let mut pts = vec![(0.0f32, 0.0f32)];
    pts.extend(wps.0.iter().map(|w| (w.x, w.y)));
    let mut max_k = 0.0f32;
    for i in 1..pts.len() - 1 {
        let (a, b, c) = (pts[i - 1], pts[i], pts[i + 1]);
        let h0 = (b.1 - a.1).atan2(b.0 - a.0);
        let h1 = (c.1 - b.1).atan2(c.0 - b.0);
        let mut dh = h1 - h0;
        while dh > std::f32::consts::PI {
            dh -= std::f32::consts::TAU;
        }
        while dh < -std::f32::consts::PI {
            dh += std::f32::consts::TAU;
        }
        let ds = 0.5 * (((b.0 - a.0).hypot(b.1 - a.1)) + ((c.0 - b.0).hypot(c.1 - b.1)));
        if ds > 1e-3 {
            max_k = max_k.max(dh.abs() / ds);
        }
    }
    max_k
}

/// Speed at which a turn of curvature `k` gives lateral acceleration `a_lat`, capped at `cruise`.
pub fn corner_speed(cruise: f32, a_lat: f32, k: f32) -> f32 {
    if k <= 1e-6 {
        cruise
    } else {
        cruise.min((a_lat / k).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::Waypoint;

    #[test]
    fn curvature_of_a_circle() {
        // Points on a circle of radius 20 m to the left, every 5 m of arc.
        let r = 20.0f32;
        let mut w = [Waypoint::default(); 5];
        for (k, p) in w.iter_mut().enumerate() {
            let a = 5.0 * (k as f32 + 1.0) / r;
            *p = Waypoint { x: r * a.sin(), y: r * (1.0 - a.cos()), z: 0.0 };
        }
        let k = waypoint_curvature(&Waypoints(w));
        assert!((k - 1.0 / r).abs() < 0.005, "{k}");
        assert!((corner_speed(30.0, 8.0, k) - (8.0f32 * 20.0).sqrt()).abs() < 0.5);
        let straight = Waypoints(std::array::from_fn(|k| Waypoint { x: 5.0 * (k as f32 + 1.0), y: 0.0, z: 0.0 }));
        assert!(waypoint_curvature(&straight) < 1e-6);
        assert_eq!(corner_speed(30.0, 8.0, 0.0), 30.0);
    }
}
