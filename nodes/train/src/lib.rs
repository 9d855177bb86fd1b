//! Learning a controller from teachers: OIL (paper, Algorithm 1) and the
//! baselines it is compared with: behaviour cloning and DAgger (imitation)
//! and DDPG (reinforcement learning on the paper's dense reward).
//! Everything runs in-process on the simulator library; the same code serves
//! `oil train` and the online supervisor.

pub mod baselines;
pub mod config;
pub mod ddpg;
pub mod learner;
pub mod oil;
pub mod progress;

pub use baselines::{behaviour_cloning, best_index, dagger, rank_teachers, BaselineRun};
pub use config::{Algorithm, OilConfig, RunConfig};
pub use ddpg::{ddpg, DdpgRun};
pub use learner::Learner;
pub use oil::{epsilon, observe, shadow_labels, Observation as Observed, OilRun};
pub use progress::{Metrics, MetricsRow};
