//! A ROS 2 node on ros2-client: the domain from `ROS_DOMAIN_ID`, loopback
//! only when ROS 2's switches say so, the node's name and namespace from
//! `--ros-args`, and typed publishers and subscriptions whose topic names
//! are resolved (namespace, remaps) and whose DDS type names come from the
//! message's schema, with the QoS the node's `qos_overrides.*` parameters ask for;
//! secured by DDS Security when ROS 2's `ROS_SECURITY_*` variables say so.

use crate::args::RosArgs;
use crate::env::DdsEnv;
use crate::pubsub::{Publisher, Subscription};
use crate::qos_overrides::Endpoint;
use crate::security::SecurityEnv;
use crate::service::Server;
use crate::RosError;
use oil_msgs::services::ServiceType;
use oil_msgs::topics::{Topic, TopicType};
use oil_msgs::Message;
use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions, QosProfile, ServiceMapping, ServiceTypeName};
use rustdds::DomainParticipantBuilder;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::net::Ipv4Addr;

/// The request/reply mapping of services: rmw_fastrtps' "enhanced" RPC over
/// DDS mapping (ROS 2's default middleware; the request's identity in the
/// inline QoS) unless `RMW_IMPLEMENTATION` names rmw_cyclonedds, whose
/// mapping carries it in a header before the payload.
pub fn service_mapping() -> ServiceMapping {
    match std::env::var("RMW_IMPLEMENTATION") {
        Ok(rmw) if rmw.contains("cyclonedds") => ServiceMapping::Cyclone,
        _ => ServiceMapping::Enhanced,
    }
}

/// A request or response of one of our service types, as ros2-client serves
/// it: the serde type itself on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Srv<T>(pub T);

impl<T: Serialize + DeserializeOwned> ros2_client::Message for Srv<T> {}

/// A running node.
pub struct RosNode {
    node: ros2_client::Node,
    args: RosArgs,
    name: String,
    env: DdsEnv,
}

fn dds(what: &str, e: impl std::fmt::Display) -> RosError {
    RosError::Dds(format!("{what}: {e}"))
}

/// Refuses `M` on a catalogue topic that carries another type.
fn check_type<M: Message>(topic: &Topic) -> Result<(), RosError> {
    match topic.msg_type {
        TopicType::Fixed(name) if name != M::SCHEMA.name => {
            Err(RosError::Args(format!("topic {} carries {name}, not {}", topic.name, M::SCHEMA.name)))
        }
        _ => Ok(()),
    }
}

impl RosNode {
    /// Joins the DDS domain as node `default_name` (or `__node`), in `__ns`,
    /// secured as the process's `ROS_SECURITY_*` variables say.
    pub fn new(default_name: &str, args: RosArgs) -> Result<RosNode, RosError> {
        RosNode::with_security(default_name, args, &SecurityEnv::from_env())
    }

    /// [`RosNode::new`] with security settings of its own instead of the process's.
    pub fn with_security(default_name: &str, args: RosArgs, security: &SecurityEnv) -> Result<RosNode, RosError> {
        let env = DdsEnv::from_env()?;
        let mut builder = DomainParticipantBuilder::new(env.domain_id);
        if env.localhost_only {
            builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        let enclave = security.enclave(args.enclave.as_deref())?;
        if let Some(e) = &enclave {
            builder = crate::security::secure(builder, e)?;
        }
        let participant = builder.build().map_err(|e| match &enclave {
            Some(enc) => RosError::Security(format!("enclave {} ({}) refused: {e}", enc.name, enc.dir.display())),
            None => dds("creating the DDS participant", e),
        })?;
        let context = Context::from_domain_participant(participant).map_err(|e| dds("creating the ROS context", e))?;
        let name = args.node_name.clone().unwrap_or_else(|| default_name.to_string());
        let node_name = NodeName::new(args.namespace_or_root(), &name).map_err(|e| RosError::Args(format!("node name `{name}`: {e}")))?;
        // The parameter services are ours (`crate::parameters`, served in the node's executor), not ros2-client's spinner's.
        let options = NodeOptions::new().enable_rosout(true).start_parameter_services(false);
        let node = context.new_node(node_name, options).map_err(|e| dds("creating the node", e))?;
        crate::rosout::attach(node.logging_handle(), &name);
        let secured = enclave.as_ref().map_or("off".to_string(), |e| e.name.clone());
        tracing::info!(node = %name, namespace = args.namespace_or_root(), domain = env.domain_id, localhost_only = env.localhost_only, security = %secured, "ROS 2 node up");
        Ok(RosNode { node, args, name, env })
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The DDS environment it runs in.
    pub fn env(&self) -> DdsEnv {
        self.env
    }

    /// The parsed `--ros-args`.
    pub fn args(&self) -> &RosArgs {
        &self.args
    }

    /// `name` resolved against the namespace and the remaps.
    pub fn resolve(&self, name: &str) -> String {
        self.args.resolve_topic(&self.name, name)
    }

    fn topic(&self, name: &str) -> Result<(Name, String), RosError> {
        let full = self.resolve(name);
        let parsed = Name::parse(&full).map_err(|e| RosError::Args(format!("topic `{full}`: {e}")))?;
        Ok((parsed, full))
    }

    fn type_name<M: Message>() -> MessageTypeName {
        let (package, name) = M::SCHEMA.package_and_name();
        MessageTypeName::new(package, name)
    }

    /// The node's fully qualified name (`/namespace/name`).
    pub fn fully_qualified_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// A server of rcl_interfaces service `type_name` on `~/service` (the
    /// node's private namespace, as ROS 2 names parameter services).
    pub fn parameter_server<Req, Resp>(&mut self, service: &str, type_name: &str) -> Result<Server<Req, Resp>, RosError>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let fqn = self.fully_qualified_name();
        let name = Name::new(&fqn, service).map_err(|e| RosError::Args(format!("service `{fqn}/{service}`: {e}")))?;
        self.server_on(&name, format!("{fqn}/{service}"), &ServiceTypeName::new("rcl_interfaces", type_name))
    }

    /// A server of our service type `srv` on `name` (resolved: namespace and remaps, as topics are).
    pub fn service<Req, Resp>(&mut self, name: &str, srv: &ServiceType) -> Result<Server<Srv<Req>, Srv<Resp>>, RosError>
    where
        Req: Serialize + DeserializeOwned + Clone + 'static,
        Resp: Serialize + DeserializeOwned + 'static,
    {
        let (parsed, full) = self.topic(name)?;
        self.server_on(&parsed, full, &ServiceTypeName::new(srv.package, srv.name))
    }

    /// A server on `name`: reliable, keep last 10 (ROS 2's service QoS), with
    /// the request/reply mapping of the peers' middleware ([`service_mapping`]).
    fn server_on<Req, Resp>(&mut self, name: &Name, full: String, type_name: &ServiceTypeName) -> Result<Server<Req, Resp>, RosError>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let qos = crate::qos::of(oil_msgs::topics::QosClass::Commands);
        let server = self
            .node
            .create_server(service_mapping(), name, type_name, qos.clone(), qos)
            .map_err(|e| dds(&format!("service {full}"), e))?;
        Ok(Server::dds(full, server))
    }

    /// A publisher of `M` on topic `name` (resolved).
    /// The node's QoS overrides (`qos_overrides.TOPIC.publisher.*`) apply on top of `qos`.
    pub fn publisher<M: Message + Serialize>(&mut self, name: &str, qos: QosProfile) -> Result<Publisher<M>, RosError> {
        let (topic_name, full) = self.topic(name)?;
        let qos = self.args.qos_overrides.apply(&full, Endpoint::Publisher, qos);
        let topic = self.node.create_topic(&topic_name, Self::type_name::<M>(), &qos).map_err(|e| dds(&format!("topic {full}"), e))?;
        let p = self.node.create_publisher::<M>(&topic, Some(qos)).map_err(|e| dds(&format!("publisher on {full}"), e))?;
        tracing::debug!(topic = %full, r#type = M::SCHEMA.name, "publishing");
        Ok(Publisher::dds(full, p))
    }

    /// A publisher of `M` on a catalogue topic (resolved), with its QoS.
    pub fn publish_on<M: Message + Serialize>(&mut self, topic: &Topic) -> Result<Publisher<M>, RosError> {
        check_type::<M>(topic)?;
        self.publisher(topic.name, crate::qos::of(topic.qos))
    }

    /// A subscription to `M` on a catalogue topic (resolved), with its QoS.
    pub fn subscribe_to<M: Message + 'static>(&mut self, topic: &Topic) -> Result<Subscription<M>, RosError> {
        check_type::<M>(topic)?;
        self.subscription(topic.name, crate::qos::of(topic.qos))
    }

    /// A subscription to `M` on topic `name` (resolved).
    /// The node's QoS overrides (`qos_overrides.TOPIC.subscription.*`) apply on top of `qos`.
    pub fn subscription<M: Message + 'static>(&mut self, name: &str, qos: QosProfile) -> Result<Subscription<M>, RosError> {
        let (topic_name, full) = self.topic(name)?;
        let qos = self.args.qos_overrides.apply(&full, Endpoint::Subscription, qos);
        let topic = self.node.create_topic(&topic_name, Self::type_name::<M>(), &qos).map_err(|e| dds(&format!("topic {full}"), e))?;
        let s = self.node.create_subscription::<M>(&topic, Some(qos)).map_err(|e| dds(&format!("subscription to {full}"), e))?;
        tracing::debug!(topic = %full, r#type = M::SCHEMA.name, "subscribed");
        Ok(Subscription::dds(full, s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_msgs::nav_msgs::{Odometry, Path};
    use oil_msgs::oil_msgs::CarControl;
    use oil_msgs::topics;

    #[test]
    fn a_catalogue_topic_refuses_another_message_type() {
        assert!(check_type::<Odometry>(&topics::ODOM).is_ok());
        let err = check_type::<Path>(&topics::ODOM).unwrap_err().to_string();
        assert!(err.contains("/odom carries nav_msgs/msg/Odometry, not nav_msgs/msg/Path"), "{err}");
        assert!(check_type::<CarControl>(&topics::CMD).is_ok(), "a command topic takes the vehicle's type");
    }
}
