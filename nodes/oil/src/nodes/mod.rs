//! `oil node NAME --ros-args ...`: the ROS 2 nodes of `oil-nodes` (the
//! supervisor with its `supervisor` feature); the lean `oil-vehicle` binary
//! runs the vehicle's nodes of the same crate.
//!
//! Parameters: `--params-file FILE` (a ROS 2 parameter file; default: the
//! embedded params/<vehicle>.yaml) and `-p name:=value`. A node's own
//! parameters (a typed struct per node in `oil-nodes`; `vehicle` and
//! `use_sim_time` for all) come from its section of the file and from `-p`;
//! any other `-p` is a parameter of the simulator configuration
//! (`-p rate_hz:=30`), checked there.

use anyhow::{bail, Result};
use clap::Args;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Args)]
pub struct NodeArgs {
    /// simulator, teacher_pid, control, publish_model, supervisor, rollout_worker, perception or foxglove_bridge.
    pub name: String,
    /// `--ros-args -r from:=to -p name:=value --params-file FILE ...`
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub args: Vec<String>,
}

/// Set when SIGINT or SIGTERM arrives (the executor's handler); whoever holds it finishes and exits cleanly.
pub fn shutdown_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    oil_ros::signals::stop_on_signals(&flag)?;
    Ok(flag)
}

/// True once a shutdown was requested.
pub fn stopping(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}

pub fn run(a: NodeArgs) -> Result<()> {
    match a.name.as_str() {
        "simulator" => Ok(oil_nodes::simulator::main(&a.args)?),
        "teacher_pid" => Ok(oil_nodes::teacher::main(&a.args)?),
        "control" => Ok(oil_nodes::control::main(&a.args)?),
        "publish_model" => Ok(oil_nodes::publish_model::main(&a.args)?),
        "supervisor" => Ok(oil_nodes::supervisor::main(&a.args)?),
        "rollout_worker" => Ok(oil_nodes::rollout_worker::main(&a.args)?),
        "perception" => Ok(oil_nodes::perception::main(&a.args)?),
        "foxglove_bridge" => Ok(oil_nodes::foxglove_bridge::main(&a.args)?),
        other => bail!("unknown node `{other}`: simulator, teacher_pid, control, publish_model, supervisor, rollout_worker, perception or foxglove_bridge"),
    }
}
