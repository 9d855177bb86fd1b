//! The network's input: the observation flattened and scaled to order one.
//! Car: 5 waypoints (x, y) and forward speed, lateral speed, yaw rate (13).
//! UAV: 5 waypoints (x, y, z), velocity (forward, left, up), roll, pitch and
//! body rates (23). Absolute yaw is left out: the waypoints already carry the
//! heading relative to the track.

use oil_core::{Observation, VehicleKind};

/// Bumped whenever the layout or scaling below changes; stored with every model.
pub const FEATURE_VERSION: u32 = 1;

const POSITION_SCALE: f32 = 1.0 / 20.0;
const SPEED_SCALE: f32 = 1.0 / 20.0;

/// Number of features for `vehicle`.
pub fn feature_len(vehicle: VehicleKind) -> usize {
    match vehicle {
        VehicleKind::Car => 13,
        VehicleKind::Uav => 23,
    }
}

/// The feature vector of `obs`.
pub fn features(vehicle: VehicleKind, obs: &Observation) -> Vec<f32> {
    let mut f = Vec::with_capacity(feature_len(vehicle));
    features_into(vehicle, obs, &mut f);
    f
}

/// Appends the feature vector of `obs` to `out`.
pub fn features_into(vehicle: VehicleKind, obs: &Observation, out: &mut Vec<f32>) {
    let s = &obs.state;
    match vehicle {
        VehicleKind::Car => {
            for w in &obs.waypoints.0 {
                out.push(w.x * POSITION_SCALE);
                out.push(w.y * POSITION_SCALE);
            }
            out.extend([s.speed * SPEED_SCALE, s.velocity[1] * 0.2, s.angular_rate[2]]);
        }
        VehicleKind::Uav => {
            for w in &obs.waypoints.0 {
                out.extend([w.x * POSITION_SCALE, w.y * POSITION_SCALE, w.z * 0.25]);
            }
            out.extend([s.velocity[0] * SPEED_SCALE, s.velocity[1] * 0.2, s.velocity[2] * 0.2]);
            out.extend([s.orientation.roll, s.orientation.pitch]);
            out.extend(s.angular_rate);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_match() {
        let o = Observation::default();
        for v in VehicleKind::ALL {
            assert_eq!(features(v, &o).len(), feature_len(v));
        }
    }
}
