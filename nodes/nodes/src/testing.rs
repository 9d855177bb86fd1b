//! Test inputs for the nodes' unit tests: frames of one stamp and a policy
//! that counts its resets and its actions.

use oil_core::{BoxedPolicy, Command, Observation, Policy, VehicleKind, VehicleState, Waypoint, Waypoints};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_ros::convert;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Straight-ahead waypoints and a car at 10 m/s, both stamped `t` seconds.
pub fn frame(t: f64) -> (Path, Odometry) {
    let stamp = Time::from_secs_f64(t);
    let w = Waypoints(std::array::from_fn(|i| Waypoint { x: 5.0 * (i + 1) as f32, y: 0.0, z: 0.0 }));
    let state = VehicleState { speed: 10.0, velocity: [10.0, 0.0, 0.0], ..VehicleState::default() };
    (convert::path(&w, VehicleKind::Car, stamp), convert::odometry(&state, [0.0; 3], stamp))
}

/// The safe command, always; counts resets and actions.
#[derive(Clone)]
pub struct ConstantPolicy {
    vehicle: VehicleKind,
    resets: Arc<AtomicU64>,
    acts: Arc<AtomicU64>,
}

impl ConstantPolicy {
    pub fn new(vehicle: VehicleKind) -> ConstantPolicy {
        ConstantPolicy { vehicle, resets: Arc::new(AtomicU64::new(0)), acts: Arc::new(AtomicU64::new(0)) }
    }

    /// The reset counter, shared with every clone.
    pub fn resets(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.resets)
    }

    /// The action counter, shared with every clone.
    pub fn acts(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.acts)
    }
}

impl Policy for ConstantPolicy {
    fn name(&self) -> &str {
        "constant"
    }
    fn vehicle(&self) -> VehicleKind {
        self.vehicle
    }
    fn act(&mut self, _obs: &Observation, _dt: f32) -> Command {
        self.acts.fetch_add(1, Ordering::Relaxed);
        Command::safe(self.vehicle)
    }
    fn reset(&mut self) {
        self.resets.fetch_add(1, Ordering::Relaxed);
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}
