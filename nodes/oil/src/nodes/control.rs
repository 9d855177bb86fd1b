//! `oil node control`: the learned controller ([`oil_nodes::control`]),
//! starting from a model directory or from the safe command.
//!
//! Own parameters: `vehicle` and [`ControlParams`]: `model` (a model
//! directory from `oil train`; without one the node sends the safe command
//! until a ControlModel comes), `max_idle_s` (exit after this long without
//! input; 0 = never).

use super::NodeSetup;
use crate::model_dir;
use anyhow::Result;
use oil_nodes::control::{self, ControlNode, ControlParams};

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<ControlParams>(args)?;
    let params: ControlParams = ns.params("control")?;
    let vehicle = ns.setup.vehicle;
    let policy = params.model.as_deref().map(|dir| model_dir::load_policy(std::path::Path::new(dir), vehicle)).transpose()?;
    control::spin(ControlNode::new(vehicle, policy, ns.setup.sim.dt()), &params, ns.ros.clone())?;
    Ok(())
}
