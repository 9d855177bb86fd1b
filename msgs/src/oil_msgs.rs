//! `oil_msgs`: this package's own messages. Their definition texts are the
//! `.msg` files in `msgs/msg/`, compiled in, so the Rust types, the MCAP
//! schemas and a ROS install's generated code all read the same file.

use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// The car's command (`oil_msgs/msg/CarControl`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CarControl {
    pub header: Header,
    pub throttle: f32,
    pub steering: f32,
}

/// The UAV's command in angle mode (`oil_msgs/msg/UavControl`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UavControl {
    pub header: Header,
    pub throttle: f32,
    pub aileron: f32,
    pub elevator: f32,
    pub rudder: f32,
}

/// A trained control network (`oil_msgs/msg/ControlModel`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlModel {
    pub header: Header,
    pub format: String,
    pub version: u32,
    pub vehicle: String,
    pub feature_version: u32,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

/// OIL's progress (`oil_msgs/msg/OilStatus`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OilStatus {
    pub header: Header,
    pub round: u32,
    pub phase: String,
    pub teacher_names: Vec<String>,
    pub teacher_values: Vec<f64>,
    pub selected_teacher: i32,
    pub learner_value: f64,
    pub advantage: f64,
    pub env_steps: u64,
}

/// The track a simulator runs (`oil_msgs/msg/TrackInfo`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackInfo {
    pub header: Header,
    pub name: String,
    pub vehicle: String,
    pub lap_length_m: f64,
    pub width_m: f64,
    pub gates: u32,
}

message!(CarControl, CAR_CONTROL, "oil_msgs/msg/CarControl", include_str!("../msg/CarControl.msg"), [HEADER]);
message!(UavControl, UAV_CONTROL, "oil_msgs/msg/UavControl", include_str!("../msg/UavControl.msg"), [HEADER]);
message!(ControlModel, CONTROL_MODEL, "oil_msgs/msg/ControlModel", include_str!("../msg/ControlModel.msg"), [HEADER]);
message!(OilStatus, OIL_STATUS, "oil_msgs/msg/OilStatus", include_str!("../msg/OilStatus.msg"), [HEADER]);
message!(TrackInfo, TRACK_INFO, "oil_msgs/msg/TrackInfo", include_str!("../msg/TrackInfo.msg"), [HEADER]);

/// A request to the simulator (`oil_msgs/msg/SimControl`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimControl {
    pub header: Header,
    pub request_id: u32,
    pub op: String,
    pub snapshot_id: u32,
    pub track: String,
    pub progress_m: f64,
}

/// The simulator's answer to a [`SimControl`] (`oil_msgs/msg/SimControlResult`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimControlResult {
    pub header: Header,
    pub request_id: u32,
    pub op: String,
    pub snapshot_id: u32,
    pub ok: bool,
    pub message: String,
    pub track: String,
    pub progress_m: f64,
    pub lap_length_m: f64,
}

/// What one simulator step did (`oil_msgs/msg/SimStep`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimStep {
    pub header: Header,
    pub progress_m: f32,
    pub error_m: f32,
    pub forward_speed: f32,
    pub terminal: bool,
    pub reason: String,
    pub rejected: bool,
}

/// Which network the control node drives with (`oil_msgs/msg/ModelStatus`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStatus {
    pub header: Header,
    pub version: u32,
    pub active: bool,
    pub message: String,
}

message!(SimControl, SIM_CONTROL, "oil_msgs/msg/SimControl", include_str!("../msg/SimControl.msg"), [HEADER]);
message!(SimControlResult, SIM_CONTROL_RESULT, "oil_msgs/msg/SimControlResult", include_str!("../msg/SimControlResult.msg"), [HEADER]);
message!(SimStep, SIM_STEP, "oil_msgs/msg/SimStep", include_str!("../msg/SimStep.msg"), [HEADER]);
message!(ModelStatus, MODEL_STATUS, "oil_msgs/msg/ModelStatus", include_str!("../msg/ModelStatus.msg"), [HEADER]);
