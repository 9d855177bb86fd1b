//! Simulator configuration: time step, vehicle parameters, camera and waypoint
//! placement, per vehicle. Defaults are the paper's setup; params/car.yaml and
//! params/uav.yaml hold the same values for users to edit.

use crate::camera::CameraConfig;
use crate::car::CarParams;
use crate::uav::UavParams;
use crate::waypoints::WaypointConfig;
use oil_core::VehicleKind;
use serde::{Deserialize, Serialize};

/// Everything the simulator needs besides the track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics and control rate, Hz (paper setup: 60).
    pub rate_hz: f32,
    /// The car's dynamics.
    pub car: CarParams,
    /// The UAV's dynamics.
    pub uav: UavParams,
    /// The rendered camera.
    pub camera: CameraConfig,
    /// Where the waypoints lie.
    pub waypoints: WaypointConfig,
    /// UAV: leaving the racing line by more than this (horizontally) is terminal, metres.
    pub uav_max_deviation_m: f32,
    /// UAV: flying higher than this is terminal, metres.
    pub uav_ceiling_m: f32,
}

impl SimConfig {
    /// The defaults for `vehicle`.
    pub fn for_vehicle(vehicle: VehicleKind) -> SimConfig {
        match vehicle {
            VehicleKind::Car => SimConfig::default(),
            VehicleKind::Uav => SimConfig {
                camera: CameraConfig::uav(),
                waypoints: WaypointConfig { first_m: 4.0, spacing_m: 4.0 },
                ..SimConfig::default()
            },
        }
    }

    /// Seconds per step.
    pub fn dt(&self) -> f32 {
        1.0 / self.rate_hz
    }

    /// Checks values a YAML file may have got wrong.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rate_hz.is_finite() && (1.0..=1000.0).contains(&self.rate_hz)) {
            return Err(format!("rate_hz must be in [1, 1000], got {}", self.rate_hz));
        }
        if !(self.waypoints.spacing_m > 0.0 && self.waypoints.first_m >= 0.0) {
            return Err("waypoints.spacing_m must be > 0 and waypoints.first_m >= 0".into());
        }
        self.camera.validate()
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            rate_hz: 60.0,
            car: CarParams::default(),
            uav: UavParams::default(),
            camera: CameraConfig::car(),
            waypoints: WaypointConfig::default(),
            uav_max_deviation_m: 12.0,
            uav_ceiling_m: 25.0,
        }
    }
}
