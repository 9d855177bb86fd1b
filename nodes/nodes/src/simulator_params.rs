//! The simulator node's own parameters (the node runs in the `oil` binary,
//! with the tracks; its parameters are here so that the simulator section
//! of a parameter file can hold them beside the simulator's configuration).

use crate::params::NodeParams;
use serde::{Deserialize, Serialize};

/// How the simulator keeps time: its `mode` parameter, and `oil launch --mode`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SimMode {
    /// Steps as soon as the command for its current frame arrives.
    #[default]
    Lockstep,
    /// Steps at its rate on the wall clock, whoever answers.
    Realtime,
}

impl SimMode {
    /// The simulator node's `mode` parameter value.
    pub fn as_str(self) -> &'static str {
        match self {
            SimMode::Lockstep => "lockstep",
            SimMode::Realtime => "realtime",
        }
    }
}

/// The simulator node's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulatorParams {
    /// Lockstep (deterministic, as fast as the drivers answer) or realtime.
    pub mode: SimMode,
    /// A committed track's name (default: the first test track).
    pub track: Option<String>,
    /// A track file instead.
    pub track_file: Option<String>,
    /// Steps before the node exits; 0 = until SIGINT/SIGTERM.
    pub max_steps: u64,
    /// Publish the rendered camera.
    pub camera: bool,
    /// Realtime: the safe command once commands are older than this;
    /// lockstep: the frame is sent again after this long without its command.
    pub watchdog_s: f64,
    /// How far the clock skips after a restore or reset, seconds (more than
    /// oil_ros's SKIP_AHEAD_S, so that controllers see the new episode).
    pub episode_gap_s: f64,
}

impl Default for SimulatorParams {
    fn default() -> Self {
        SimulatorParams {
            mode: SimMode::Lockstep,
            track: None,
            track_file: None,
            max_steps: 0,
            camera: false,
            watchdog_s: 0.5,
            episode_gap_s: 1.0,
        }
    }
}

impl NodeParams for SimulatorParams {}
