//! `oil node teacher_pid`: one PID teacher ([`oil_nodes::teacher`]) with
//! its gains from the parameter file's `teacher_K` section.
//!
//! Own parameters: `vehicle` (car|uav) and [`TeacherParams`]: `teacher_id`
//! (1-5), `max_idle_s` (exit after this long without input; 0 = never).

use super::NodeSetup;
use anyhow::Result;
use oil_nodes::teacher::{self, TeacherNode, TeacherParams};

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<TeacherParams>(args)?;
    let pre: TeacherParams = ns.params("teacher_pid")?;
    let params: TeacherParams = ns.params(&format!("teacher_{}", pre.teacher_id))?;
    let logic = TeacherNode::new(ns.setup.teacher(params.teacher_id)?, ns.setup.sim.dt());
    teacher::spin(logic, ns.setup.vehicle, &params, ns.ros.clone())?;
    Ok(())
}
