//! `oil node NAME --ros-args ...`: the ROS 2 nodes. teacher_pid, control,
//! perception and publish_model are `oil-nodes`' (the lean `oil-vehicle`
//! binary runs the same); the simulator and the supervisor live here, on
//! the same executor of `oil-ros`.
//!
//! Parameters: `--params-file FILE` (a ROS 2 parameter file; default: the
//! embedded params/<vehicle>.yaml) and `-p name:=value`. A node's own
//! parameters (a typed struct per node in `oil-nodes`; `vehicle` and
//! `use_sim_time` for all) come from its section of the file and from `-p`;
//! any other `-p` is a parameter of the simulator configuration
//! (`-p rate_hz:=30`), checked there.

pub mod graph_world;
pub mod simulator;
pub mod supervisor;

use crate::setup::Setup;
use anyhow::{bail, Result};
use clap::Args;
use oil_nodes::config::NodeConfig;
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

/// A node's command line (`oil_nodes::config`) and the configuration it selects.
pub struct NodeSetup {
    pub config: NodeConfig,
    pub setup: Setup,
}

impl NodeSetup {
    /// The node whose own parameters are `P`'s fields: its command line and
    /// the parameter file for the vehicle given by `-p vehicle:=`.
    pub fn for_node<P: oil_nodes::params::NodeParams>(args: &[String]) -> Result<NodeSetup> {
        NodeSetup::from_config(NodeConfig::for_node::<P>(args)?)
    }

    /// The library configuration `config` selects (its simulator configuration as it read it).
    fn from_config(config: NodeConfig) -> Result<NodeSetup> {
        let setup = Setup::assemble(config.vehicle, config.file.clone(), config.overrides.clone(), config.sim.clone())?;
        Ok(NodeSetup { config, setup })
    }

    /// Own parameter `key` parsed, or `default`.
    pub fn get<T: std::str::FromStr>(&self, key: &str, default: T) -> Result<T>
    where
        T::Err: std::fmt::Display,
    {
        Ok(self.config.get(key, default)?)
    }
}

/// Set when SIGINT or SIGTERM arrives (the executor's handler); whoever holds it finishes and exits cleanly.
pub fn shutdown_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    oil_ros::executor::set_on_signals(&flag)?;
    Ok(flag)
}

/// True once a shutdown was requested.
pub fn stopping(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}

pub fn run(a: NodeArgs) -> Result<()> {
    match a.name.as_str() {
        "simulator" => simulator::run(&a.args),
        "teacher_pid" => Ok(oil_nodes::teacher::main(&a.args)?),
        "control" => Ok(oil_nodes::control::main(&a.args)?),
        "publish_model" => Ok(oil_nodes::publish_model::main(&a.args)?),
        "supervisor" => supervisor::run(&a.args),
        "perception" => Ok(oil_nodes::perception::main(&a.args)?),
        other => bail!("unknown node `{other}`: simulator, teacher_pid, control, publish_model, supervisor or perception"),
    }
}
