//! A node's publishers and subscriptions: the library's own types over the
//! middleware's (ros2-client's DDS endpoints today), so that the nodes name
//! no middleware type and a second backend (Zenoh, rmw_zenoh's mapping) can
//! sit behind the same two types. Each knows its topic's resolved name, and
//! its errors say which topic failed ([`RosError::Publish`],
//! [`RosError::Take`]). A subscription is a mio source: the executor
//! wakes when it becomes readable ([`crate::Executor::watch`]).

use crate::RosError;
use ros2_client::MessageInfo;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Publishes `M` on one topic.
pub struct Publisher<M: Serialize> {
    topic: String,
    dds: ros2_client::Publisher<M>,
}

impl<M: Serialize> Publisher<M> {
    /// Wraps ros2-client's publisher on `topic` (its resolved name).
    pub(crate) fn dds(topic: String, dds: ros2_client::Publisher<M>) -> Publisher<M> {
        Publisher { topic, dds }
    }

    /// Sends `message`; the error names the topic.
    pub fn publish(&self, message: M) -> Result<(), RosError> {
        self.dds.publish(message).map_err(|e| RosError::Publish { topic: self.topic.clone(), reason: e.to_string() })
    }
}

/// Takes `M` from one topic.
pub struct Subscription<M> {
    topic: String,
    dds: ros2_client::Subscription<M>,
}

impl<M: DeserializeOwned + 'static> Subscription<M> {
    /// Wraps ros2-client's subscription to `topic` (its resolved name).
    pub(crate) fn dds(topic: String, dds: ros2_client::Subscription<M>) -> Subscription<M> {
        Subscription { topic, dds }
    }

    /// The next waiting sample and its metadata, if there is one. A sample
    /// that cannot be read is an error naming the topic; the ones after it
    /// are still there to take.
    pub fn take(&self) -> Result<Option<(M, MessageInfo)>, RosError> {
        self.dds.take().map_err(|e| RosError::Take { topic: self.topic.clone(), reason: e.to_string() })
    }
}

source_through!(Subscription<M>, dds, M: DeserializeOwned);
