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

/// The checks both teachers' configurations share: `finite` fields are
/// finite numbers, `non_negative` ones finite and at least 0, the look-ahead
/// one of the five waypoints.
fn check_fields(finite: &[(&str, f32)], non_negative: &[(&str, f32)], lookahead: usize) -> Result<(), String> {
    if let Some((name, v)) = finite.iter().find(|(_, v)| !v.is_finite()) {
        return Err(format!("{name} {v}: a finite number"));
    }
    if let Some((name, v)) = non_negative.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
        return Err(format!("{name} {v}: a finite number, 0 or more"));
    }
    if lookahead >= oil_core::NUM_WAYPOINTS {
        return Err(format!(
            "lookahead {lookahead}: one of the {} waypoints, 0 to {}",
            oil_core::NUM_WAYPOINTS,
            oil_core::NUM_WAYPOINTS - 1
        ));
    }
    Ok(())
}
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
    use oil_core::{Policy, Waypoint};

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

    fn uav(max_elevator: f32, altitude_ki: f32) -> UavTeacherConfig {
        UavTeacherConfig {
            name: "t".into(),
            character: String::new(),
            lookahead: 2,
            yaw_kp: 1.0,
            yaw_kd: 0.1,
            lateral_kp: 0.1,
            lateral_kd: 0.1,
            altitude_kp: 0.2,
            altitude_ki,
            altitude_kd: 0.1,
            hover_throttle: 0.5,
            cruise_speed: 10.0,
            corner_accel: 6.0,
            min_speed: 3.0,
            speed_kp: 0.1,
            max_elevator,
        }
    }

    #[test]
    fn a_negative_or_nan_elevator_limit_is_refused_and_never_panics_the_teacher() {
        // Found by oil-fuzz (params, seed 2, input 939660): `max_elevator: -16` in a UAV parameter file
        // panicked the teacher ("min > max" in f32::clamp) at its first observation.
        for (limit, ki) in [(-16.0, 0.1), (f32::NAN, 0.1), (0.6, f32::NAN)] {
            let cfg = uav(limit, ki);
            let err = cfg.check().unwrap_err();
            assert!(err.contains("max_elevator") || err.contains("altitude_ki"), "{err}");
            let mut t = UavTeacher::new(cfg);
            let _ = t.act(&oil_core::Observation::default(), 0.05);
            let _ = t.act(&oil_core::Observation::default(), 0.05);
        }
        assert!(uav(0.6, 0.1).check().is_ok());
        let mut far = uav(0.6, 0.1);
        far.lookahead = 5;
        assert!(far.check().unwrap_err().contains("lookahead 5"));
    }
}
