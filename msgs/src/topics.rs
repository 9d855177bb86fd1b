//! The graph's topics in one catalogue: each topic's name, its message type
//! and the class of QoS it is offered with. Nodes, the bag recorder and
//! player, the dataset writer and the tests take names from here, so a topic
//! is renamed in one place (a remap still renames it at run time).
//!
//! The QoS classes are plain data: `oil-ros` turns a class into a DDS
//! profile, `oil-bag` into rosbag2's `offered_qos_profiles`.

use crate::{diagnostic_msgs, nav_msgs, oil_msgs, rosgraph_msgs, sensor_msgs, tf2_msgs, visualization_msgs, Message};

/// How a topic's samples are delivered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosClass {
    /// Camera frames: best effort, keep last 5, volatile.
    SensorData,
    /// The simulator's lockstep exchange (observations, commands, steps):
    /// reliable, keep last 10, volatile, so no frame is lost.
    Lockstep,
    /// Requests and status: reliable, keep last 10, volatile (ROS's default).
    Commands,
    /// Latched data (models, the track): reliable, transient local, keep
    /// last 1, so a node that starts later still gets the current one.
    Latched,
    /// `/clock`: best effort, keep last 1.
    Clock,
    /// Work handed out and its results (rollout jobs): reliable, keep last
    /// 100, volatile, so that a burst to many workers loses nothing.
    Jobs,
}

impl QosClass {
    /// Reliable delivery (else best effort).
    pub fn reliable(self) -> bool {
        !matches!(self, QosClass::SensorData | QosClass::Clock)
    }

    /// Transient local durability (else volatile).
    pub fn transient_local(self) -> bool {
        self == QosClass::Latched
    }

    /// History depth (keep last).
    pub fn depth(self) -> u32 {
        match self {
            QosClass::SensorData => 5,
            QosClass::Lockstep | QosClass::Commands => 10,
            QosClass::Jobs => 100,
            QosClass::Latched | QosClass::Clock => 1,
        }
    }
}

/// The message type a topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopicType {
    /// One ROS 2 type, `package/msg/Name`.
    Fixed(&'static str),
    /// The vehicle's command type: `oil_msgs/msg/CarControl` or `oil_msgs/msg/UavControl`.
    VehicleCommand,
}

/// One topic of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// Its name before remapping.
    pub name: &'static str,
    /// The message type it carries.
    pub msg_type: TopicType,
    /// The QoS it is offered with.
    pub qos: QosClass,
}

const fn fixed(name: &'static str, schema: &'static crate::Schema, qos: QosClass) -> Topic {
    Topic { name, msg_type: TopicType::Fixed(schema.name), qos }
}

/// The simulator's odometry (`nav_msgs/Odometry`, REP 105 frames).
pub const ODOM: Topic = fixed("/odom", nav_msgs::Odometry::SCHEMA, QosClass::Lockstep);
/// The ground-truth waypoints (`nav_msgs/Path`).
pub const WAYPOINTS: Topic = fixed("/waypoints", nav_msgs::Path::SCHEMA, QosClass::Lockstep);
/// The perception network's waypoints (`nav_msgs/Path`).
pub const PERCEPTION_WAYPOINTS: Topic = fixed("/perception/waypoints", nav_msgs::Path::SCHEMA, QosClass::Lockstep);
/// The camera's frames.
pub const CAMERA_IMAGE: Topic = fixed("/camera/image_raw", sensor_msgs::Image::SCHEMA, QosClass::SensorData);
/// The camera's calibration.
pub const CAMERA_INFO: Topic = fixed("/camera/camera_info", sensor_msgs::CameraInfo::SCHEMA, QosClass::SensorData);
/// Simulation time.
pub const CLOCK: Topic = fixed("/clock", rosgraph_msgs::Clock::SCHEMA, QosClass::Clock);
/// The track being driven (latched).
pub const TRACK: Topic = fixed("/track", oil_msgs::TrackInfo::SCHEMA, QosClass::Latched);
/// The command the simulator executes.
pub const CMD: Topic = Topic { name: "/cmd", msg_type: TopicType::VehicleCommand, qos: QosClass::Lockstep };
/// The learned controller's command.
pub const CONTROL_CMD: Topic = Topic { name: "/control/cmd", msg_type: TopicType::VehicleCommand, qos: QosClass::Lockstep };
/// The control network the controller is to drive (latched).
pub const CONTROL_MODEL: Topic = fixed("/control_model", oil_msgs::ControlModel::SCHEMA, QosClass::Latched);
/// The controller's answer to the last model (latched).
pub const CONTROL_MODEL_STATUS: Topic = fixed("/control/model_status", oil_msgs::ModelStatus::SCHEMA, QosClass::Latched);
/// The OIL supervisor's status per phase.
pub const OIL_STATUS: Topic = fixed("/oil/status", oil_msgs::OilStatus::SCHEMA, QosClass::Commands);
/// One simulator step: frame number and terminal state.
pub const SIM_STEP: Topic = fixed("/sim/step", oil_msgs::SimStep::SCHEMA, QosClass::Lockstep);
/// Snapshot / restore / reset requests to the simulator.
pub const SIM_CONTROL: Topic = fixed("/sim/control", oil_msgs::SimControl::SCHEMA, QosClass::Commands);
/// The simulator's answers to them.
pub const SIM_CONTROL_RESULT: Topic = fixed("/sim/control_result", oil_msgs::SimControlResult::SCHEMA, QosClass::Commands);

/// The vehicle's moving frames (`odom` -> `base_link`; for the UAV also `base_link` ->
/// `base_stabilized`), stamped like `/odom`. Reliable, keep last 10 (tf2's listeners are reliable).
pub const TF: Topic = fixed("/tf", tf2_msgs::TFMessage::SCHEMA, QosClass::Commands);
/// The fixed frames (`map` -> `odom`, `base_link` -> `camera_link` -> `camera_optical_frame`), latched.
pub const TF_STATIC: Topic = fixed("/tf_static", tf2_msgs::TFMessage::SCHEMA, QosClass::Latched);

/// What happened in the simulation (`oil_msgs/SimEvent`): crashes and leaving the road, laps, resets, pauses.
pub const SIM_EVENTS: Topic = fixed("/sim/events", oil_msgs::SimEvent::SCHEMA, QosClass::Commands);

/// What the track looks like in a 3D view (`visualization_msgs/MarkerArray`, latched, in `map`):
/// the car's lane centre, edges and checkpoints; the UAV's gates, racing line and cones.
pub const TRACK_MARKERS: Topic = fixed("/track/markers", visualization_msgs::MarkerArray::SCHEMA, QosClass::Latched);
/// Each frame's ground-truth waypoints as markers in the heading frame. Best effort: a viewer never slows the loop.
pub const WAYPOINT_MARKERS: Topic = fixed("/waypoints/markers", visualization_msgs::MarkerArray::SCHEMA, QosClass::SensorData);
/// The perception network's waypoints as markers, beside the ground truth's. Best effort.
pub const PERCEPTION_MARKERS: Topic = fixed("/perception/waypoints/markers", visualization_msgs::MarkerArray::SCHEMA, QosClass::SensorData);
/// Rollouts for the rollout workers (`oil_msgs/RolloutRequest`), from the supervisor with `rollouts:=workers`.
pub const ROLLOUT_REQUESTS: Topic = fixed("/oil/rollout/requests", oil_msgs::RolloutRequest::SCHEMA, QosClass::Jobs);
/// The workers' results (`oil_msgs/RolloutResult`).
pub const ROLLOUT_RESULTS: Topic = fixed("/oil/rollout/results", oil_msgs::RolloutResult::SCHEMA, QosClass::Jobs);
/// The workers' announcements, twice a second (`oil_msgs/RolloutWorker`).
pub const ROLLOUT_WORKERS: Topic = fixed("/oil/rollout/workers", oil_msgs::RolloutWorker::SCHEMA, QosClass::Commands);

/// Every node's health once a second (`diagnostic_msgs/DiagnosticArray`): rates, drops, loop time.
pub const DIAGNOSTICS: Topic = fixed("/diagnostics", diagnostic_msgs::DiagnosticArray::SCHEMA, QosClass::Commands);

/// Every topic of the graph, in the order the recorder lists them; the
/// teachers' `/teacher_K/cmd` come from [`teacher_cmd`].
pub const GRAPH: &[Topic] = &[
    TRACK,
    ODOM,
    WAYPOINTS,
    CLOCK,
    CAMERA_IMAGE,
    CAMERA_INFO,
    CMD,
    CONTROL_CMD,
    CONTROL_MODEL,
    OIL_STATUS,
    SIM_STEP,
    SIM_CONTROL,
    SIM_CONTROL_RESULT,
    CONTROL_MODEL_STATUS,
    PERCEPTION_WAYPOINTS,
    TF,
    TF_STATIC,
    WAYPOINT_MARKERS,
    PERCEPTION_MARKERS,
    TRACK_MARKERS,
    DIAGNOSTICS,
    SIM_EVENTS,
    ROLLOUT_REQUESTS,
    ROLLOUT_RESULTS,
    ROLLOUT_WORKERS,
];

/// The command topic of teacher `k` (1-5) as `oil launch` names it: the
/// teacher node's relative `cmd` in the namespace `/teacher_K`.
pub fn teacher_cmd(k: usize) -> String {
    format!("/teacher_{k}/cmd")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_absolute_ros_names() {
        for (i, t) in GRAPH.iter().enumerate() {
            assert!(t.name.starts_with('/') && !t.name.ends_with('/'), "{}", t.name);
            assert!(GRAPH[i + 1..].iter().all(|o| o.name != t.name), "{} twice", t.name);
        }
        assert_eq!(teacher_cmd(3), "/teacher_3/cmd");
    }

    #[test]
    fn qos_classes_match_the_presets_documented() {
        assert!(!CAMERA_IMAGE.qos.reliable() && CAMERA_IMAGE.qos.depth() == 5);
        assert!(CONTROL_MODEL.qos.reliable() && CONTROL_MODEL.qos.transient_local() && CONTROL_MODEL.qos.depth() == 1);
        assert!(!CLOCK.qos.reliable() && CLOCK.qos.depth() == 1);
        assert!(ODOM.qos.reliable() && !ODOM.qos.transient_local());
    }
}
