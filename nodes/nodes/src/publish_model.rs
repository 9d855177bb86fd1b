//! `publish_model`: publishes a trained network as an oil_msgs/ControlModel
//! on `/control_model` (reliable, transient local, so control nodes started
//! later receive it too) and stays up `hold_s` seconds — what the OIL
//! supervisor does after each training round, by hand. With
//! `use_sim_time` the model is stamped with the time on `/clock` (waiting up
//! to 10 s for it).

use crate::config::NodeConfig;
use crate::params::NodeParams;
use crate::NodeError;
use oil_core::VehicleKind;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::ControlModel;
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::{Executor, NodeClock, ParameterServices, ParameterTable, RosArgs, RosNode, Wake};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// The node's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PublishModelParams {
    /// A model directory from `oil train`. Required.
    pub model: Option<String>,
    /// The version the message carries.
    pub version: u32,
    /// Seconds to stay up after publishing.
    pub hold_s: f64,
}

impl Default for PublishModelParams {
    fn default() -> Self {
        PublishModelParams { model: None, version: 1, hold_s: 5.0 }
    }
}

impl NodeParams for PublishModelParams {}

/// A network, ready to go out.
#[derive(Debug, Clone)]
pub struct ModelRelease {
    /// The vehicle it drives.
    pub vehicle: VehicleKind,
    /// The feature layout it was trained on.
    pub feature_version: u32,
    /// model.onnx.
    pub onnx: Vec<u8>,
}

impl ModelRelease {
    /// The network of `weights`, OIL's `version`-th for `vehicle` (the ONNX file's doc string says so).
    pub fn trained(weights: &oil_learn::MlpWeights, vehicle: VehicleKind, version: u32) -> Result<ModelRelease, oil_learn::LearnError> {
        let onnx = oil_learn::onnx::to_onnx(weights, &format!("OIL {vehicle} v{version}"))?;
        Ok(ModelRelease { vehicle, feature_version: oil_learn::FEATURE_VERSION, onnx })
    }

    /// The message that carries it as `version`, stamped `now`.
    pub fn message(&self, version: u32, now: Time) -> ControlModel {
        ControlModel {
            header: Header::new(now, ""),
            format: "onnx".into(),
            version,
            vehicle: self.vehicle.as_str().into(),
            feature_version: self.feature_version,
            data: self.onnx.clone(),
        }
    }
}

/// Publishes `release`, holds, returns the summary.
/// Its parameters (`table`) are served read only.
pub fn spin(
    release: &ModelRelease,
    params: &PublishModelParams,
    use_sim_time: bool,
    ros: RosArgs,
    mut table: ParameterTable,
) -> Result<serde_json::Value, NodeError> {
    let mut exec = Executor::new(None)?;
    let mut node = RosNode::new("model_publisher", ros)?;
    let publisher = node.publish_on::<ControlModel>(&topics::CONTROL_MODEL)?;
    exec.report_health(&mut node, release.vehicle.as_str())?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    let mut clock = NodeClock::new(&mut node, use_sim_time)?;
    let now = clock.wait_now(Duration::from_secs(10))?;
    let msg = release.message(params.version, now);
    let size = msg.data.len();
    publisher.publish(msg).map_err(|e| NodeError::Publish(format!("the model: {e}")))?;
    exec.health().sent(&node.resolve(topics::CONTROL_MODEL.name));
    exec.health().set("model_version", params.version);
    tracing::info!(
        version = params.version,
        bytes = size,
        stamp = now.as_secs_f64(),
        sim_time = clock.is_sim_time(),
        "control model published"
    );
    let end = Instant::now() + Duration::from_secs_f64(params.hold_s.max(0.0));
    while !matches!(exec.wait(Some(end))?, Wake::Stop | Wake::Deadline) {
        services.serve(&mut table, &mut |_| Err("the model publisher's parameters are read only".into()));
    }
    let summary = serde_json::json!({ "node": node.name(), "version": params.version, "bytes": size, "stamp_s": now.as_secs_f64() });
    exec.finish(&summary);
    Ok(summary)
}

/// `publish_model` from its command line: `vehicle`, `use_sim_time` and
/// [`PublishModelParams`] (`model` required, `version`, `hold_s`).
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<PublishModelParams>(args)?;
    let params: PublishModelParams = config.params("model_publisher")?;
    let dir =
        std::path::PathBuf::from(params.model.as_deref().ok_or_else(|| NodeError::Config("parameter model:=DIR is required".into()))?);
    let info = oil_learn::model_dir::info(&dir)?;
    let path = dir.join("model.onnx");
    let onnx = std::fs::read(&path).map_err(|source| NodeError::Io { what: "reading", path: path.clone(), source })?;
    let release = ModelRelease { vehicle: info.vehicle, feature_version: info.feature_version, onnx };
    let table = config.parameter_table("model_publisher", &params, &|_| false)?;
    spin(&release, &params, config.get("use_sim_time", false)?, config.ros_for("model_publisher")?, table)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_release_goes_out_as_an_onnx_control_model_of_its_vehicle_and_version() {
        let r = ModelRelease { vehicle: VehicleKind::Uav, feature_version: 7, onnx: vec![8, 9] };
        let m = r.message(12, Time::from_secs_f64(3.0));
        assert_eq!((m.format.as_str(), m.vehicle.as_str(), m.version, m.feature_version, m.data), ("onnx", "uav", 12, 7, vec![8, 9]));
        assert_eq!(m.header.stamp.as_secs_f64(), 3.0);
        assert_eq!(PublishModelParams::default().version, 1);
    }
}
