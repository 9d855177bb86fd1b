//! Learning a controller from teachers: OIL (paper, Algorithm 1) and the
//! baselines it is compared with: behaviour cloning and DAgger (imitation)
//! and DDPG (reinforcement learning on the paper's dense reward).
//! Everything runs on the simulator library; OIL also runs over a ROS 2
//! graph through [`OilWorld`], so the same code serves `oil train` and the
//! online supervisor.
//!
//! # Example
//!
//! ```
//! use oil_core::VehicleKind;
//! use oil_train::RunConfig;
//!
//! // Each vehicle's committed defaults (params/<vehicle>.yaml repeats them).
//! let uav = RunConfig::for_vehicle(VehicleKind::Uav);
//! assert_eq!((uav.oil.rollout_steps, uav.train.dropout, uav.max_env_steps), (225, 0.0, 800_000));
//! assert_eq!(RunConfig::for_vehicle(VehicleKind::Car).oil.rollout_steps, 300);
//! ```
#![warn(missing_docs)]

pub mod baselines;
pub mod checkpoint;
pub mod claim;
pub mod config;
pub mod ddpg;
pub mod in_process;
pub mod learner;
pub mod oil;
pub mod progress;
pub mod workers;
pub mod world;

pub use baselines::{behaviour_cloning, best_index, dagger, rank_teachers, BaselineRun};
pub use checkpoint::CheckpointError;
pub use claim::{claim, plan, Claim, Job};
pub use config::{Algorithm, OilConfig, RunConfig};
pub use ddpg::{ddpg, DdpgRun};
pub use in_process::InProcessWorld;
pub use learner::Learner;
pub use oil::{epsilon, observe, shadow_labels, Observation as Observed, OilRun, Phase, PhaseReport};
pub use progress::{Metrics, MetricsRow};
pub use world::{Drive, Driver, OilWorld, WorldError};
