//! `teacher_pid`: one PID teacher as a ROS 2 node. Inputs: `/waypoints`
//! (nav_msgs/Path) and `/odom` (nav_msgs/Odometry); when both of one stamp
//! are in it publishes its command, with that stamp, on `/teacher_K/cmd`
//! (remap it to `/cmd` to drive the simulator directly). A Path that is not
//! five finite poses is dropped with a warning (at most one a second) and
//! the node keeps running.

use crate::command_topics::CommandPub;
use crate::config::NodeConfig;
use crate::observation_inputs::{LastAnswer, ObservationInputs, Observes};
use crate::params::NodeParams;
use crate::NodeError;
use oil_core::{BoxedPolicy, Command, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::topics;
use oil_ros::{convert, Executor, ObservationSync, RosArgs, RosNode, Throttle, Wake};
use serde::{Deserialize, Serialize};

/// The node's own parameters (the PID gains are the `teacher_K` section's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeacherParams {
    /// Which teacher, 1 to 5.
    pub teacher_id: usize,
    /// Exit after this long without input, seconds; 0 = never.
    pub max_idle_s: f64,
}

impl Default for TeacherParams {
    fn default() -> Self {
        TeacherParams { teacher_id: 1, max_idle_s: 0.0 }
    }
}

impl NodeParams for TeacherParams {}

/// A teacher answering observations: the node's logic, without DDS.
pub struct TeacherNode {
    teacher: BoxedPolicy,
    sync: ObservationSync,
    answers: LastAnswer,
    dt_default: f64,
    sent: u64,
    dropped: u64,
    warnings: Throttle,
}

impl Observes for TeacherNode {
    fn sync(&mut self) -> &mut ObservationSync {
        &mut self.sync
    }
}

impl TeacherNode {
    /// Drives with `teacher`; `dt` is the simulator's step, used where the
    /// stamps' spacing agrees with it.
    pub fn new(teacher: BoxedPolicy, dt: f32) -> TeacherNode {
        TeacherNode {
            teacher,
            sync: ObservationSync::new(),
            answers: LastAnswer::default(),
            dt_default: dt as f64,
            sent: 0,
            dropped: 0,
            warnings: Throttle::per_second(),
        }
    }

    /// Output: the command for the newest stamp with both inputs in, if any;
    /// else the last command again when its frame came again.
    pub fn command(&mut self) -> Option<(Command, Time)> {
        let fresh = self.fresh_command();
        self.answers.answer(fresh, &mut self.sync)
    }

    fn fresh_command(&mut self) -> Option<(Command, Time)> {
        let mut previous = self.sync.last();
        let (stamp, path, odom) = self.sync.take_ready()?;
        if self.sync.take_restarted() {
            self.teacher.reset();
            previous = None;
        }
        match convert::observation(&path, &odom) {
            Ok(obs) => {
                // The stamps' spacing, or the simulator's own step where they agree
                // (stamps are rounded to the nanosecond), so that a lockstep run
                // over DDS computes exactly what the same teacher does in process.
                let measured = previous.map(|l| stamp.as_secs_f64() - l.as_secs_f64()).unwrap_or(self.dt_default);
                let dt = if (measured - self.dt_default).abs() < 1e-6 { self.dt_default } else { measured.max(1e-4) };
                self.sent += 1;
                Some((self.teacher.act(&obs, dt as f32), stamp))
            }
            Err(e) => {
                self.dropped += 1;
                if self.warnings.ready() {
                    tracing::warn!(error = %e, dropped = self.dropped, "waypoints dropped");
                }
                None
            }
        }
    }

    /// What the node prints on exit.
    pub fn summary(&self, name: &str) -> serde_json::Value {
        serde_json::json!({ "node": name, "commands": self.sent, "repeated": self.answers.repeats(), "dropped": self.dropped })
    }

    /// Its counts in the node's `/diagnostics`: dropped waypoints are a problem.
    pub fn report(&self, h: &mut oil_ros::Health) {
        h.total("commands", self.sent);
        h.total("repeated_answers", self.answers.repeats());
        h.problem_total("dropped_waypoints", self.dropped);
    }
}

/// Runs teacher `params.teacher_id` of `vehicle` over DDS until stopped; returns its summary.
pub fn spin(mut logic: TeacherNode, vehicle: VehicleKind, params: &TeacherParams, ros: RosArgs) -> Result<serde_json::Value, NodeError> {
    let id = params.teacher_id;
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut node = RosNode::new(&format!("teacher_{id}"), ros)?;
    let mut inputs = ObservationInputs::new(&mut node, &mut exec)?;
    let out = CommandPub::new(&mut node, vehicle, &topics::teacher_cmd(id))?;
    exec.report_health(&mut node, vehicle.as_str())?;
    exec.health().set("teacher_id", id);
    loop {
        match exec.wait(None)? {
            Wake::Stop => break,
            Wake::Idle => {
                tracing::info!(max_idle_s = params.max_idle_s, "no input; exiting");
                break;
            }
            Wake::Ready | Wake::Deadline => {}
        }
        inputs.drain_into(&mut logic, &mut exec);
        if let Some((cmd, stamp)) = logic.command() {
            out.send(&cmd, stamp, exec.health());
        }
        logic.report(exec.health());
    }
    let summary = logic.summary(node.name());
    exec.finish(&summary);
    Ok(summary)
}

/// `teacher_pid` from its command line: `vehicle` and [`TeacherParams`]
/// (`teacher_id`, `max_idle_s`), its gains from the file's `teacher_K` section.
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<TeacherParams>(args)?;
    let id = config.params::<TeacherParams>("teacher_pid")?.teacher_id;
    let params: TeacherParams = config.params(&format!("teacher_{id}"))?;
    let logic = TeacherNode::new(config.teacher(params.teacher_id)?, config.sim.dt());
    spin(logic, config.vehicle, &params, config.ros_for(&format!("teacher_{id}"))?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{frame, ConstantPolicy};

    #[test]
    fn a_teacher_answers_each_stamp_once_when_both_inputs_are_in() {
        let mut node = TeacherNode::new(Box::new(ConstantPolicy::new(VehicleKind::Car)), 1.0 / 60.0);
        let (path, odom) = frame(1.0);
        node.on_path(path);
        assert!(node.command().is_none(), "odometry of that stamp missing");
        node.on_odometry(odom);
        let (cmd, stamp) = node.command().expect("a command for the stamp");
        assert_eq!(stamp.as_secs_f64(), 1.0);
        assert!(matches!(cmd, Command::Car(_)));
        assert!(node.command().is_none(), "each stamp is answered once");
        assert_eq!(node.summary("teacher_1")["commands"], 1);
    }

    #[test]
    fn a_frame_sent_again_gets_the_same_command_again_without_running_the_teacher() {
        let policy = ConstantPolicy::new(VehicleKind::Car);
        let acts = policy.acts();
        let mut node = TeacherNode::new(Box::new(policy), 1.0 / 60.0);
        let (path, odom) = frame(1.0);
        node.on_path(path.clone());
        node.on_odometry(odom.clone());
        let first = node.command().expect("the frame's command");
        // The simulator did not get it and sends the frame again: the same answer, the PID not stepped twice.
        node.on_odometry(odom.clone());
        node.on_path(path.clone());
        assert_eq!(node.command(), Some(first));
        assert!(node.command().is_none(), "once per repeat");
        assert_eq!(acts.load(std::sync::atomic::Ordering::Relaxed), 1, "the teacher acted once");
        let s = node.summary("teacher_1");
        assert_eq!((s["commands"].as_u64(), s["repeated"].as_u64()), (Some(1), Some(1)));
        // A frame older than the last one is no repeat.
        let (old_path, old_odom) = frame(0.5);
        node.on_path(old_path);
        node.on_odometry(old_odom);
        assert!(node.command().is_none());
    }

    #[test]
    fn a_path_of_the_wrong_length_is_dropped_and_the_teacher_keeps_answering() {
        let mut node = TeacherNode::new(Box::new(ConstantPolicy::new(VehicleKind::Car)), 1.0 / 60.0);
        let (mut bad, odom) = frame(1.0);
        bad.poses.truncate(3);
        node.on_path(bad);
        node.on_odometry(odom);
        assert!(node.command().is_none());
        let (path, odom) = frame(1.1);
        node.on_path(path);
        node.on_odometry(odom);
        assert!(node.command().is_some());
        let s = node.summary("teacher_1");
        assert_eq!((s["commands"].as_u64(), s["dropped"].as_u64()), (Some(1), Some(1)));
    }

    #[test]
    fn time_that_skips_ahead_resets_the_teacher() {
        let policy = ConstantPolicy::new(VehicleKind::Car);
        let resets = policy.resets();
        let mut node = TeacherNode::new(Box::new(policy), 1.0 / 60.0);
        for t in [1.0, 1.0 + 1.0 / 60.0, 3.0] {
            let (p, o) = frame(t);
            node.on_path(p);
            node.on_odometry(o);
            assert!(node.command().is_some());
        }
        assert_eq!(resets.load(std::sync::atomic::Ordering::Relaxed), 1, "a gap of 2 s is a new episode");
    }
}
