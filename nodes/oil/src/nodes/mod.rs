//! `oil node NAME --ros-args ...`: the ROS 2 nodes. teacher_pid, control,
//! perception and publish_model are types of `oil-nodes`, built here from
//! the parameter file and `-p`; the simulator and the supervisor live here,
//! on the same executor of `oil-ros`.
//!
//! Parameters: `--params-file FILE` (a ROS 2 parameter file; default: the
//! embedded params/<vehicle>.yaml) and `-p name:=value`. A node's own
//! parameters (a typed struct per node in `oil-nodes`; `vehicle` and
//! `use_sim_time` for all) come from its section of the file and from `-p`;
//! any other `-p` is a parameter of the simulator configuration
//! (`-p rate_hz:=30`), checked there.

pub mod control;
pub mod graph_world;
pub mod perception;
pub mod publish_model;
pub mod simulator;
pub mod supervisor;
pub mod teacher;

use crate::setup::{Setup, VehicleArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::VehicleKind;
use oil_nodes::params::NodeParams;
use oil_params::Params;
use oil_ros::RosArgs;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Args)]
pub struct NodeArgs {
    /// simulator, teacher_pid, control, publish_model, supervisor or perception.
    pub name: String,
    /// `--ros-args -r from:=to -p name:=value --params-file FILE ...`
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub args: Vec<String>,
}

/// A node's own parameters and the configuration they select.
pub struct NodeSetup {
    pub ros: RosArgs,
    pub setup: Setup,
    /// The node's own `-p` parameters, by name.
    pub own: BTreeMap<String, String>,
}

impl NodeSetup {
    /// Splits `-p` into the node's `own` keys and simulator parameters, and
    /// reads the parameter file for the vehicle given by `-p vehicle:=`.
    pub fn new(args: &[String], own_keys: &[&str]) -> Result<NodeSetup> {
        let (ros, rest) = RosArgs::parse(args)?;
        if !rest.is_empty() {
            bail!("unexpected arguments {rest:?}: node arguments go after --ros-args");
        }
        let mut own = BTreeMap::new();
        let mut overrides = Vec::new();
        for p in &ros.params {
            let Some((k, v)) = p.split_once(":=") else { bail!("`-p {p}`: expected name:=value") };
            if k == "vehicle" || k == "use_sim_time" || own_keys.contains(&k) {
                own.insert(k.to_string(), v.to_string());
            } else {
                overrides.push(format!("simulator.{p}"));
            }
        }
        let vehicle: VehicleKind =
            own.get("vehicle").map(|v| v.parse()).transpose().map_err(|e| anyhow::anyhow!("-p vehicle: {e}"))?.unwrap_or(VehicleKind::Car);
        if ros.params_files.len() > 1 {
            bail!("one --params-file at most (got {})", ros.params_files.len());
        }
        let setup = VehicleArgs { vehicle, params: ros.params_files.first().cloned(), overrides }.setup()?;
        Ok(NodeSetup { ros, setup, own })
    }

    /// The node whose own parameters are `P`'s fields.
    pub fn for_node<P: NodeParams>(args: &[String]) -> Result<NodeSetup> {
        let names = P::names();
        NodeSetup::new(args, &names.iter().map(String::as_str).collect::<Vec<_>>())
    }

    /// The node's own parameters `P`: its section `node` of the parameter
    /// file (namespaced as `--ros-args` says), then `-p`.
    pub fn params<P: NodeParams>(&self, node: &str) -> Result<P> {
        let fqn = format!("{}/{node}", self.ros.namespace_or_root().trim_end_matches('/'));
        let mut p = self.setup.file.params_for(&fqn);
        let mut cli = Params::new("command line (-p)");
        for (k, v) in &self.own {
            cli.apply_override(&format!("{k}:={v}"))?;
        }
        p.merge(&cli);
        Ok(P::from_params(&p)?)
    }

    /// Own parameter `key` parsed, or `default`.
    pub fn get<T: std::str::FromStr>(&self, key: &str, default: T) -> Result<T>
    where
        T::Err: std::fmt::Display,
    {
        match self.own.get(key) {
            None => Ok(default),
            Some(v) => v.parse().map_err(|e| anyhow::anyhow!("parameter {key}:=`{v}`: {e}")),
        }
    }
}

/// Wall-clock time in nanoseconds since the Unix epoch: a bag's log time.
pub fn wall_clock_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// Set when SIGINT or SIGTERM arrives; nodes finish their loop and exit cleanly.
pub fn shutdown_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag)).context("installing the signal handler")?;
    }
    Ok(flag)
}

/// True once a shutdown was requested.
pub fn stopping(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}

pub fn run(a: NodeArgs) -> Result<()> {
    match a.name.as_str() {
        "simulator" => simulator::run(&a.args),
        "teacher_pid" => teacher::run(&a.args),
        "control" => control::run(&a.args),
        "publish_model" => publish_model::run(&a.args),
        "supervisor" => supervisor::run(&a.args),
        "perception" => perception::run(&a.args),
        other => bail!("unknown node `{other}`: simulator, teacher_pid, control, publish_model, supervisor or perception"),
    }
}
