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
