//! Physical and flight-controller parameters of the UAV (defaults: a 1 kg racing quad).

use serde::{Deserialize, Serialize};

/// UAV parameters; every field has a default and can be set in params/uav.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavParams {
    /// Mass, kg.
    pub mass_kg: f32,
    /// Principal moments of inertia (roll, pitch, yaw), kg m^2.
    pub inertia: [f32; 3],
    /// Maximum thrust over weight.
    pub thrust_to_weight: f32,
    /// Largest roll or pitch set-point, degrees.
    pub max_tilt_deg: f32,
    /// Largest yaw-rate set-point, degrees per second.
    pub max_yaw_rate_deg_s: f32,
    /// Attitude loop proportional gain, 1/s^2.
    pub attitude_kp: f32,
    /// Attitude loop rate-damping gain, 1/s.
    pub attitude_kd: f32,
    /// Yaw-rate loop gain, 1/s.
    pub yaw_rate_kp: f32,
    /// Linear drag, N per m/s.
    pub drag_linear: f32,
    /// Quadratic drag, N per (m/s)^2.
    pub drag_quadratic: f32,
    /// Radius of the collision sphere, m.
    pub radius_m: f32,
}

impl Default for UavParams {
    fn default() -> Self {
        UavParams {
            mass_kg: 1.0,
            inertia: [0.012, 0.012, 0.02],
            thrust_to_weight: 2.5,
            max_tilt_deg: 40.0,
            max_yaw_rate_deg_s: 200.0,
            attitude_kp: 90.0,
            attitude_kd: 16.0,
            yaw_rate_kp: 12.0,
            drag_linear: 0.2,
            drag_quadratic: 0.04,
            radius_m: 0.2,
        }
    }
}

impl UavParams {
    /// Throttle that balances gravity when level.
    pub fn hover_throttle(&self) -> f32 {
        1.0 / self.thrust_to_weight
    }
}
