//! OIL's rollouts on worker processes, possibly on other hosts: the job
//! ([`job`]: one rollout, self-contained, and the runner that carries it
//! out), who runs which job ([`dispatch`]: timeouts, retries, lost workers,
//! duplicates ignored — a state machine without I/O), and the [`OilWorld`]
//! that sends a run's rollouts through a transport ([`world`]). The DDS
//! transport and the `rollout_worker` node are in `oil-nodes`.
//!
//! [`OilWorld`]: crate::OilWorld

pub mod dispatch;
pub mod job;
pub mod world;

pub use dispatch::{Answer, DispatchConfig, DispatchCounts, DispatchError, Dispatcher};
pub use job::{shadow, JobDriver, JobError, RolloutJob, RolloutOutcome, RolloutRunner};
pub use world::{Announcement, WorkerCounts, WorkerMessage, WorkerPlan, WorkerTransport, WorkerWorld};
