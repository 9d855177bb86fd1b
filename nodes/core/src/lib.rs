//! Domain types shared by every layer of OIL: what a vehicle observes
//! ([`Observation`]: waypoints in the vehicle frame plus [`VehicleState`]), what it
//! is told to do ([`Command`]), which kind of vehicle it is ([`VehicleKind`]) and
//! the [`Policy`] trait that teachers, learned networks and external controllers
//! implement. No I/O, no clock, no randomness lives here.
//!
//! Frames follow ROS REP-103: x forward, y left, z up; a positive yaw turns left.

pub mod command;
pub mod observation;
pub mod policy;
pub mod vehicle;

pub use command::{CarCommand, Command, CommandError, UavCommand};
pub use observation::{Observation, Orientation, VehicleState, Waypoint, Waypoints, NUM_WAYPOINTS};
pub use policy::{BoxedPolicy, Policy};
pub use vehicle::{ParseVehicleKindError, VehicleKind};
