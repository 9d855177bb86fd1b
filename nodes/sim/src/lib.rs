//! The simulator of OIL: tracks and gates, car and UAV dynamics on rapier,
//! a CPU ray-casting camera, ground-truth waypoints, the paper's scoring
//! protocol and trajectory rewards, snapshot/restore and parallel rollouts.
//!
//! Everything here is pure: no files, no sockets, no wall clock. Time is the
//! simulation's own fixed step; every random draw comes from a seed.
//!
//! # Example
//!
//! ```
//! use oil_core::{CarCommand, Command, VehicleKind};
//! use oil_sim::{track::generate, SimConfig, Simulator};
//!
//! let track = generate::track(VehicleKind::Car, "demo", 7).unwrap();
//! let mut sim = Simulator::new(&track, SimConfig::for_vehicle(VehicleKind::Car));
//! let before = sim.observe();
//! let step = sim.step(Command::Car(CarCommand { throttle: 0.6, steering: 0.0 }));
//! assert!(!step.terminal && step.progress_m > 0.0);
//! assert_eq!(before.waypoints.0.len(), oil_core::NUM_WAYPOINTS);
//! ```
#![warn(missing_docs)]

pub mod camera;
pub mod car;
pub mod config;
pub mod geometry;
mod physics;
pub mod render;
pub mod simulator;
pub mod track;
pub mod uav;
pub mod waypoints;

pub use config::SimConfig;
pub use simulator::{RestoreError, SimState, Simulator, StepInfo, TerminalReason, TrackPosition};
pub use track::Track;
pub mod protocol;
pub mod recorded;
pub mod reward;
pub mod rollout;
