//! Physical parameters of the car (defaults: a 1.2 t hatchback).

use serde::{Deserialize, Serialize};

/// Car parameters; every field has a default and can be set in params/car.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarParams {
    /// Mass, kg.
    pub mass_kg: f32,
    /// Yaw moment of inertia, kg m^2.
    pub yaw_inertia: f32,
    /// Distance from the centre of mass to the front axle, m.
    pub cg_to_front_m: f32,
    /// Distance from the centre of mass to the rear axle, m.
    pub cg_to_rear_m: f32,
    /// Maximum steering angle of the front wheels, degrees.
    pub max_steer_deg: f32,
    /// Steering actuator slew rate, degrees per second.
    pub steer_rate_deg_s: f32,
    /// Maximum engine force at the rear wheels, N.
    pub engine_force_n: f32,
    /// Engine power limit, W: above engine_force_n * v the force is power / v.
    pub engine_power_w: f32,
    /// Maximum braking force, N.
    pub brake_force_n: f32,
    /// Aerodynamic drag coefficient: force = c v^2, N s^2/m^2.
    pub drag_coefficient: f32,
    /// Rolling resistance, N.
    pub rolling_resistance_n: f32,
    /// Front cornering stiffness, N/rad.
    pub cornering_stiffness_front: f32,
    /// Rear cornering stiffness, N/rad.
    pub cornering_stiffness_rear: f32,
    /// Tire-road friction coefficient.
    pub friction: f32,
    /// Pacejka shape factor C of the lateral force curve (above 1: force drops past the peak).
    pub pacejka_shape: f32,
    /// Car body length and width, m (for rendering and plots).
    pub length_m: f32,
    /// Car body width, m.
    pub width_m: f32,
}

impl Default for CarParams {
    fn default() -> Self {
        CarParams {
            mass_kg: 1200.0,
            yaw_inertia: 1800.0,
            cg_to_front_m: 1.2,
            cg_to_rear_m: 1.4,
            max_steer_deg: 30.0,
            steer_rate_deg_s: 240.0,
            engine_force_n: 3000.0,
            engine_power_w: 60000.0,
            brake_force_n: 12000.0,
            drag_coefficient: 0.45,
            rolling_resistance_n: 150.0,
            cornering_stiffness_front: 70000.0,
            cornering_stiffness_rear: 80000.0,
            friction: 0.9,
            pacejka_shape: 1.4,
            length_m: 4.2,
            width_m: 1.8,
        }
    }
}
