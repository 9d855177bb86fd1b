//! `foxglove_bridge`: the graph, live, in the Foxglove app on a machine
//! without ROS (`oil node foxglove_bridge`, `oil launch --foxglove`). It
//! subscribes to the graph's topics over DDS, as the recorder does, and
//! serves each on the Foxglove WebSocket protocol (the Foxglove SDK's
//! server, subprotocol `foxglove.sdk.v1`) as a channel of its own: the same
//! CDR bytes, encoding `cdr`, with the `ros2msg` schema the bags carry, so
//! Foxglove decodes them as it decodes our bags (and
//! `docs/foxglove/oil.json` lays them out). A sample is forwarded only
//! while a client subscribes to its channel.
//!
//! Parameters: `address` (default 127.0.0.1: this machine only; 0.0.0.0
//! serves every network the machine is on, unauthenticated and unencrypted),
//! `port` (8765, Foxglove's default; 0 picks a free one, printed), and
//! `max_idle_s`.

use crate::bag_types::{offered_qos, profile, subscribe, RawSubscription};
use crate::config::NodeConfig;
use crate::params::NodeParams;
use crate::NodeError;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use oil_ros::{Executor, ParameterServices, RosArgs, RosNode, Wake};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// The node's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FoxgloveBridgeParams {
    /// The address to serve on: 127.0.0.1 (this machine) unless told otherwise.
    pub address: String,
    /// The port; 0 = any free one.
    pub port: u16,
    /// Exit after this long without a sample, seconds; 0 = never.
    pub max_idle_s: f64,
}

impl Default for FoxgloveBridgeParams {
    fn default() -> Self {
        FoxgloveBridgeParams { address: "127.0.0.1".into(), port: 8765, max_idle_s: 0.0 }
    }
}

impl NodeParams for FoxgloveBridgeParams {}

/// One forwarded topic.
struct Forward {
    topic: String,
    sub: Box<dyn RawSubscription>,
    channel: Arc<RawChannel>,
}

/// The Foxglove channel of `topic` in `ctx`, of ROS 2 type `type_name`: CDR with its ros2msg schema.
fn channel(ctx: &Arc<Context>, topic: &str, type_name: &str) -> Result<Arc<RawChannel>, NodeError> {
    let spec = crate::bag_types::channel_spec(type_name, topic, &offered_qos(topic, type_name))?;
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("cdr")
        .schema(Schema::new(type_name, "ros2msg", spec.definition.into_bytes()))
        .build_raw()
        .map_err(|e| NodeError::Config(format!("Foxglove channel {topic}: {e}")))
}

/// Serves `topics` (name, ROS 2 type) until stopped; returns the summary.
pub fn spin(
    params: &FoxgloveBridgeParams,
    topics: &[(String, String)],
    vehicle: &str,
    ros: RosArgs,
    mut table: oil_ros::ParameterTable,
) -> Result<serde_json::Value, NodeError> {
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut node = RosNode::new("foxglove_bridge", ros)?;
    exec.report_health(&mut node, vehicle)?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    // Its own context: two bridges in one process (`oil launch --in-process`) keep their channels apart.
    let ctx = Context::new();
    let mut forwards = Vec::new();
    for (topic, ty) in topics {
        let resolved = node.resolve(topic);
        let mut sub = subscribe(&mut node, ty, topic, profile(&offered_qos(topic, ty), 10))
            .map_err(|e| NodeError::Config(format!("topic {topic}: {e}")))?;
        sub.watch(&mut exec)?;
        forwards.push(Forward { channel: channel(&ctx, &resolved, ty)?, topic: resolved, sub });
    }
    // The SDK's server runs on its own tokio runtime; a panic inside it stays there.
    let server = WebSocketServer::new()
        .name("oil")
        .context(&ctx)
        .bind(params.address.clone(), params.port)
        .start_blocking()
        .map_err(|e| NodeError::Config(format!("Foxglove WebSocket server on {}:{}: {e}", params.address, params.port)))?;
    let port = server.port();
    println!("foxglove_bridge: serving {} topics on ws://{}:{port}", forwards.len(), params.address);
    tracing::info!(address = %params.address, port, topics = forwards.len(), "Foxglove WebSocket bridge up");
    exec.health().set("port", port);
    let (mut forwarded, mut batch) = (0u64, Vec::new());
    loop {
        match exec.wait(None)? {
            Wake::Stop => break,
            Wake::Idle => {
                tracing::info!(max_idle_s = params.max_idle_s, "no sample; exiting");
                break;
            }
            Wake::Ready | Wake::Deadline => {}
        }
        services.serve(&mut table, &mut |_| Err("the bridge's parameters take effect when it starts".into()));
        let mut got = 0;
        for f in &mut forwards {
            batch.clear();
            f.sub.take_all(&mut batch);
            got += batch.len();
            exec.health().received(&f.topic, batch.len(), Instant::now());
            if !f.channel.has_sinks() {
                continue;
            }
            for (data, sent) in batch.drain(..) {
                let log_time = sent.unwrap_or_else(crate::wall_clock_ns);
                f.channel.log_with_meta(&data, PartialMetadata { log_time: Some(log_time) });
                exec.health().sent(&f.topic);
                forwarded += 1;
            }
        }
        if got > 0 {
            exec.input_arrived();
        }
        exec.health().total("forwarded", forwarded);
        exec.health().total("clients", server.client_count() as u64);
    }
    let clients = server.client_count();
    server.stop().wait_blocking();
    let summary = serde_json::json!({ "node": node.name(), "port": port, "topics": forwards.len(), "forwarded": forwarded, "clients_at_exit": clients });
    exec.finish(&summary);
    Ok(summary)
}

/// `foxglove_bridge` from its command line: `vehicle` (the command topics'
/// type) and [`FoxgloveBridgeParams`]; it serves the whole graph's catalogue
/// (the teachers' commands included), remapped as `--ros-args` says.
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<FoxgloveBridgeParams>(args)?;
    let params: FoxgloveBridgeParams = config.params("foxglove_bridge")?;
    let table = config.parameter_table("foxglove_bridge", &params, &|_| false)?;
    let topics = crate::recorder::graph_topics(config.vehicle);
    spin(&params, &topics, config.vehicle.as_str(), config.ros_for("foxglove_bridge")?, table)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_graph_topic_gets_a_cdr_channel_with_the_bags_ros2msg_schema() {
        let ctx = Context::new();
        for (topic, ty) in crate::recorder::graph_topics(oil_core::VehicleKind::Uav) {
            let c = channel(&ctx, &topic, &ty).unwrap();
            assert_eq!(c.message_encoding(), "cdr", "{topic}");
            let schema = c.schema().unwrap();
            assert_eq!((schema.name.as_str(), schema.encoding.as_str()), (ty.as_str(), "ros2msg"));
            let text = std::str::from_utf8(&schema.data).unwrap();
            let spec = crate::bag_types::channel_spec(&ty, &topic, &offered_qos(&topic, &ty)).unwrap();
            assert_eq!(text, spec.definition, "{topic}: the schema the bags carry");
        }
        assert_eq!(FoxgloveBridgeParams::default().address, "127.0.0.1", "this machine only, unless told otherwise");
    }
}
