//! Domain types shared by every layer of OIL: what a vehicle observes
//! ([`Observation`]: waypoints in the vehicle frame plus [`VehicleState`]), what it
//! is told to do ([`Command`]), which kind of vehicle it is ([`VehicleKind`]) and
//! the [`Policy`] trait that teachers, learned networks and external controllers
//! implement. No I/O, no clock, no randomness lives here.
//!
//! Frames follow ROS REP-103: x forward, y left, z up; a positive yaw turns left.
//!
//! # Example
//!
//! ```
//! use oil_core::{CarCommand, Command, VehicleKind};
//!
//! let vehicle: VehicleKind = "car".parse().unwrap();
//! // A broken controller's NaN becomes the safe command, and says why.
//! let (cmd, why) = Command::Car(CarCommand { throttle: 0.5, steering: f32::NAN }).sanitized(vehicle);
//! assert_eq!(cmd, Command::safe(vehicle));
//! assert!(why.is_some());
//! ```

#![warn(missing_docs)]

pub mod command;
pub mod guard;
pub mod observation;
pub mod policy;
pub mod vehicle;

pub use command::{CarCommand, Command, CommandError, UavCommand};
pub use observation::{Observation, Orientation, VehicleState, Waypoint, Waypoints, NUM_WAYPOINTS};
pub use policy::{BoxedPolicy, Policy};
pub use vehicle::{ParseVehicleKindError, VehicleKind};
