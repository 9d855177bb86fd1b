//! The racing UAV: a rapier3d rigid body with collective thrust along its body
//! up axis, body torques from an angle-mode attitude controller (the flight
//! controller between the pilot's sticks and the motors), gravity and drag.
//! Gates, their poles and the ground are colliders; touching any is a crash.

mod dynamics;
mod params;

pub use dynamics::{gate_boxes, UavBody, UavPose};
pub use params::UavParams;
