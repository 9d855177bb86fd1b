//! Turns files and flags into the libraries' configuration: parameter files
//! (embedded default or `--params`), tracks (`oil_nodes::tracks`: the
//! embedded sets or `--track`), teachers and policies named on the command line.

use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::{BoxedPolicy, VehicleKind};
use oil_params::{ParamFile, Params};
use oil_sim::protocol::ProtocolConfig;
use oil_sim::SimConfig;
use std::path::PathBuf;

/// Number of PID teachers per vehicle.
pub use oil_nodes::config::NUM_TEACHERS;

/// Flags shared by every command that runs a vehicle.
#[derive(Args, Debug, Clone)]
pub struct VehicleArgs {
    /// Vehicle: car or uav.
    #[arg(long, default_value = "car")]
    pub vehicle: VehicleKind,
    /// ROS 2 parameter file (default: the embedded params/<vehicle>.yaml).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Parameter override `node.name:=value`, e.g. `simulator.rate_hz:=30` (repeatable).
    #[arg(short = 'p', long = "param", value_name = "NODE.NAME:=VALUE")]
    pub overrides: Vec<String>,
}

/// Everything a vehicle run needs.
pub struct Setup {
    pub vehicle: VehicleKind,
    pub file: ParamFile,
    pub overrides: Vec<String>,
    pub sim: SimConfig,
    pub protocol: ProtocolConfig,
}

impl VehicleArgs {
    /// Reads the parameter file and builds the configuration.
    pub fn setup(&self) -> Result<Setup> {
        let file = oil_nodes::config::read_param_file(self.params.as_deref(), self.vehicle)?;
        Setup::from_file(self.vehicle, file, self.overrides.clone())
    }
}

impl Setup {
    /// The configuration `file` and `overrides` give `vehicle`.
    pub fn from_file(vehicle: VehicleKind, file: ParamFile, overrides: Vec<String>) -> Result<Setup> {
        let sim = oil_nodes::config::sim_config(&file, &overrides, vehicle)?;
        Setup::assemble(vehicle, file, overrides, sim)
    }

    /// The same with the simulator configuration already read from them.
    pub fn assemble(vehicle: VehicleKind, file: ParamFile, overrides: Vec<String>, sim: oil_sim::SimConfig) -> Result<Setup> {
        let mut setup = Setup { vehicle, file, overrides, sim, protocol: ProtocolConfig::default() };
        setup.protocol = setup.node_params("evaluator")?.overlay_on(&ProtocolConfig::default())?;
        Ok(setup)
    }

    /// The perception model at `path` (`--perception` and the like), refused
    /// when it predicts another vehicle's waypoints.
    pub fn perception_model(&self, path: Option<&std::path::Path>) -> Result<Option<oil_perception::PerceptionModel>> {
        let Some(path) = path else { return Ok(None) };
        let m = oil_perception::PerceptionModel::from_file(path)?;
        if m.vehicle() != self.vehicle {
            bail!("the perception model is for the {}, not the {} ({})", m.vehicle(), self.vehicle, path.display());
        }
        Ok(Some(m))
    }

    /// The parameters of node `name`, with `-p name.param:=value` overrides applied.
    pub fn node_params(&self, name: &str) -> Result<Params> {
        Ok(oil_nodes::config::node_params(&self.file, &self.overrides, name)?)
    }

    /// Teacher `k` (1-based) as a policy.
    pub fn teacher(&self, k: usize) -> Result<BoxedPolicy> {
        Ok(oil_nodes::config::teacher(&self.file, &self.overrides, self.vehicle, k)?)
    }

    /// All five teachers, in order.
    pub fn teachers(&self) -> Result<Vec<BoxedPolicy>> {
        (1..=NUM_TEACHERS).map(|k| self.teacher(k)).collect()
    }

    /// The policies named by `--policy`: `teacher:K`, `teacher:1,3,4`, `teachers` or `model:DIR`.
    pub fn policies(&self, spec: &str) -> Result<Vec<BoxedPolicy>> {
        let spec = spec.trim();
        if spec == "teachers" {
            return self.teachers();
        }
        if let Some(list) = spec.strip_prefix("teacher:") {
            return list
                .split(',')
                .map(|k| {
                    let k: usize = k.trim().parse().with_context(|| format!("`{k}` in --policy {spec} is not a teacher number"))?;
                    self.teacher(k)
                })
                .collect();
        }
        if let Some(dir) = spec.strip_prefix("model:") {
            return Ok(vec![oil_learn::model_dir::load_policy(std::path::Path::new(dir), self.vehicle)?]);
        }
        bail!("unknown policy `{spec}`: use teacher:K (K = 1..{NUM_TEACHERS}), teacher:1,3,4, teachers or model:DIR")
    }
}

/// Tracks: the committed sets (compiled in), `--track` files, a track by name.
pub use oil_nodes::tracks::{find_track, load_track_file, load_tracks};
