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
use oil_params::Params;
use oil_ros::{convert, Executor, ObservationSync, ParameterServices, ParameterTable, RosArgs, RosNode, Throttle, Wake};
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

    /// Drives with `teacher` from the next frame on (a retuned one: its PID state starts over).
    pub fn set_teacher(&mut self, teacher: BoxedPolicy) {
        self.teacher = teacher;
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

/// What a running teacher may change (`ros2 param set /teacher_K steer_kp 2.0`):
/// the numbers of its section — gains, speeds, limits — checked as the
/// parameter file's are and in effect from the next frame (the PID's state
/// starts over); its name, character and the node's own parameters only
/// when it starts.
pub struct TeacherTuning {
    /// What the node answers on its parameter services.
    pub table: ParameterTable,
    /// Its section as it drives with it now.
    pub gains: Gains,
}

/// A teacher's section as it drives with it now.
pub struct Gains {
    /// The section's parameters.
    pub params: Params,
    /// Where the section came from, for errors.
    pub origin: String,
}

impl TeacherTuning {
    /// The tuning of teacher `k` as `config` starts it.
    pub fn of(config: &NodeConfig, params: &TeacherParams) -> Result<TeacherTuning, NodeError> {
        let k = params.teacher_id;
        let gains = crate::config::teacher_gains(&config.file, &config.overrides, k)?;
        let numbers: Vec<String> = gains.entries().filter(|(_, v, _)| v.is_number()).map(|(n, _, _)| n.to_string()).collect();
        let table = config.parameter_table(&format!("teacher_{k}"), params, &|name| numbers.iter().any(|n| n == name))?;
        Ok(TeacherTuning { table, gains: Gains { params: gains, origin: format!("{}: teacher_{k}", config.file.origin()) } })
    }
}

impl Gains {
    /// Builds the teacher `changes` make and drives with it; a teacher that
    /// does not build (a negative limit, ...) is refused with the reason.
    pub fn retune(&mut self, logic: &mut TeacherNode, vehicle: VehicleKind, changes: &[oil_ros::parameters::Change]) -> Result<(), String> {
        let mut gains = self.params.clone();
        for (name, value) in changes {
            gains.insert(name.clone(), oil_ros::parameters::json_of_value(value), "ros2 param set");
        }
        let teacher = crate::config::teacher_from(&gains, vehicle, &self.origin).map_err(|e| e.to_string())?;
        logic.set_teacher(teacher);
        self.params = gains;
        Ok(())
    }
}

/// Runs teacher `params.teacher_id` of `vehicle` over DDS until stopped, its
/// gains changeable through `tuning`; returns its summary.
pub fn spin(
    mut logic: TeacherNode,
    vehicle: VehicleKind,
    params: &TeacherParams,
    ros: RosArgs,
    tuning: TeacherTuning,
) -> Result<serde_json::Value, NodeError> {
    let TeacherTuning { mut table, mut gains } = tuning;
    let id = params.teacher_id;
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut node = RosNode::new(&format!("teacher_{id}"), ros)?;
    let mut inputs = ObservationInputs::new(&mut node, &mut exec)?;
    let out = CommandPub::new(&mut node, vehicle, &topics::teacher_cmd(id))?;
    exec.report_health(&mut node, vehicle.as_str())?;
    exec.health().set("teacher_id", id);
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    loop {
        match exec.wait(None)? {
            Wake::Stop => break,
            Wake::Idle => {
                tracing::info!(max_idle_s = params.max_idle_s, "no input; exiting");
                break;
            }
            Wake::Ready | Wake::Deadline => {}
        }
        services.serve(&mut table, &mut |changes| gains.retune(&mut logic, vehicle, changes));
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
    let tuning = TeacherTuning::of(&config, &params)?;
    spin(logic, config.vehicle, &params, config.ros_for(&format!("teacher_{id}"))?, tuning)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{frame, ConstantPolicy};
    use ros2_client::parameters::ParameterValue;

    #[test]
    fn a_retuned_teacher_drives_with_its_new_speed_and_a_bad_value_keeps_the_old_teacher() {
        let args: Vec<String> = ["--ros-args", "-p", "teacher_id:=1"].iter().map(|a| a.to_string()).collect();
        let config = NodeConfig::for_node::<TeacherParams>(&args).unwrap();
        let params: TeacherParams = config.params("teacher_1").unwrap();
        let TeacherTuning { table, mut gains } = TeacherTuning::of(&config, &params).unwrap();
        let mut node = TeacherNode::new(config.teacher(1).unwrap(), 1.0 / 60.0);
        let throttle = |node: &mut TeacherNode, t: f64| {
            let (p, o) = frame(t);
            node.on_path(p);
            node.on_odometry(o);
            match node.command().unwrap().0 {
                Command::Car(c) => c.throttle,
                other => panic!("{other:?}"),
            }
        };
        let before = throttle(&mut node, 1.0);
        // Teacher 1 cruises at 12 m/s: at 10 m/s it asks for full throttle; told to cruise at 4 m/s it brakes.
        let mut table = table;
        table.set(&[("cruise_speed".into(), ParameterValue::Double(4.0))], &mut |c| gains.retune(&mut node, VehicleKind::Car, c)).unwrap();
        let after = throttle(&mut node, 1.1);
        assert!(after < before, "cruise_speed 4 m/s: throttle {after} < {before}");
        assert_eq!(gains.params.get("cruise_speed"), Some(&serde_json::json!(4.0)));
        let err = table
            .set(&[("min_speed".into(), ParameterValue::Double(-1.0))], &mut |c| gains.retune(&mut node, VehicleKind::Car, c))
            .unwrap_err();
        assert!(err.contains("min_speed") && err.contains("teacher_1"), "{err}");
        assert_eq!(throttle(&mut node, 1.2), after, "the retuned teacher still drives");
        assert!(!table.check("teacher_id", &ParameterValue::Integer(2)).unwrap_err().is_empty(), "read only");
        assert!(table.check("name", &ParameterValue::String("x".into())).is_err(), "its name only at start");
    }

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
