//! Turns files and flags into the libraries' configuration: parameter files
//! (embedded default or `--params`), tracks (embedded default set or
//! `--track`), teachers and policies named on the command line.

use crate::defaults::{self, Split};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::{BoxedPolicy, VehicleKind};
use oil_params::{ParamFile, Params};
use oil_sim::protocol::ProtocolConfig;
use oil_sim::{SimConfig, Track};
use oil_teacher::{CarTeacher, CarTeacherConfig, UavTeacher, UavTeacherConfig};
use std::path::PathBuf;

/// Number of PID teachers per vehicle.
pub const NUM_TEACHERS: usize = 5;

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
        let (origin, text) = match &self.params {
            Some(p) => {
                (p.display().to_string(), std::fs::read_to_string(p).with_context(|| format!("reading parameter file {}", p.display()))?)
            }
            None => {
                let (path, text) = defaults::params(self.vehicle);
                (format!("{path} (embedded)"), text.to_string())
            }
        };
        let file = ParamFile::parse(&text, &origin)?;
        let mut setup = Setup {
            vehicle: self.vehicle,
            file,
            overrides: self.overrides.clone(),
            sim: SimConfig::default(),
            protocol: ProtocolConfig::default(),
        };
        let sim = setup.node_params("simulator")?.overlay_on(&SimConfig::for_vehicle(self.vehicle))?;
        sim.validate().map_err(|e| anyhow::anyhow!("{origin}: simulator: {e}"))?;
        setup.sim = sim;
        setup.protocol = setup.node_params("evaluator")?.overlay_on(&ProtocolConfig::default())?;
        Ok(setup)
    }
}

impl Setup {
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
        let mut p = self.file.params_for(&format!("/{name}"));
        let prefix = format!("{name}.");
        for o in &self.overrides {
            if let Some(rest) = o.strip_prefix(&prefix) {
                p.apply_override(rest)?;
            } else if !o.contains('.') || o.split_once(":=").is_none() {
                bail!("override `{o}` must be node.param:=value");
            }
        }
        Ok(p)
    }

    /// Teacher `k` (1-based) as a policy.
    pub fn teacher(&self, k: usize) -> Result<BoxedPolicy> {
        if !(1..=NUM_TEACHERS).contains(&k) {
            bail!("teacher {k} does not exist: teachers are 1 to {NUM_TEACHERS}");
        }
        // The section also holds the teacher node's own parameters (max_idle_s, ...): not gains.
        let node_own = <oil_nodes::teacher::TeacherParams as oil_nodes::params::NodeParams>::names();
        let params = self.node_params(&format!("teacher_{k}"))?.retain(|name| !node_own.iter().any(|n| n == name));
        if params.names().next().is_none() {
            bail!("{}: no `teacher_{k}` section", self.file.origin());
        }
        Ok(match self.vehicle {
            VehicleKind::Car => Box::new(CarTeacher::new(params.deserialize::<CarTeacherConfig>()?)),
            VehicleKind::Uav => Box::new(UavTeacher::new(params.deserialize::<UavTeacherConfig>()?)),
        })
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
            return Ok(vec![crate::model_dir::load_policy(std::path::Path::new(dir), self.vehicle)?]);
        }
        bail!("unknown policy `{spec}`: use teacher:K (K = 1..{NUM_TEACHERS}), teacher:1,3,4, teachers or model:DIR")
    }
}

/// Loads the tracks given with `--track`, or the committed set `split` of `vehicle`.
pub fn load_tracks(vehicle: VehicleKind, files: &[PathBuf], split: Split) -> Result<Vec<Track>> {
    if files.is_empty() {
        return defaults::TRACKS
            .iter()
            .filter(|t| t.vehicle == vehicle && t.split == split)
            .map(|t| Ok(Track::from_yaml_for(t.text, t.path, vehicle)?))
            .collect();
    }
    files.iter().map(|f| load_track_file(f, Some(vehicle))).collect()
}

/// The track in `file`: checked to be for `vehicle`, or (`None`) for
/// whichever vehicle the file names.
pub fn load_track_file(file: &std::path::Path, vehicle: Option<VehicleKind>) -> Result<Track> {
    let text = std::fs::read_to_string(file).with_context(|| format!("reading track file {}", file.display()))?;
    let origin = file.display().to_string();
    Ok(match vehicle {
        Some(vehicle) => Track::from_yaml_for(&text, &origin, vehicle)?,
        None => Track::from_yaml(&text, &origin)?,
    })
}

/// The track in `file`, or the committed track called `name` (test tracks,
/// then training tracks; no name: the first test track).
pub fn find_track(vehicle: VehicleKind, name: Option<&str>, file: Option<&std::path::Path>) -> Result<Track> {
    if let Some(f) = file {
        return Ok(load_tracks(vehicle, &[f.to_path_buf()], Split::Test)?.remove(0));
    }
    let all: Vec<Track> = load_tracks(vehicle, &[], Split::Test)?.into_iter().chain(load_tracks(vehicle, &[], Split::Train)?).collect();
    match name {
        None => all.into_iter().next().context("no committed track"),
        Some(name) => {
            let names: Vec<String> = all.iter().map(|t| t.name().to_string()).collect();
            all.into_iter().find(|t| t.name() == name).with_context(|| format!("no {vehicle} track `{name}`: one of {}", names.join(", ")))
        }
    }
}
