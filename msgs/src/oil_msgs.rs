//! `oil_msgs`: this package's own messages. Their definition texts are the
//! `.msg` files in `msgs/msg/`, compiled in, so the Rust types, the MCAP
//! schemas and a ROS install's generated code all read the same file.

use crate::geometry_msgs::{Point, POINT};
use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// The car's command (`oil_msgs/msg/CarControl`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CarControl {
    /// Stamp: the frame it answers.
    pub header: Header,
    /// In [-1, 1]: gas (positive) or brake (negative).
    pub throttle: f32,
    /// In [-1, 1]: fraction of the maximum steering angle; positive steers left.
    pub steering: f32,
}

/// The UAV's command in angle mode (`oil_msgs/msg/UavControl`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UavControl {
    /// Stamp: the frame it answers.
    pub header: Header,
    /// In [0, 1]: collective thrust as a fraction of the maximum.
    pub throttle: f32,
    /// In [-1, 1]: roll set-point as a fraction of the maximum tilt; positive banks right.
    pub aileron: f32,
    /// In [-1, 1]: pitch set-point as a fraction of the maximum tilt; positive flies forward.
    pub elevator: f32,
    /// In [-1, 1]: yaw-rate set-point; positive yaws left.
    pub rudder: f32,
}

/// A trained control network (`oil_msgs/msg/ControlModel`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlModel {
    /// Stamp: when it was published.
    pub header: Header,
    /// `onnx`.
    pub format: String,
    /// Increases with each model a supervisor publishes.
    pub version: u32,
    /// `car` or `uav`.
    pub vehicle: String,
    /// The feature layout it was trained on.
    pub feature_version: u32,
    #[serde(with = "serde_bytes")]
    /// The model file's bytes.
    pub data: Vec<u8>,
}

/// OIL's progress (`oil_msgs/msg/OilStatus`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OilStatus {
    /// Stamp: when the phase ended.
    pub header: Header,
    /// OIL round.
    pub round: u32,
    /// `observe`, `rehearse` or `act`.
    pub phase: String,
    /// The teachers, in order.
    pub teacher_names: Vec<String>,
    /// Each teacher's return in the observe phase.
    pub teacher_values: Vec<f64>,
    /// Index of t* (0-based); -1 when none.
    pub selected_teacher: i32,
    /// The learner's return from the same state.
    pub learner_value: f64,
    /// t*'s return minus the learner's.
    pub advantage: f64,
    /// Environment steps used so far.
    pub env_steps: u64,
}

/// The track a simulator runs (`oil_msgs/msg/TrackInfo`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackInfo {
    /// Stamp; frame `map`.
    pub header: Header,
    /// The track's name.
    pub name: String,
    /// `car` or `uav`.
    pub vehicle: String,
    /// Lap length along the lane centre or racing line, metres.
    pub lap_length_m: f64,
    /// Road width, metres (0 for the UAV).
    pub width_m: f64,
    /// Gates on the course (0 for the car).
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
    /// Stamp: when it was sent.
    pub header: Header,
    /// Chosen by the sender; a repeat is answered, not redone.
    pub request_id: u32,
    /// `snapshot`, `restore`, `reset` or `forget`.
    pub op: String,
    /// The snapshot slot (`snapshot`, `restore`, `forget`).
    pub snapshot_id: u32,
    /// `reset`: the track (empty: the current one).
    pub track: String,
    /// `reset`: where along the lap to start, metres (0: the start).
    pub progress_m: f64,
}

/// The simulator's answer to a [`SimControl`] (`oil_msgs/msg/SimControlResult`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimControlResult {
    /// Stamp: the new current frame's.
    pub header: Header,
    /// The request's id.
    pub request_id: u32,
    /// The request's op.
    pub op: String,
    /// The request's snapshot slot.
    pub snapshot_id: u32,
    /// Carried out.
    pub ok: bool,
    /// Why not, when not.
    pub message: String,
    /// The track driven now.
    pub track: String,
    /// Where the vehicle is along the lap, metres.
    pub progress_m: f64,
    /// The lap's length, metres.
    pub lap_length_m: f64,
}

/// What one simulator step did (`oil_msgs/msg/SimStep`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimStep {
    /// Stamp: the frame the step started from.
    pub header: Header,
    /// Distance gained along the lane centre or racing line, metres.
    pub progress_m: f32,
    /// Distance to the lane centre or racing line after the step, metres.
    pub error_m: f32,
    /// Speed along the track's direction, m/s.
    pub forward_speed: f32,
    /// The step ended in a terminal state (the vehicle was put back).
    pub terminal: bool,
    /// Which terminal state (`Collision`, `OffRoad`, `MissedGate`, ...), empty when none.
    pub reason: String,
    /// The command was not usable; the safe command was applied.
    pub rejected: bool,
}

/// Which network the control node drives with (`oil_msgs/msg/ModelStatus`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStatus {
    /// Stamp: when it answered.
    pub header: Header,
    /// The ControlModel version it answers.
    pub version: u32,
    /// Swapped in and driving.
    pub active: bool,
    /// Why it was refused, when it was.
    pub message: String,
}

/// Something that happened in the simulation (`oil_msgs/msg/SimEvent`, topic `/sim/events`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimEvent {
    /// Stamp: the frame it happened at; frame `map`.
    pub header: Header,
    /// `terminal`, `lap`, `reset`, `paused` or `resumed`.
    pub kind: String,
    /// For `terminal`: `Collision`, `OffRoad`, `MissedGate`, ...; for `reset`: what asked.
    pub reason: String,
    /// Arc length travelled since the lap's start, metres.
    pub progress_m: f64,
    /// Where the vehicle is (`map`).
    pub position: Point,
}

/// One rollout for a rollout worker (`oil_msgs/msg/RolloutRequest`, topic `/oil/rollout/requests`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RolloutRequest {
    /// Stamp: when it was sent.
    pub header: Header,
    /// The worker it is for.
    pub worker: String,
    /// The job's number (kept when it is sent again).
    pub job_id: u64,
    /// The committed track s1 is on.
    pub track: String,
    /// s1: the simulator's state as MessagePack.
    #[serde(with = "serde_bytes")]
    pub snapshot: Vec<u8>,
    /// A teacher number (1-5), or 0: the learner.
    pub teacher: u8,
    /// The learner network's version (with `teacher` 0).
    pub model_version: u32,
    /// At most this many steps.
    pub steps: u32,
    /// Teachers whose commands label the visited states.
    #[serde(with = "serde_bytes")]
    pub label_with: Vec<u8>,
}

/// A rollout worker's answer (`oil_msgs/msg/RolloutResult`, topic `/oil/rollout/results`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RolloutResult {
    /// Stamp: when it was sent.
    pub header: Header,
    /// Who ran it.
    pub worker: String,
    /// The request's job number.
    pub job_id: u64,
    /// Carried out.
    pub ok: bool,
    /// Why not, when not.
    pub message: String,
    /// Steps driven.
    pub steps: u32,
    /// Distance gained along the lane centre or racing line, metres.
    pub progress_m: f64,
    /// Sum of the distance to it over the steps, metres.
    pub error_sum_m: f64,
    /// Sum of the forward speed over the steps, m/s.
    pub forward_speed_sum: f64,
    /// Ended in a terminal state.
    pub terminal: bool,
    /// The visited states, 26 floats each (empty without labellers).
    pub states: Vec<f32>,
    /// Per labelling teacher, its command for each state.
    pub labels: Vec<f32>,
}

/// A rollout worker's announcement (`oil_msgs/msg/RolloutWorker`, topic `/oil/rollout/workers`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RolloutWorker {
    /// Stamp: when it was sent.
    pub header: Header,
    /// The worker's unique name.
    pub worker: String,
    /// `car` or `uav`.
    pub vehicle: String,
    /// Digest of its simulator and teacher configuration.
    pub config_digest: u64,
    /// The learner version it holds (0: none).
    pub model_version: u32,
    /// Jobs waiting.
    pub queued: u32,
    /// Jobs done since it started.
    pub done: u64,
}

message!(RolloutRequest, ROLLOUT_REQUEST, "oil_msgs/msg/RolloutRequest", include_str!("../msg/RolloutRequest.msg"), [HEADER]);
message!(RolloutResult, ROLLOUT_RESULT, "oil_msgs/msg/RolloutResult", include_str!("../msg/RolloutResult.msg"), [HEADER]);
message!(RolloutWorker, ROLLOUT_WORKER, "oil_msgs/msg/RolloutWorker", include_str!("../msg/RolloutWorker.msg"), [HEADER]);
message!(SimEvent, SIM_EVENT, "oil_msgs/msg/SimEvent", include_str!("../msg/SimEvent.msg"), [HEADER, POINT]);
message!(SimControl, SIM_CONTROL, "oil_msgs/msg/SimControl", include_str!("../msg/SimControl.msg"), [HEADER]);
message!(SimControlResult, SIM_CONTROL_RESULT, "oil_msgs/msg/SimControlResult", include_str!("../msg/SimControlResult.msg"), [HEADER]);
message!(SimStep, SIM_STEP, "oil_msgs/msg/SimStep", include_str!("../msg/SimStep.msg"), [HEADER]);
message!(ModelStatus, MODEL_STATUS, "oil_msgs/msg/ModelStatus", include_str!("../msg/ModelStatus.msg"), [HEADER]);
