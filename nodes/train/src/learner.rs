//! The learner: the control network in training, its aggregated dataset D,
//! and the policy view of its current weights used in rollouts.

use oil_core::{Command, Observation, VehicleKind};
use oil_learn::features::features;
use oil_learn::{ControlTrainer, Dataset, LearnError, MlpPolicy, TrainConfig, TrainerState};

/// A network, its optimiser and its dataset.
pub struct Learner {
    /// The vehicle it drives.
    pub vehicle: VehicleKind,
    /// The network and its optimiser.
    pub trainer: ControlTrainer,
    /// The aggregated dataset D.
    pub data: Dataset,
    policy: MlpPolicy,
}

impl Learner {
    /// A randomly initialised learner (seeded by `cfg.seed`).
    pub fn new(vehicle: VehicleKind, cfg: TrainConfig) -> Learner {
        let inputs = oil_learn::feature_len(vehicle);
        let trainer = ControlTrainer::new(inputs, vehicle.command_len(), cfg);
        let policy = MlpPolicy::new("learner", vehicle, trainer.weights());
        Learner { vehicle, trainer, data: Dataset::new(inputs, vehicle.command_len()), policy }
    }

    /// The learner a checkpoint kept: its trainer's state and its dataset.
    pub fn from_state(vehicle: VehicleKind, cfg: TrainConfig, trainer: TrainerState, data: Dataset) -> Result<Learner, LearnError> {
        let inputs = oil_learn::feature_len(vehicle);
        if (data.inputs, data.outputs) != (inputs, vehicle.command_len()) {
            return Err(LearnError::Dataset(format!(
                "checkpoint dataset of {}+{} values a sample, a {vehicle} learner takes {inputs}+{}",
                data.inputs,
                data.outputs,
                vehicle.command_len()
            )));
        }
        let trainer = ControlTrainer::from_state(inputs, vehicle.command_len(), cfg, trainer)?;
        let policy = MlpPolicy::new("learner", vehicle, trainer.weights());
        Ok(Learner { vehicle, trainer, data, policy })
    }

    /// Adds the state `obs` labelled with `cmd` to D.
    pub fn label(&mut self, obs: &Observation, cmd: &Command) {
        if let Err(e) = self.data.push(&features(self.vehicle, obs), &cmd.to_vec()) {
            tracing::debug!(error = %e, "sample dropped");
        }
    }

    /// Trains on D and refreshes the policy; returns the mean loss.
    pub fn train(&mut self, updates: usize) -> f32 {
        let loss = self.trainer.train(&self.data, updates);
        self.policy = MlpPolicy::new("learner", self.vehicle, self.trainer.weights());
        loss
    }

    /// The current network as a policy.
    pub fn policy(&self) -> MlpPolicy {
        self.policy.clone()
    }
}
