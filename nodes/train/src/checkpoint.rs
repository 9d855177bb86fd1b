//! Checkpoints of an OIL run, taken between observation rounds: the network
//! with its optimiser's state and its generator's position, the aggregated
//! dataset D, the world's state s1 and where its laps stand, and the run's
//! counters and metrics — everything [`OilRun::run_until`] reads, so that a
//! run resumed from one ends exactly as the uninterrupted run (tested: the
//! same model and metrics, byte for byte). MessagePack keeps every float
//! exact (NaN included). Bytes in, bytes out: the caller keeps the file.

use crate::{Metrics, OilRun};
use oil_learn::{Dataset, TrainerState};
use serde::{Deserialize, Serialize};

/// The layout of a checkpoint; another is refused.
pub const FORMAT: u32 = 1;

/// Why a checkpoint could not be made or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Not a checkpoint of this format, or damaged.
    #[error("not a readable OIL checkpoint: {0}")]
    Unreadable(String),
    /// Made by a run with other settings.
    #[error("the checkpoint is of another run: it was made with {made_with}, this run is {this_run}")]
    OtherRun {
        /// What the checkpoint's run was started with.
        made_with: String,
        /// What this one is.
        this_run: String,
    },
    /// The network, its optimiser or the dataset did not fit.
    #[error(transparent)]
    Learner(#[from] oil_learn::LearnError),
    /// The world cannot keep or take back its state.
    #[error(transparent)]
    World(#[from] crate::WorldError),
}

/// What a checkpoint holds.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: u32,
    /// The caller's description of the run (configuration, teachers, tracks), checked on resume.
    run: String,
    env_steps: u64,
    rounds: u64,
    model_version: u32,
    chosen: Vec<u64>,
    last_teacher_values: Vec<f64>,
    metrics: Metrics,
    trainer: TrainerState,
    data: Dataset,
    world: Vec<u8>,
}

impl OilRun {
    /// The run as it stands between rounds, as bytes; `run` describes what
    /// it was started with, so that a resume with other settings is refused.
    pub fn checkpoint(&self, run: &str) -> Result<Vec<u8>, CheckpointError> {
        let c = Checkpoint {
            format: FORMAT,
            run: run.to_string(),
            env_steps: self.env_steps,
            rounds: self.rounds,
            model_version: self.model_version,
            chosen: self.chosen.clone(),
            last_teacher_values: self.last_teacher_values.clone(),
            metrics: self.metrics.clone(),
            trainer: self.learner.trainer.state()?,
            data: self.learner.data.clone(),
            world: self.world.checkpoint()?,
        };
        rmp_serde::to_vec(&c).map_err(|e| CheckpointError::Unreadable(e.to_string()))
    }

    /// Takes this fresh run (built with the same settings) to where `bytes` left one.
    pub fn resume_from(&mut self, bytes: &[u8], run: &str) -> Result<(), CheckpointError> {
        let c: Checkpoint = rmp_serde::from_slice(bytes).map_err(|e| CheckpointError::Unreadable(e.to_string()))?;
        if c.format != FORMAT {
            return Err(CheckpointError::Unreadable(format!("format {} (this build reads {FORMAT})", c.format)));
        }
        if c.run != run {
            return Err(CheckpointError::OtherRun { made_with: c.run, this_run: run.to_string() });
        }
        if c.chosen.len() != self.chosen.len() {
            return Err(CheckpointError::Unreadable(format!("{} teachers in the checkpoint, {} here", c.chosen.len(), self.chosen.len())));
        }
        let vehicle = self.learner.vehicle;
        self.learner = crate::Learner::from_state(vehicle, self.cfg.train.clone(), c.trainer, c.data)?;
        self.world.restore(&c.world)?;
        self.env_steps = c.env_steps;
        self.rounds = c.rounds;
        self.model_version = c.model_version;
        self.chosen = c.chosen;
        self.last_teacher_values = c.last_teacher_values;
        self.metrics = c.metrics;
        if self.model_version > 0 {
            self.world.set_learner(&self.learner.policy(), self.model_version)?;
        }
        Ok(())
    }
}
