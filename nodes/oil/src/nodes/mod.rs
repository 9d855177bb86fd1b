//! `oil node NAME --ros-args ...`: the ROS 2 nodes, each a thin shell over
//! the libraries (simulator, PID teacher, learned controller), on the
//! runtime of `oil-ros`.
//!
//! Parameters: `--params-file FILE` (a ROS 2 parameter file; default: the
//! embedded params/<vehicle>.yaml) and `-p name:=value`. The node's own
//! parameters (below, per node; `vehicle` and `use_sim_time` for all) are
//! read from `-p`; any other `-p` is a parameter of the simulator
//! configuration (`-p rate_hz:=30`).

pub mod command_topics;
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

/// Moves every waiting Path and Odometry into `sync`; true when any arrived.
pub fn drain_inputs(
    paths: &ros2_client::Subscription<oil_msgs::nav_msgs::Path>,
    odoms: &ros2_client::Subscription<oil_msgs::nav_msgs::Odometry>,
    sync: &mut oil_ros::ObservationSync,
) -> bool {
    let mut got = false;
    while let Ok(Some((p, _))) = paths.take() {
        sync.push_path(p);
        got = true;
    }
    while let Ok(Some((o, _))) = odoms.take() {
        sync.push_odometry(o);
        got = true;
    }
    got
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
