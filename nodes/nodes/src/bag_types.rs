//! The message types the recorder and `oil bag play` handle, by ROS 2 type name:
//! type-erased subscriptions (typed message -> CDR) and publishers (CDR ->
//! typed message), and the QoS each type is offered with on our graph.

use crate::NodeError;
use oil_bag::{ChannelSpec, QosDescription};
use oil_msgs::topics::{self, QosClass, TopicType};
use oil_msgs::Message;
use oil_ros::executor::drain;
use oil_ros::{Executor, RosNode};
use oil_ros::{Publisher, Subscription};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// A subscription handing out CDR payloads.
pub trait RawSubscription {
    /// Takes every waiting sample: (CDR, the sender's timestamp in ns if it gave one).
    fn take_all(&mut self, out: &mut Vec<(Vec<u8>, Option<u64>)>);
    /// Wakes `exec` when a sample arrives.
    fn watch(&mut self, exec: &mut Executor) -> Result<(), NodeError>;
}

/// A publisher taking CDR payloads.
pub trait RawPublisher {
    /// Decodes `data` as the topic's type and publishes it.
    fn publish_cdr(&self, data: &[u8]) -> Result<(), NodeError>;
}

struct TypedSubscription<M: Message + 'static> {
    topic: String,
    sub: Subscription<M>,
}

impl<M: Message + 'static> RawSubscription for TypedSubscription<M> {
    fn take_all(&mut self, out: &mut Vec<(Vec<u8>, Option<u64>)>) {
        let topic = &self.topic;
        let mut unreadable = 0;
        drain(
            || self.sub.take(),
            |(m, info)| match oil_msgs::encode(&m) {
                Ok(data) => out.push((data, info.source_timestamp().map(|t| t.to_nanos()).filter(|t| *t > 0).map(|t| t as u64))),
                Err(e) => tracing::warn!(topic = %topic, error = %e, "message dropped: could not be encoded"),
            },
            &mut unreadable,
        );
    }

    fn watch(&mut self, exec: &mut Executor) -> Result<(), NodeError> {
        Ok(exec.watch(&mut self.sub)?)
    }
}

struct TypedPublisher<M: Message + serde::Serialize + 'static> {
    publisher: Publisher<M>,
}

impl<M: Message + serde::Serialize + 'static> RawPublisher for TypedPublisher<M> {
    fn publish_cdr(&self, data: &[u8]) -> Result<(), NodeError> {
        let m: M = oil_msgs::decode(data).map_err(|e| NodeError::Config(format!("{}: {e}", M::SCHEMA.name)))?;
        self.publisher.publish(m).map_err(|e| NodeError::Publish(format!("{}: {e}", M::SCHEMA.name)))
    }
}

macro_rules! with_known_types {
    ($name:expr, $f:ident, $($arg:expr),*) => {{
        use oil_msgs::nav_msgs::{Odometry, Path};
        use oil_msgs::oil_msgs::{CarControl, ControlModel, ModelStatus, OilStatus, RolloutRequest, RolloutResult, RolloutWorker, SimControl, SimControlResult, SimEvent, SimStep, TrackInfo, UavControl};
        use oil_msgs::rosgraph_msgs::Clock;
        use oil_msgs::sensor_msgs::{CameraInfo, Image};
        use oil_msgs::tf2_msgs::TFMessage;
        use oil_msgs::visualization_msgs::MarkerArray;
        use oil_msgs::diagnostic_msgs::DiagnosticArray;
        match $name {
            n if n == Odometry::SCHEMA.name => $f::<Odometry>($($arg),*),
            n if n == Path::SCHEMA.name => $f::<Path>($($arg),*),
            n if n == Clock::SCHEMA.name => $f::<Clock>($($arg),*),
            n if n == Image::SCHEMA.name => $f::<Image>($($arg),*),
            n if n == CameraInfo::SCHEMA.name => $f::<CameraInfo>($($arg),*),
            n if n == CarControl::SCHEMA.name => $f::<CarControl>($($arg),*),
            n if n == UavControl::SCHEMA.name => $f::<UavControl>($($arg),*),
            n if n == ControlModel::SCHEMA.name => $f::<ControlModel>($($arg),*),
            n if n == OilStatus::SCHEMA.name => $f::<OilStatus>($($arg),*),
            n if n == TrackInfo::SCHEMA.name => $f::<TrackInfo>($($arg),*),
            n if n == SimControl::SCHEMA.name => $f::<SimControl>($($arg),*),
            n if n == SimControlResult::SCHEMA.name => $f::<SimControlResult>($($arg),*),
            n if n == SimStep::SCHEMA.name => $f::<SimStep>($($arg),*),
            n if n == SimEvent::SCHEMA.name => $f::<SimEvent>($($arg),*),
            n if n == ModelStatus::SCHEMA.name => $f::<ModelStatus>($($arg),*),
            n if n == RolloutRequest::SCHEMA.name => $f::<RolloutRequest>($($arg),*),
            n if n == RolloutResult::SCHEMA.name => $f::<RolloutResult>($($arg),*),
            n if n == RolloutWorker::SCHEMA.name => $f::<RolloutWorker>($($arg),*),
            n if n == TFMessage::SCHEMA.name => $f::<TFMessage>($($arg),*),
            n if n == MarkerArray::SCHEMA.name => $f::<MarkerArray>($($arg),*),
            n if n == DiagnosticArray::SCHEMA.name => $f::<DiagnosticArray>($($arg),*),
            other => Err(NodeError::Config(format!("no message type `{other}` here: oil knows {}", KNOWN_TYPES.join(", ")))),
        }
    }};
}

/// Every type name `oil bag` handles.
pub const KNOWN_TYPES: &[&str] = &[
    "nav_msgs/msg/Odometry",
    "nav_msgs/msg/Path",
    "rosgraph_msgs/msg/Clock",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CameraInfo",
    "oil_msgs/msg/CarControl",
    "oil_msgs/msg/UavControl",
    "oil_msgs/msg/ControlModel",
    "oil_msgs/msg/OilStatus",
    "oil_msgs/msg/TrackInfo",
    "oil_msgs/msg/SimControl",
    "oil_msgs/msg/SimControlResult",
    "oil_msgs/msg/SimStep",
    "oil_msgs/msg/SimEvent",
    "oil_msgs/msg/ModelStatus",
    "oil_msgs/msg/RolloutRequest",
    "oil_msgs/msg/RolloutResult",
    "oil_msgs/msg/RolloutWorker",
    "tf2_msgs/msg/TFMessage",
    "visualization_msgs/msg/MarkerArray",
    "diagnostic_msgs/msg/DiagnosticArray",
];

/// The QoS our nodes offer on `topic` of `type_name`: that of the catalogue
/// topic of that name (`oil_msgs::topics`), else of the first catalogue topic
/// carrying the type — camera and clock best effort, models, the track and
/// `/tf_static` latched — and reliable, keep last 10 for any other (the
/// commands among them).
pub fn offered_qos(topic: &str, type_name: &str) -> QosDescription {
    let by_name = topics::GRAPH.iter().find(|t| t.name == topic);
    let by_type = || topics::GRAPH.iter().find(|t| matches!(t.msg_type, TopicType::Fixed(n) if n == type_name));
    QosDescription::of(by_name.or_else(by_type).map_or(QosClass::Commands, |t| t.qos))
}

/// Whether the player's writer and the recorder's reader of `topic`'s
/// `type_name`, offered with `q`, keep a deep history ([`DEEP_HISTORY`]).
/// rustdds keeps a reader's samples in its topic cache up to the history
/// depth, taken or not, and drops the oldest beyond it; a reliable writer
/// resends only what its own history still holds. So a reader that falls
/// behind by more than either depth loses samples of a reliable topic for
/// good: CI saw 11, then 41, of 4,200 /odom samples missing from the
/// recording of a rate-2 replay (2,400 /odom a second, recorder and player
/// sharing 2 cores with the tests). Reliable volatile topics of small
/// messages — odometry, paths, commands, status, a few kB each at most —
/// keep 4,000 (some 10 MB a topic, held for as long as the node lives).
/// The rollout jobs (snapshots and labelled states, tens of kB each),
/// latched topics (their history is what a late subscriber is sent) and
/// best-effort ones, cameras among them, keep their usual depths.
pub fn deep_history(type_name: &str, q: &QosDescription) -> bool {
    const BULKY: [&str; 2] = ["oil_msgs/msg/RolloutRequest", "oil_msgs/msg/RolloutResult"];
    q.reliable && !q.transient_local && !BULKY.contains(&type_name)
}

/// The history depth of [`deep_history`]'s topics.
pub const DEEP_HISTORY: u32 = 4000;

/// The DDS profile for a description; `depth` overrides its history depth.
pub fn profile(q: &QosDescription, depth: u32) -> QosProfile {
    let p = QosProfile::publisher_default();
    let p = if q.reliable { p.reliability_reliable(WhenFull::DEFAULT) } else { p.reliability_best_effort() };
    let p = p.durability(if q.transient_local { Durability::TransientLocal } else { Durability::Volatile });
    p.history(History::KeepLast { depth: depth.max(1) as usize })
}

fn make_sub<M: Message + 'static>(node: &mut RosNode, topic: &str, qos: QosProfile) -> Result<Box<dyn RawSubscription>, NodeError> {
    let sub = node.subscription::<M>(topic, qos)?;
    Ok(Box::new(TypedSubscription { topic: node.resolve(topic), sub }))
}

fn make_pub<M: Message + serde::Serialize + 'static>(
    node: &mut RosNode,
    topic: &str,
    qos: QosProfile,
) -> Result<Box<dyn RawPublisher>, NodeError> {
    Ok(Box::new(TypedPublisher { publisher: node.publisher::<M>(topic, qos)? }))
}

fn make_spec<M: Message>(topic: &str, qos: &QosDescription) -> Result<ChannelSpec, NodeError> {
    Ok(ChannelSpec::of::<M>(topic, qos))
}

/// The bag channel for `topic` of type `type_name`.
pub fn channel_spec(type_name: &str, topic: &str, qos: &QosDescription) -> Result<ChannelSpec, NodeError> {
    with_known_types!(type_name, make_spec, topic, qos)
}

/// A subscription to `topic` of type `type_name`.
pub fn subscribe(node: &mut RosNode, type_name: &str, topic: &str, qos: QosProfile) -> Result<Box<dyn RawSubscription>, NodeError> {
    with_known_types!(type_name, make_sub, node, topic, qos)
}

/// A publisher on `topic` of type `type_name`.
pub fn advertise(node: &mut RosNode, type_name: &str, topic: &str, qos: QosProfile) -> Result<Box<dyn RawPublisher>, NodeError> {
    with_known_types!(type_name, make_pub, node, topic, qos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_qos_offered_per_topic_is_the_catalogues_for_every_graph_topic() {
        for t in topics::GRAPH {
            if let TopicType::Fixed(type_name) = t.msg_type {
                assert!(KNOWN_TYPES.contains(&type_name), "{} ({type_name}) cannot be recorded", t.name);
                assert_eq!(offered_qos(t.name, type_name), QosDescription::of(t.qos), "{}", t.name);
            }
        }
        // A remapped topic gets its type's QoS: /tf_static's latching does not leak onto /tf.
        assert_eq!(offered_qos("/robot/tf", "tf2_msgs/msg/TFMessage"), QosDescription::of(topics::TF.qos));
        assert!(offered_qos("/tf_static", "tf2_msgs/msg/TFMessage").transient_local);
        // ... nor the track markers' onto a remapped per-frame marker topic.
        assert!(!offered_qos("/robot/waypoints/markers", "visualization_msgs/msg/MarkerArray").reliable);
        assert!(offered_qos("/track/markers", "visualization_msgs/msg/MarkerArray").transient_local);
    }

    #[test]
    fn small_reliable_topics_keep_a_deep_history_bulky_latched_and_best_effort_ones_do_not() {
        let deep = |topic: &str, ty: &str| deep_history(ty, &offered_qos(topic, ty));
        for (topic, ty) in [
            ("/odom", "nav_msgs/msg/Odometry"),
            ("/waypoints", "nav_msgs/msg/Path"),
            ("/cmd", "oil_msgs/msg/CarControl"),
            ("/teacher_3/cmd", "oil_msgs/msg/UavControl"),
            ("/oil/status", "oil_msgs/msg/OilStatus"),
        ] {
            assert!(deep(topic, ty), "{topic}");
        }
        for (topic, ty) in [
            ("/rollout/request", "oil_msgs/msg/RolloutRequest"),
            ("/rollout/result", "oil_msgs/msg/RolloutResult"),
            ("/track", "oil_msgs/msg/TrackInfo"),
            ("/control_model", "oil_msgs/msg/ControlModel"),
            ("/camera/image_raw", "sensor_msgs/msg/Image"),
            ("/clock", "rosgraph_msgs/msg/Clock"),
        ] {
            assert!(!deep(topic, ty), "{topic}");
        }
    }
}
