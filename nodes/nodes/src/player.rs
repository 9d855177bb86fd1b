//! The player (`oil bag play`, `oil-vehicle play`): publishes a bag's messages over DDS with their recorded
//! timing (scaled by `--rate`), each topic with the QoS it was recorded
//! with; `--loop` starts again at the end, `--clock` publishes the bag's
//! time on /clock for `use_sim_time` nodes, `-t` picks topics, and
//! `--ros-args -r FROM:=TO` remaps them (e.g. a recorded camera onto a live
//! perception node's input).

use crate::bag_types::{advertise, deep_history, offered_qos, profile, RawPublisher, DEEP_HISTORY};
use crate::NodeError;
use clap::Args;
use oil_bag::{BagMessage, BagReader, ChannelSpec, Playback, QosDescription};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::topics;
use oil_ros::{Executor, ParameterServices, ParameterTable, RosArgs, RosNode, Wake};
use ros2_client::parameters::ParameterValue;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The player's command line, the same in both binaries.
#[derive(Args)]
pub struct PlayArgs {
    /// The bag.
    file: PathBuf,
    /// Speed factor (2 = twice as fast as recorded).
    #[arg(long, default_value_t = 1.0)]
    rate: f64,
    /// Play again from the start at the end, until SIGINT/SIGTERM.
    #[arg(long = "loop")]
    repeat: bool,
    /// Publish the bag's time on /clock (the bag's own /clock topic is then not played).
    #[arg(long)]
    clock: bool,
    /// /clock messages per second with `--clock`.
    #[arg(long, default_value_t = 40.0)]
    clock_hz: f64,
    /// Only these topics (repeatable; default all).
    #[arg(short = 't', long = "topic")]
    topics: Vec<String>,
    /// Seconds to wait after creating the publishers, for subscribers to discover them.
    #[arg(long, default_value_t = 1.0)]
    delay: f64,
    /// `--ros-args ...` (remaps `-r FROM:=TO`, namespace).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    ros: Vec<String>,
}

/// The messages to play, in log-time order, and the channel of each (topic, type).
type Loaded = (Vec<BagMessage>, HashMap<(String, String), ChannelSpec>);

impl PlayArgs {
    /// What `ros2 param list /player` shows: its settings, read only.
    fn parameters(&self) -> ParameterTable {
        let mut t = ParameterTable::new();
        t.declare("file", ParameterValue::String(self.file.display().to_string()), false, "the bag played");
        t.declare("rate", ParameterValue::Double(self.rate), false, "--rate");
        t.declare("loop", ParameterValue::Boolean(self.repeat), false, "--loop");
        t.declare("clock", ParameterValue::Boolean(self.clock), false, "--clock");
        t.declare("topics", ParameterValue::StringArray(self.topics.clone()), false, "--topic (empty: all)");
        t
    }
}

/// Reads what `a` asks to play; a damaged bag plays up to the damage.
fn load(a: &PlayArgs) -> Result<Loaded, NodeError> {
    let reader = BagReader::open(&a.file)?;
    let mut messages: Vec<BagMessage> = Vec::new();
    let mut specs = HashMap::new();
    for item in reader.messages() {
        match item {
            Ok((m, spec)) => {
                let wanted = a.topics.is_empty() || a.topics.contains(&m.topic);
                if wanted && !(a.clock && m.topic == topics::CLOCK.name) {
                    specs.entry((m.topic.clone(), m.type_name.clone())).or_insert(spec);
                    messages.push(m);
                }
            }
            Err(e) => {
                tracing::warn!(error = %e, "playing the messages before the damage");
                break;
            }
        }
    }
    // Chunks may overlap in time in bags of other writers: play in log-time order.
    messages.sort_by_key(|m| m.log_time);
    if messages.is_empty() {
        let which = if a.topics.is_empty() { "" } else { " on the chosen topics" };
        return Err(NodeError::Config(format!("{}: no messages to play{which}", a.file.display())));
    }
    Ok((messages, specs))
}

/// A publisher per (topic, type), with the QoS the bag recorded.
fn advertise_all(node: &mut RosNode, a: &PlayArgs, specs: &HashMap<(String, String), ChannelSpec>) -> Result<Publishers, NodeError> {
    let mut pubs: Publishers = HashMap::new();
    for ((topic, ty), spec) in specs {
        let q = QosDescription::from_rosbag2_yaml(&spec.offered_qos).unwrap_or_else(|| offered_qos(topic, ty));
        match advertise(node, ty, topic, profile(&q, play_depth(ty, &q))) {
            Ok(p) => {
                pubs.insert((topic.clone(), ty.clone()), p);
            }
            Err(e) => tracing::warn!(%topic, error = %e, "topic not played"),
        }
    }
    if pubs.is_empty() {
        return Err(NodeError::Config(format!("{}: none of its topics has a type oil can publish", a.file.display())));
    }
    Ok(pubs)
}

/// The player's publishers by (topic, type).
type Publishers = HashMap<(String, String), Box<dyn RawPublisher>>;

/// Plays until the end (or, with `--loop`, until stopped); prints the summary.
pub fn run(a: PlayArgs) -> Result<(), NodeError> {
    let (ros, rest) = RosArgs::parse(&a.ros)?;
    if !rest.is_empty() {
        return Err(NodeError::Config(format!("unexpected arguments {rest:?}")));
    }
    let mut playback = Playback::new(a.rate).map_err(NodeError::Config)?;
    if !(a.clock_hz.is_finite() && a.clock_hz > 0.0) {
        return Err(NodeError::Config("--clock-hz must be a positive number".into()));
    }
    let (messages, specs) = load(&a)?;
    let mut exec = Executor::new(None)?;
    let mut node = RosNode::new("player", ros)?;
    let pubs = advertise_all(&mut node, &a, &specs)?;
    // A bag may hold either vehicle (or none): the player's health names the bag instead.
    exec.report_health(&mut node, "")?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    let mut table = a.parameters();
    exec.health().set("bag", a.file.display());
    let clock = if a.clock { Some(node.publish_on::<Clock>(&topics::CLOCK)?) } else { None };
    std::thread::sleep(Duration::from_secs_f64(a.delay.max(0.0)));
    let start = Instant::now();
    let clock_period = Duration::from_secs_f64(1.0 / a.clock_hz);
    let mut last_clock: Option<Instant> = None;
    let (mut published, mut failed) = (0u64, 0u64);
    'passes: loop {
        for m in &messages {
            // The executor sleeps until the message is due, or SIGINT stops a long gap at once.
            let due = start + playback.due(m.log_time);
            while Instant::now() < due {
                if matches!(exec.wait(Some(due))?, Wake::Stop) {
                    break 'passes;
                }
                services.serve(&mut table, &mut |_| Err("the player's settings take effect when it starts".into()));
            }
            if let Some(c) = &clock {
                if last_clock.is_none_or(|t| t.elapsed() >= clock_period) {
                    let t = Time::from_nanos(m.log_time.min(i64::MAX as u64) as i64);
                    if let Err(e) = c.publish(Clock { clock: t }) {
                        tracing::warn!(error = %e, "could not publish /clock");
                    }
                    last_clock = Some(Instant::now());
                }
            }
            if let Some(p) = pubs.get(&(m.topic.clone(), m.type_name.clone())) {
                match p.publish_cdr(&m.data) {
                    Ok(()) => {
                        published += 1;
                        exec.health().sent(&m.topic);
                    }
                    Err(e) => {
                        failed += 1;
                        exec.health().problem_total("failed", failed);
                        tracing::warn!(topic = %m.topic, error = %e, "message not played");
                    }
                }
            }
        }
        if !a.repeat {
            break;
        }
        playback.next_pass();
    }
    // Reliable samples still in flight go out while the node lives.
    std::thread::sleep(Duration::from_millis(300));
    exec.finish(
        &serde_json::json!({ "node": node.name(), "file": a.file.display().to_string(), "published": published, "failed": failed }),
    );
    Ok(())
}

/// History of a player's writer for a topic of `type_name` offered with
/// `q`: deep for small reliable messages (see [`deep_history`]), else the
/// recorded depth, at least 10.
fn play_depth(type_name: &str, q: &QosDescription) -> u32 {
    if deep_history(type_name, q) {
        q.depth.max(DEEP_HISTORY)
    } else {
        q.depth.max(10)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reliable_topics_are_played_with_a_deep_history_latched_and_camera_ones_with_their_own() {
        let odom = QosDescription { reliable: true, transient_local: false, depth: 10 };
        let camera = QosDescription { reliable: false, transient_local: false, depth: 5 };
        let track = QosDescription { reliable: true, transient_local: true, depth: 1 };
        assert_eq!(play_depth("nav_msgs/msg/Odometry", &odom), DEEP_HISTORY);
        assert_eq!(play_depth("nav_msgs/msg/Odometry", &QosDescription { depth: 5000, ..odom }), 5000);
        assert_eq!(play_depth("sensor_msgs/msg/Image", &camera), 10);
        assert_eq!(play_depth("oil_msgs/msg/TrackInfo", &track), 10, "what a late subscriber is sent stays as it was");
    }
}
