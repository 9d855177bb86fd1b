//! What a policy sees: the next waypoints in the vehicle frame (the paper's
//! intermediate representation, from ground truth or the perception network)
//! and the vehicle's own state (speed, orientation, angular rates).

use serde::{Deserialize, Serialize};

/// How many waypoints the paper regresses and every policy receives.
pub const NUM_WAYPOINTS: usize = 5;

/// One waypoint relative to the vehicle, in metres. `x` is the offset along the
/// viewing axis (forward), `y` the offset along its normal (left positive) and
/// `z` the height above the vehicle (zero for the car).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Waypoint {
    /// Forward, metres.
    pub x: f32,
    /// Left, metres.
    pub y: f32,
    /// Up, metres.
    pub z: f32,
}

/// The next [`NUM_WAYPOINTS`] points along the lane centre (car) or the racing
/// line through the next gates (UAV), nearest first.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Waypoints(pub [Waypoint; NUM_WAYPOINTS]);

/// Roll, pitch and yaw in radians (ZYX convention, REP-103).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Orientation {
    /// About the forward axis, radians.
    pub roll: f32,
    /// About the left axis, radians (nose down positive, REP-103).
    pub pitch: f32,
    /// About the up axis, radians (counter-clockwise positive).
    pub yaw: f32,
}

/// The vehicle's own state, as an IMU plus odometry would report it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleState {
    /// Forward speed (along the heading), m/s.
    pub speed: f32,
    /// Velocity in the heading frame — forward, left, up, rotated by yaw only, so
    /// `up` is the climb rate whatever the attitude — m/s. The waypoints use the same frame.
    pub velocity: [f32; 3],
    /// Attitude in the world frame.
    pub orientation: Orientation,
    /// Body angular rates (roll rate, pitch rate, yaw rate), rad/s.
    pub angular_rate: [f32; 3],
    /// Height above the ground, m (0 for the car).
    pub altitude: f32,
}

/// Everything a policy is given at one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// Where to go: the next waypoints in the heading frame.
    pub waypoints: Waypoints,
    /// How the vehicle moves now.
    pub state: VehicleState,
}

impl Waypoints {
    /// The waypoints as a flat vector (x0, y0, z0, x1, ...).
    pub fn to_flat(&self) -> Vec<f32> {
        self.0.iter().flat_map(|w| [w.x, w.y, w.z]).collect()
    }

    /// True when every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|w| w.x.is_finite() && w.y.is_finite() && w.z.is_finite())
    }
}

impl Observation {
    /// Floats in [`Observation::to_array`]: the waypoints' x, y, z, then
    /// speed, velocity (3), roll, pitch, yaw, angular rate (3), altitude.
    pub const LEN: usize = 3 * NUM_WAYPOINTS + 11;

    /// Every field as one array, in the order of [`Observation::LEN`]: what a
    /// message carries when it sends observations (exact: each float as is).
    pub fn to_array(&self) -> [f32; Observation::LEN] {
        let mut out = [0.0; Observation::LEN];
        for (k, w) in self.waypoints.0.iter().enumerate() {
            out[3 * k..3 * k + 3].copy_from_slice(&[w.x, w.y, w.z]);
        }
        let s = &self.state;
        let o = &s.orientation;
        let rest = [s.speed, s.velocity[0], s.velocity[1], s.velocity[2], o.roll, o.pitch, o.yaw];
        out[3 * NUM_WAYPOINTS..3 * NUM_WAYPOINTS + 7].copy_from_slice(&rest);
        out[3 * NUM_WAYPOINTS + 7..3 * NUM_WAYPOINTS + 10].copy_from_slice(&s.angular_rate);
        out[3 * NUM_WAYPOINTS + 10] = s.altitude;
        out
    }

    /// The observation [`Observation::to_array`] gave.
    pub fn from_array(a: &[f32; Observation::LEN]) -> Observation {
        let mut waypoints = Waypoints::default();
        for (k, w) in waypoints.0.iter_mut().enumerate() {
            *w = Waypoint { x: a[3 * k], y: a[3 * k + 1], z: a[3 * k + 2] };
        }
        let r = &a[3 * NUM_WAYPOINTS..];
        let state = VehicleState {
            speed: r[0],
            velocity: [r[1], r[2], r[3]],
            orientation: Orientation { roll: r[4], pitch: r[5], yaw: r[6] },
            angular_rate: [r[7], r[8], r[9]],
            altitude: r[10],
        };
        Observation { waypoints, state }
    }

    /// True when every field is finite, so that a policy can use it.
    pub fn is_finite(&self) -> bool {
        let s = &self.state;
        self.waypoints.is_finite()
            && s.speed.is_finite()
            && s.velocity.iter().all(|v| v.is_finite())
            && [s.orientation.roll, s.orientation.pitch, s.orientation.yaw].iter().all(|v| v.is_finite())
            && s.angular_rate.iter().all(|v| v.is_finite())
            && s.altitude.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_observation_survives_its_array_exactly() {
        let mut o = Observation::default();
        for (k, w) in o.waypoints.0.iter_mut().enumerate() {
            *w = Waypoint { x: k as f32 + 0.1, y: -(k as f32) * 1e-7, z: f32::MIN_POSITIVE };
        }
        o.state = VehicleState {
            speed: 12.5,
            velocity: [1.0, -2.0, 3.0],
            orientation: Orientation { roll: 0.1, pitch: -0.2, yaw: 3.1 },
            angular_rate: [4.0, 5.0, -6.0],
            altitude: 7.25,
        };
        let a = o.to_array();
        assert_eq!((a[15], a[22], a[25]), (12.5, 4.0, 7.25));
        assert_eq!(Observation::from_array(&a), o);
    }

    #[test]
    fn flat_order_and_finiteness() {
        let mut o = Observation::default();
        o.waypoints.0[1] = Waypoint { x: 1.0, y: 2.0, z: 3.0 };
        assert_eq!(&o.waypoints.to_flat()[3..6], &[1.0, 2.0, 3.0]);
        assert!(o.is_finite());
        o.state.angular_rate[2] = f32::NAN;
        assert!(!o.is_finite());
    }
}
