//! Hyperparameters of OIL and the baselines (paper defaults; params/*.yaml
//! sections `oil` and `training` override them).

use oil_core::VehicleKind;
use oil_learn::{DdpgConfig, TrainConfig};
use oil_sim::reward::RewardConfig;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which learning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Observational imitation learning (the paper's).
    Oil,
    /// Behaviour cloning.
    Bc,
    /// DAgger.
    Dagger,
    /// DDPG on the dense reward.
    Ddpg,
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Algorithm::Oil => "oil",
            Algorithm::Bc => "bc",
            Algorithm::Dagger => "dagger",
            Algorithm::Ddpg => "ddpg",
        })
    }
}

impl FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "oil" => Ok(Algorithm::Oil),
            "bc" => Ok(Algorithm::Bc),
            "dagger" => Ok(Algorithm::Dagger),
            "ddpg" => Ok(Algorithm::Ddpg),
            other => Err(format!("unknown algorithm `{other}`: expected oil, bc, dagger or ddpg")),
        }
    }
}

/// OIL's own constants (paper, "Training Details"), except the number of
/// rehearsals I and, for the UAV, the missed-gate terminal, chosen by `oil
/// tune` on validation tracks (docs/oil-claim.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OilConfig {
    /// Rollout length N of the observe and rehearse phases (car 300, UAV 200).
    pub rollout_steps: usize,
    /// Learner steps J of the act phase (60).
    pub act_steps: usize,
    /// Most rehearse episodes I per observation (paper: 50; 5 here: at 50 a
    /// run acts only ~71 rounds in 800k steps, one lap of one training track).
    pub max_rehearsals: usize,
    /// eps = -eps_fraction * V(t*) with several teachers (0.1); 0 with one.
    pub eps_fraction: f64,
    /// Adam updates on D after each rehearse rollout.
    pub updates_per_rehearsal: usize,
    /// UAV: a gate flown past outside its opening ends a training rollout as
    /// a crash does (the paper's S_end, "leaves the course"), with the
    /// return's penalty. The protocol is unchanged by it.
    pub missed_gate_terminal: bool,
}

impl Default for OilConfig {
    fn default() -> Self {
        OilConfig {
            rollout_steps: 300,
            act_steps: 60,
            max_rehearsals: 5,
            eps_fraction: 0.1,
            updates_per_rehearsal: 100,
            missed_gate_terminal: false,
        }
    }
}

impl OilConfig {
    /// The UAV's: N = 225 (paper: 200) and a missed gate ends a rollout, both
    /// chosen by `oil tune` on validation tracks (docs/oil-claim.md).
    pub fn uav() -> OilConfig {
        OilConfig { rollout_steps: 225, missed_gate_terminal: true, ..OilConfig::default() }
    }
}

/// Everything one training run needs besides simulator, tracks and teachers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Environment steps allowed (paper: at most 800k).
    pub max_env_steps: u64,
    /// OIL's own parameters (N, J, I, eps, ...).
    pub oil: OilConfig,
    /// The network's training (learning rate, batch, dropout, seed).
    pub train: TrainConfig,
    /// The returns OIL compares and DDPG's reward.
    pub reward: RewardConfig,
    /// BC: demonstration laps per teacher and training track.
    pub bc_laps: usize,
    /// BC and DAgger: Adam updates per 1000 new samples.
    pub updates_per_1k_samples: usize,
    /// DAgger: learner steps per iteration.
    pub dagger_steps_per_iter: usize,
    /// DDPG: its own hyperparameters (the reward's are in `reward`).
    pub ddpg: DdpgConfig,
}

impl RunConfig {
    /// The committed defaults of `vehicle` (what params/<vehicle>.yaml
    /// says): the car's are [`RunConfig::default`]; the UAV's take
    /// [`OilConfig::uav`] and train the network without dropout (paper: 0.5
    /// on the second layer). With dropout 0.5 the MLP could not imitate even
    /// one teacher through the gates — DAgger from teacher1 flew 61% of the
    /// validation gates, 100% without — so every imitation learner of the
    /// UAV (BC, DAgger, OIL) trains without it (docs/oil-claim.md, U4).
    pub fn for_vehicle(vehicle: VehicleKind) -> RunConfig {
        match vehicle {
            VehicleKind::Car => RunConfig::default(),
            VehicleKind::Uav => {
                RunConfig { oil: OilConfig::uav(), train: TrainConfig { dropout: 0.0, ..TrainConfig::default() }, ..RunConfig::default() }
            }
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            max_env_steps: 800_000,
            oil: OilConfig::default(),
            train: TrainConfig::default(),
            reward: RewardConfig::default(),
            bc_laps: 1,
            updates_per_1k_samples: 300,
            dagger_steps_per_iter: 3000,
            ddpg: DdpgConfig::default(),
        }
    }
}
