//! `control`: the learned controller as a ROS 2 node. Inputs: `/waypoints`
//! and `/odom`, answered with a command of the same stamp on `/control/cmd`;
//! `/control_model` (oil_msgs/ControlModel, reliable + transient local),
//! whose network is loaded on a worker thread and swapped in between two
//! cycles, so no cycle is missed. A model of the wrong format, vehicle or
//! feature version, or one that does not load, is refused with a warning and
//! the running one stays. Every model received is answered on
//! `/control/model_status` (oil_msgs/ModelStatus, latched): swapped in and
//! driving, or refused and why — the OIL supervisor waits for it before it
//! lets the new network drive. Without a model, and for a Path that is not
//! five finite poses or non-finite odometry, the node sends the safe command
//! (brake, or level hover) for the stamp, with a warning at most once a second.

use crate::command_topics::CommandPub;
use crate::config::NodeConfig;
use crate::observation_inputs::{LastAnswer, ObservationInputs, Observes};
use crate::params::NodeParams;
use crate::NodeError;
use oil_core::{BoxedPolicy, Command, Observation, VehicleKind};
use oil_learn::{OnnxPolicy, FEATURE_VERSION};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::{ControlModel, ModelStatus};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::{convert, Executor, ObservationSync, ParameterServices, ParameterTable, RosArgs, RosNode, Throttle, Wake};
use ros2_client::parameters::ParameterValue;
use serde::{Deserialize, Serialize};
use std::sync::mpsc;

/// The node's own parameters.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlParams {
    /// A model directory from `oil train`; none = the safe command until a ControlModel comes.
    pub model: Option<String>,
    /// Exit after this long without input, seconds; 0 = never.
    pub max_idle_s: f64,
}

impl NodeParams for ControlParams {}

/// Checks a ControlModel's header fields and loads its network.
pub fn load_model(m: &ControlModel, vehicle: VehicleKind) -> Result<OnnxPolicy, String> {
    check_model(m, vehicle)?;
    OnnxPolicy::from_bytes(format!("model v{}", m.version), vehicle, &m.data, oil_learn::feature_len(vehicle)).map_err(|e| e.to_string())
}

/// Whether a ControlModel is an ONNX network for `vehicle` on this build's features.
pub fn check_model(m: &ControlModel, vehicle: VehicleKind) -> Result<(), String> {
    if m.format != "onnx" {
        return Err(format!("format `{}`, this node runs `onnx`", m.format));
    }
    if m.vehicle != vehicle.as_str() {
        return Err(format!("a {} model, this node drives a {vehicle}", m.vehicle));
    }
    if m.feature_version != FEATURE_VERSION {
        return Err(format!("feature version {}, this build uses {FEATURE_VERSION}", m.feature_version));
    }
    Ok(())
}

/// The controller's logic, without DDS.
pub struct ControlNode {
    vehicle: VehicleKind,
    policy: Option<BoxedPolicy>,
    version: Option<u32>,
    sync: ObservationSync,
    answers: LastAnswer,
    dt: f32,
    sent: u64,
    safe: u64,
    loaded: u64,
    refused: u64,
    warnings: Throttle,
}

impl Observes for ControlNode {
    fn sync(&mut self) -> &mut ObservationSync {
        &mut self.sync
    }
}

impl ControlNode {
    /// Drives `vehicle` with `policy` (or the safe command until a model
    /// comes) at the control period `dt`.
    pub fn new(vehicle: VehicleKind, policy: Option<BoxedPolicy>, dt: f32) -> ControlNode {
        ControlNode {
            vehicle,
            policy,
            version: None,
            sync: ObservationSync::new(),
            answers: LastAnswer::default(),
            dt,
            sent: 0,
            safe: 0,
            loaded: 0,
            refused: 0,
            warnings: Throttle::per_second(),
        }
    }

    /// Input: a model `version` the loader finished, loaded or refused.
    /// Output: the ModelStatus that answers it, stamped `now`.
    pub fn on_model_loaded(&mut self, version: u32, loaded: Result<BoxedPolicy, String>, now: Time) -> ModelStatus {
        let message = match loaded {
            Ok(p) => {
                self.policy = Some(p);
                self.version = Some(version);
                self.loaded += 1;
                tracing::info!(version, "control model swapped in");
                String::new()
            }
            Err(e) => {
                self.refused += 1;
                tracing::warn!(version, error = %e, "control model refused; the running one stays");
                e
            }
        };
        ModelStatus { header: Header::new(now, ""), version, active: message.is_empty(), message }
    }

    /// A set of parameter `model` (`ros2 param set /control model DIR`): the
    /// model directory is loaded and drives from the next frame; one that
    /// does not load (missing, another vehicle's, not ONNX) is refused with
    /// the reason and the running model stays.
    pub fn on_model_parameter(&mut self, changes: &[oil_ros::parameters::Change]) -> Result<(), String> {
        for (name, value) in changes {
            let ParameterValue::String(dir) = value else { return Err(format!("`{name}` is a model directory")) };
            if dir.is_empty() {
                return Err("model:=``: a model directory from `oil train`".into());
            }
            let policy =
                oil_learn::model_dir::load_policy(std::path::Path::new(dir), self.vehicle).map_err(|e| format!("model:={dir}: {e}"))?;
            self.policy = Some(policy);
            self.version = None;
            self.loaded += 1;
            tracing::info!(model = %dir, "control model swapped in from its parameter");
        }
        Ok(())
    }

    /// The version of the network driving, if one came over `/control_model`.
    pub fn version(&self) -> Option<u32> {
        self.version
    }

    fn safe_command(&mut self, why: impl FnOnce() -> String) -> Command {
        if self.warnings.ready() {
            tracing::warn!("{}: safe command", why());
        }
        self.safe += 1;
        Command::safe(self.vehicle)
    }

    /// Output: the command for the newest stamp with both inputs in, if any;
    /// else the last command again when its frame came again.
    pub fn command(&mut self) -> Option<(Command, Time)> {
        let fresh = self.fresh_command();
        self.answers.answer(fresh, &mut self.sync)
    }

    fn fresh_command(&mut self) -> Option<(Command, Time)> {
        let (stamp, path, odom) = self.sync.take_ready()?;
        if self.sync.take_restarted() {
            if let Some(p) = self.policy.as_mut() {
                p.reset();
            }
        }
        let obs: Result<Observation, String> = convert::observation(&path, &odom).map_err(|e| e.to_string());
        let dt = self.dt;
        let cmd = match (&mut self.policy, obs) {
            (Some(p), Ok(o)) if o.is_finite() => p.act(&o, dt),
            (None, _) => self.safe_command(|| "no control model yet".into()),
            (_, Ok(_)) => self.safe_command(|| "non-finite odometry".into()),
            (_, Err(e)) => self.safe_command(|| format!("waypoints unusable ({e})")),
        };
        self.sent += 1;
        Some((cmd, stamp))
    }

    /// Its counts in the node's `/diagnostics`: safe commands (no model, or
    /// one that answered NaN) and refused models are problems; the model version.
    pub fn report(&self, h: &mut oil_ros::Health) {
        h.total("commands", self.sent);
        h.total("repeated_answers", self.answers.repeats());
        h.problem_total("safe_commands", self.safe);
        h.total("models_loaded", self.loaded);
        h.problem_total("models_refused", self.refused);
        h.set("model_version", self.version.map_or("none".to_string(), |v| v.to_string()));
    }

    /// What the node prints on exit.
    pub fn summary(&self, name: &str) -> serde_json::Value {
        serde_json::json!({ "node": name, "commands": self.sent, "repeated": self.answers.repeats(), "safe_commands": self.safe, "models_loaded": self.loaded, "models_refused": self.refused, "model_version": self.version })
    }
}

/// Runs the controller over DDS until stopped; returns its summary.
pub fn spin(
    mut logic: ControlNode,
    params: &ControlParams,
    ros: RosArgs,
    mut table: ParameterTable,
) -> Result<serde_json::Value, NodeError> {
    let vehicle = logic.vehicle;
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut node = RosNode::new("control", ros)?;
    let mut inputs = ObservationInputs::new(&mut node, &mut exec)?;
    let mut models = node.subscribe_to::<ControlModel>(&topics::CONTROL_MODEL)?;
    exec.watch(&mut models)?;
    let out = CommandPub::new(&mut node, vehicle, topics::CONTROL_CMD.name)?;
    let model_status = node.publish_on::<ModelStatus>(&topics::CONTROL_MODEL_STATUS)?;
    exec.report_health(&mut node, vehicle.as_str())?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    // Models load on a worker thread, which wakes the executor when one is done.
    let (to_loader, loader_in) = mpsc::channel::<ControlModel>();
    let (loaded_tx, loaded) = mpsc::channel::<(u32, Result<OnnxPolicy, String>)>();
    let waker = exec.waker();
    std::thread::spawn(move || {
        for m in loader_in {
            if loaded_tx.send((m.version, load_model(&m, vehicle))).is_err() {
                break;
            }
            if let Err(e) = waker.wake() {
                tracing::warn!(error = %e, "could not wake the control loop");
            }
        }
    });
    let mut unreadable = 0;
    loop {
        match exec.wait(None)? {
            Wake::Stop | Wake::Idle => break,
            Wake::Ready | Wake::Deadline => {}
        }
        drain(
            || models.take(),
            |(m, _)| {
                tracing::info!(version = m.version, bytes = m.data.len(), "control model received");
                let _ = to_loader.send(m);
            },
            &mut unreadable,
        );
        while let Ok((v, r)) = loaded.try_recv() {
            let status = logic.on_model_loaded(v, r.map(|p| Box::new(p) as BoxedPolicy), crate::wall_clock());
            if let Err(e) = model_status.publish(status) {
                tracing::warn!(error = %e, "model status not published");
            }
        }
        services.serve(&mut table, &mut |changes| logic.on_model_parameter(changes));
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

/// `control` from its command line: `vehicle` and [`ControlParams`]
/// (`model`, a model directory from `oil train`; `max_idle_s`).
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<ControlParams>(args)?;
    let params: ControlParams = config.params("control")?;
    let vehicle = config.vehicle;
    let policy = params.model.as_deref().map(|dir| oil_learn::model_dir::load_policy(std::path::Path::new(dir), vehicle)).transpose()?;
    let mut table = config.parameter_table("control", &params, &|name| name == "model")?;
    if table.get("model").is_none() {
        table.declare("model", ParameterValue::String(String::new()), true, "model: none yet (the safe command until one comes)");
    }
    spin(ControlNode::new(vehicle, policy, config.sim.dt()), &params, config.ros_for("control")?, table)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{frame, ConstantPolicy};

    #[test]
    fn without_a_model_the_controller_sends_the_safe_command_for_each_stamp() {
        let mut node = ControlNode::new(VehicleKind::Uav, None, 1.0 / 60.0);
        let (p, o) = frame(2.0);
        node.on_path(p);
        node.on_odometry(o);
        let (cmd, stamp) = node.command().unwrap();
        assert_eq!((cmd, stamp.as_secs_f64()), (Command::safe(VehicleKind::Uav), 2.0));
        assert_eq!(node.summary("control")["safe_commands"], 1);
    }

    #[test]
    fn a_refused_model_is_answered_and_the_running_one_stays() {
        let mut node = ControlNode::new(VehicleKind::Car, Some(Box::new(ConstantPolicy::new(VehicleKind::Car))), 1.0 / 60.0);
        let ok = node.on_model_loaded(3, Ok(Box::new(ConstantPolicy::new(VehicleKind::Car))), Time::from_secs_f64(5.0));
        assert!(ok.active && ok.message.is_empty() && ok.version == 3);
        let no = node.on_model_loaded(4, Err("a uav model, this node drives a car".into()), Time::from_secs_f64(6.0));
        assert!(!no.active && no.message.contains("uav model"));
        assert_eq!(node.version(), Some(3), "the refused model does not replace the running one");
        let s = node.summary("control");
        assert_eq!((s["models_loaded"].as_u64(), s["models_refused"].as_u64()), (Some(1), Some(1)));
    }

    #[test]
    fn a_control_model_for_another_vehicle_or_format_is_refused_before_loading() {
        let m = ControlModel {
            format: "onnx".into(),
            vehicle: "uav".into(),
            feature_version: FEATURE_VERSION,
            version: 1,
            ..ControlModel::default()
        };
        assert!(load_model(&m, VehicleKind::Car).err().unwrap().contains("a uav model"));
        let m = ControlModel { format: "torchscript".into(), ..m };
        assert!(load_model(&m, VehicleKind::Uav).err().unwrap().contains("format `torchscript`"));
        let m = ControlModel { format: "onnx".into(), feature_version: FEATURE_VERSION + 1, ..m };
        assert!(load_model(&m, VehicleKind::Uav).err().unwrap().contains("feature version"));
        let m = ControlModel { feature_version: FEATURE_VERSION, data: vec![1, 2, 3], ..m };
        assert!(load_model(&m, VehicleKind::Uav).is_err(), "bytes that are not ONNX do not load");
    }

    #[test]
    fn non_finite_odometry_gets_the_safe_command_not_the_network() {
        let mut node = ControlNode::new(VehicleKind::Car, Some(Box::new(ConstantPolicy::new(VehicleKind::Car))), 1.0 / 60.0);
        let (p, mut o) = frame(1.0);
        o.twist.twist.linear.x = f64::NAN;
        node.on_path(p);
        node.on_odometry(o);
        assert!(node.command().is_some());
        assert_eq!(node.summary("control")["safe_commands"], 1);
    }
}
