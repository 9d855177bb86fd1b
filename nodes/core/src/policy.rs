//! The [`Policy`] trait: anything that maps an [`Observation`] to a [`Command`]
//! — a PID teacher, a learned network, a controller on the other end of a topic.

use crate::{Command, Observation, VehicleKind};

/// A controller for one vehicle kind. Policies may keep internal state (a PID
/// integrator, a filter); [`Policy::reset`] clears it at the start of every
/// episode or rollout, and [`Policy::boxed_clone`] copies it so that rollouts
/// from one snapshot can run in parallel.
pub trait Policy: Send {
    /// A short name for tables and logs, e.g. `teacher1`.
    fn name(&self) -> &str;

    /// The vehicle this policy drives.
    fn vehicle(&self) -> VehicleKind;

    /// The command for this observation; `dt` is the control period in seconds.
    fn act(&mut self, obs: &Observation, dt: f32) -> Command;

    /// Forgets all internal state.
    fn reset(&mut self) {}

    /// A copy of this policy, internal state included.
    fn boxed_clone(&self) -> BoxedPolicy;
}

/// An owned, dynamically typed policy.
pub type BoxedPolicy = Box<dyn Policy>;

impl Clone for BoxedPolicy {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}
