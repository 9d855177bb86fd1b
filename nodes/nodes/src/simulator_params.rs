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
    /// Realtime: the safe command once the newest command arrived longer ago
    /// than this. It applies at the next step, so within `watchdog_s` plus one
    /// step of the last command (0.08 + 1/60 = 0.097 s at 60 Hz).
    pub watchdog_s: f64,
    /// Realtime: while a frame's command has not come, its odometry and
    /// waypoints are sent again this often until the step (a lost sample,
    /// either way, is answered within the step instead of missing it); 0 = never.
    pub resend_s: f64,
    /// Lockstep: the frame (camera included) is sent again after this long without its command.
    pub lockstep_resend_s: f64,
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
            watchdog_s: 0.08,
            resend_s: 0.004,
            lockstep_resend_s: 0.5,
            episode_gap_s: 1.0,
        }
    }
}

impl NodeParams for SimulatorParams {}

impl SimulatorParams {
    /// Refuses timings that cannot work: a watchdog or lockstep resend that is
    /// not a positive number of seconds, a negative or non-finite `resend_s`.
    pub fn check(&self) -> Result<(), crate::NodeError> {
        let bad = |name: &str, v: f64, want: &str| crate::NodeError::Config(format!("parameter {name}:=`{v}`: {want}"));
        for (name, v) in [("watchdog_s", self.watchdog_s), ("lockstep_resend_s", self.lockstep_resend_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v, "a positive number of seconds"));
            }
        }
        if !(self.resend_s.is_finite() && self.resend_s >= 0.0) {
            return Err(bad("resend_s", self.resend_s, "seconds, 0 or more (0 = never)"));
        }
        Ok(())
    }
}
