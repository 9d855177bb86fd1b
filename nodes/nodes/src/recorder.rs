//! The recorder (`oil bag record`, `oil-vehicle record`): a node that subscribes to the graph's topics and writes
//! them into a ROS 2 MCAP bag. Chunks are closed every `--flush-every`
//! seconds, so a killed recorder loses at most that much; SIGINT and
//! SIGTERM finish the file (summary, indexes, `rosbag2` metadata).

use crate::bag_types::{channel_spec, deep_history, offered_qos, profile, subscribe, RawSubscription, DEEP_HISTORY};
use crate::NodeError;
use clap::Args;
use oil_bag::{BagOptions, ChannelSpec, Compression, QosDescription, SplitPolicy, SplitRecorder};
use oil_core::VehicleKind;
use oil_msgs::oil_msgs::{CarControl, UavControl};
use oil_msgs::topics::{self, TopicType};
use oil_msgs::Message;
use oil_ros::{Executor, ParameterServices, ParameterTable, Wake};
use oil_ros::{RosArgs, RosNode};
use ros2_client::parameters::ParameterValue;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The recorder's command line, the same in both binaries.
#[derive(Args)]
pub struct RecordArgs {
    /// Topic to record, `NAME` for one of the graph's topics or `NAME:TYPE`
    /// (e.g. `/front/odom:nav_msgs/msg/Odometry`); repeatable. Default: every graph topic.
    #[arg(short = 't', long = "topic")]
    topics: Vec<String>,
    /// Output file (with a split: `<stem>_0.mcap`, `<stem>_1.mcap`, ... beside it).
    #[arg(short = 'o', long, default_value = "oil.mcap")]
    output: PathBuf,
    /// Vehicle whose command type the command topics carry.
    #[arg(long, default_value = "car")]
    vehicle: VehicleKind,
    /// zstd, lz4 or none.
    #[arg(long, default_value = "zstd")]
    compression: Compression,
    /// Seconds a chunk may stay open before it is written out.
    #[arg(long, default_value_t = 1.0)]
    flush_every: f64,
    /// Start a new file when the current one reaches this many bytes.
    #[arg(long)]
    max_bag_size: Option<u64>,
    /// Start a new file when the current one covers this many seconds.
    #[arg(long)]
    max_bag_duration: Option<f64>,
    /// Stop after this many seconds (default: at SIGINT/SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Stop once this many messages are written.
    #[arg(long)]
    max_messages: Option<u64>,
    /// Create this file once every subscription is made (how `oil launch`
    /// knows the recorder is listening before it starts the other nodes).
    #[arg(long)]
    ready_file: Option<PathBuf>,
    /// `--ros-args ...` (remaps, namespace).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    ros: Vec<String>,
}

/// The graph's topics and their types (commands depend on the vehicle):
/// the catalogue of `oil_msgs::topics` and the five teachers' commands.
pub fn graph_topics(vehicle: VehicleKind) -> Vec<(String, String)> {
    let cmd = match vehicle {
        VehicleKind::Car => CarControl::SCHEMA.name,
        VehicleKind::Uav => UavControl::SCHEMA.name,
    };
    let type_of = |t: &TopicType| match t {
        TopicType::Fixed(name) => *name,
        TopicType::VehicleCommand => cmd,
    };
    let mut t: Vec<(String, String)> = topics::GRAPH.iter().map(|t| (t.name.to_string(), type_of(&t.msg_type).to_string())).collect();
    t.extend((1..=5).map(|k| (topics::teacher_cmd(k), cmd.to_string())));
    t
}

/// `NAME` (a graph topic) or `NAME:TYPE`.
fn parse_topic(spec: &str, graph: &[(String, String)]) -> Result<(String, String), NodeError> {
    if let Some((name, ty)) = spec.split_once(':') {
        if !ty.contains("/msg/") {
            return Err(NodeError::Config(format!("topic `{spec}`: the type must be a ROS 2 name like nav_msgs/msg/Odometry")));
        }
        return Ok((name.to_string(), ty.to_string()));
    }
    match graph.iter().find(|(n, _)| n == spec) {
        Some(t) => Ok(t.clone()),
        None => Err(NodeError::Config(format!(
            "topic `{spec}` is not one of the graph's ({}); give its type as `{spec}:TYPE`",
            graph.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// How often a quiet recorder wakes to flush: the flush period, at most a second.
fn quiet_wake_period(flush_every_s: f64) -> Duration {
    Duration::from_secs_f64(flush_every_s.min(1.0))
}

/// History of the recorder's reader for a topic of `type_name` offered
/// with `q`: deep for small reliable messages (see [`deep_history`]).
fn record_depth(type_name: &str, q: &QosDescription) -> u32 {
    if deep_history(type_name, q) {
        DEEP_HISTORY
    } else {
        RECORD_DEPTH
    }
}

/// History of the recorder's other readers: room for bursts while a chunk is compressed.
const RECORD_DEPTH: u32 = 200;

/// A stopped recorder records what still arrives until its topics have been quiet this long...
const STOP_QUIET: Duration = Duration::from_millis(150);
/// ...or this long has passed since the stop.
const STOP_DRAIN: Duration = Duration::from_secs(2);

impl RecordArgs {
    /// What `ros2 param list /recorder` shows: its settings, read only.
    fn parameters(&self, topics: &[(String, String)]) -> ParameterTable {
        let mut t = ParameterTable::new();
        let names: Vec<String> = topics.iter().map(|(n, _)| n.clone()).collect();
        t.declare("topics", ParameterValue::StringArray(names), false, "--topic: the topics recorded");
        t.declare("output", ParameterValue::String(self.output.display().to_string()), false, "--output");
        t.declare("vehicle", ParameterValue::String(self.vehicle.as_str().into()), false, "--vehicle");
        t.declare("compression", ParameterValue::String(format!("{:?}", self.compression).to_lowercase()), false, "--compression");
        t.declare("flush_every", ParameterValue::Double(self.flush_every), false, "--flush-every, seconds");
        t.declare(
            "max_bag_size",
            ParameterValue::Integer(self.max_bag_size.map_or(0, |b| b.min(i64::MAX as u64) as i64)),
            false,
            "--max-bag-size, bytes (0: none)",
        );
        t.declare(
            "max_bag_duration",
            ParameterValue::Double(self.max_bag_duration.unwrap_or(0.0)),
            false,
            "--max-bag-duration, seconds (0: none)",
        );
        t
    }
}

/// Records until stopped (SIGINT/SIGTERM, `--duration`, `--max-messages`); prints the summary.
pub fn run(a: RecordArgs) -> Result<(), NodeError> {
    let (ros, rest) = RosArgs::parse(&a.ros)?;
    if !rest.is_empty() {
        return Err(NodeError::Config(format!("unexpected arguments {rest:?}")));
    }
    if !(a.flush_every.is_finite() && a.flush_every > 0.0) {
        return Err(NodeError::Config("--flush-every must be a positive number of seconds".into()));
    }
    let graph = graph_topics(a.vehicle);
    let topics: Vec<(String, String)> =
        if a.topics.is_empty() { graph.clone() } else { a.topics.iter().map(|t| parse_topic(t, &graph)).collect::<Result<_, _>>()? };
    let mut exec = Executor::new(None)?;
    let mut node = RosNode::new("recorder", ros)?;
    exec.report_health(&mut node, a.vehicle.as_str())?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    let mut table = a.parameters(&topics);
    let opts = BagOptions { compression: a.compression, flush_every: Duration::from_secs_f64(a.flush_every), ..BagOptions::default() };
    let policy = SplitPolicy { max_bytes: a.max_bag_size, max_duration_ns: a.max_bag_duration.map(|s| (s.max(0.0) * 1e9) as u64) };
    crate::out_path::create_parent(&a.output)?;
    let mut bag = SplitRecorder::create(&a.output, opts, policy)?;
    // A topic gets its channel with its first message, as rosbag2 records
    // only the topics it sees: no empty channels in the bag.
    let mut taps: Taps = Vec::new();
    for (topic, ty) in &topics {
        let offered = offered_qos(topic, ty);
        let mut sub = subscribe(&mut node, ty, topic, profile(&offered, record_depth(ty, &offered)))
            .map_err(|e| NodeError::Config(format!("topic {topic}: {e}")))?;
        sub.watch(&mut exec)?;
        let spec = channel_spec(ty, &node.resolve(topic), &offered)?;
        taps.push((sub, spec, None));
    }
    tracing::info!(file = %a.output.display(), topics = topics.len(), "recording");
    if let Some(ready) = &a.ready_file {
        crate::out_path::create_parent(ready)?;
        std::fs::write(ready, b"recording\n").map_err(|source| NodeError::Io {
            what: "writing --ready-file",
            path: ready.clone(),
            source,
        })?;
    }
    let start = Instant::now();
    let mut batch = Vec::new();
    let end = a.duration.map(|d| start + Duration::from_secs_f64(d.max(0.0)));
    let flush_every = quiet_wake_period(a.flush_every);
    let full = |bag: &SplitRecorder| a.max_messages.is_some_and(|m| bag.messages() >= m);
    loop {
        // Wakes for samples, and at least once per flush period to flush what the bag holds.
        match exec.wait(Some(end.map_or(Instant::now() + flush_every, |e| e.min(Instant::now() + flush_every))))? {
            Wake::Stop | Wake::Idle => break,
            Wake::Deadline if end.is_some_and(|e| Instant::now() >= e) => break,
            Wake::Ready | Wake::Deadline => {}
        }
        record_waiting(&mut taps, &mut batch, &mut bag, &mut exec)?;
        bag.flush_if_due()?;
        services.serve(&mut table, &mut |_| Err("the recorder's settings take effect when it starts".into()));
        exec.health().total("messages_written", bag.messages());
        if full(&bag) {
            break;
        }
    }
    // What arrived with the stop is recorded too: samples waiting in the
    // readers, and those still landing, until the topics have been quiet
    // for STOP_QUIET (at most STOP_DRAIN). Regression: a recorder stopped
    // while it was behind lost every sample it had not yet taken.
    let stopped = Instant::now();
    let mut last_sample = stopped;
    while !full(&bag) && last_sample.elapsed() < STOP_QUIET && stopped.elapsed() < STOP_DRAIN {
        if record_waiting(&mut taps, &mut batch, &mut bag, &mut exec)? > 0 {
            last_sample = Instant::now();
        } else {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let messages = bag.messages();
    let files = bag.finish()?;
    let files: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    exec.finish(&serde_json::json!({ "node": node.name(), "files": files, "messages": messages }));
    Ok(())
}

/// A recorder's taps: a subscription per topic, its bag channel spec, and
/// the channel once the topic's first message made it.
type Taps = Vec<(Box<dyn RawSubscription>, ChannelSpec, Option<usize>)>;

/// Writes every sample waiting on `taps` to `bag`; how many there were.
fn record_waiting(
    taps: &mut Taps,
    batch: &mut Vec<(Vec<u8>, Option<u64>)>,
    bag: &mut SplitRecorder,
    exec: &mut Executor,
) -> Result<usize, NodeError> {
    let mut taken = 0;
    for (sub, spec, channel) in taps.iter_mut() {
        batch.clear();
        sub.take_all(batch);
        exec.health().received(&spec.topic, batch.len(), Instant::now());
        taken += batch.len();
        for (data, sent) in batch.drain(..) {
            let ch = match *channel {
                Some(c) => c,
                None => *channel.insert(bag.add_channel(spec.clone())?),
            };
            let log = crate::wall_clock_ns();
            bag.write_cdr(ch, &data, log, sent.unwrap_or(log))?;
        }
    }
    Ok(taken)
}
