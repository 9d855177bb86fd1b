//! The two inputs of every node that drives from an observation: the
//! waypoints on `/waypoints` (nav_msgs/Path) and the odometry on `/odom`
//! (nav_msgs/Odometry), paired by stamp in the node's logic; and the answer
//! sent for the last frame, sent again when that frame comes again. What
//! arrives is counted in the node's `/diagnostics`.

use crate::NodeError;
use oil_core::Command;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::Subscription;
use oil_ros::{Executor, ObservationSync, RosNode};

/// A node's logic that takes waypoints and odometry, paired by its synchroniser.
pub trait Observes {
    /// Where the inputs wait for their partner.
    fn sync(&mut self) -> &mut ObservationSync;

    /// Input: waypoints.
    fn on_path(&mut self, p: Path) {
        self.sync().push_path(p);
    }

    /// Input: odometry.
    fn on_odometry(&mut self, o: Odometry) {
        self.sync().push_odometry(o);
    }
}

/// The subscriptions, watched by an executor.
pub struct ObservationInputs {
    paths: Subscription<Path>,
    odoms: Subscription<Odometry>,
    /// Their resolved names.
    topics: [String; 2],
    unreadable: u64,
}

impl ObservationInputs {
    /// Subscribes through `node` and wakes `exec` when either has data.
    pub fn new(node: &mut RosNode, exec: &mut Executor) -> Result<ObservationInputs, NodeError> {
        let mut paths = node.subscribe_to::<Path>(&topics::WAYPOINTS)?;
        let mut odoms = node.subscribe_to::<Odometry>(&topics::ODOM)?;
        exec.watch(&mut paths)?;
        exec.watch(&mut odoms)?;
        let topics = [node.resolve(topics::WAYPOINTS.name), node.resolve(topics::ODOM.name)];
        Ok(ObservationInputs { paths, odoms, topics, unreadable: 0 })
    }

    /// Hands everything waiting to `logic`; restarts `exec`'s idle timeout when anything came.
    pub fn drain_into(&mut self, logic: &mut impl Observes, exec: &mut Executor) {
        let paths = drain(|| self.paths.take(), |(p, _)| logic.on_path(p), &mut self.unreadable);
        let odoms = drain(|| self.odoms.take(), |(o, _)| logic.on_odometry(o), &mut self.unreadable);
        let now = std::time::Instant::now();
        let health = exec.health();
        health.received(&self.topics[0], paths, now);
        health.received(&self.topics[1], odoms, now);
        health.problem_total("unreadable_samples", self.unreadable);
        health.total("skipped_frames", logic.sync().skipped());
        if paths + odoms > 0 {
            exec.input_arrived();
        }
    }
}

/// The command a node sent for the frame it answered last. A realtime
/// simulator sends a frame again while its command has not come (the command
/// was lost on the way, or is late): the same command goes out again, without
/// running the policy a second time on the same frame (a PID's integral would
/// count it twice).
#[derive(Debug, Default)]
pub struct LastAnswer {
    sent: Option<(Command, Time)>,
    repeats: u64,
}

impl LastAnswer {
    /// What to send: `fresh`, the command for a new frame, if there is one;
    /// else the last answer again if `sync` saw its frame again; else nothing.
    pub fn answer(&mut self, fresh: Option<(Command, Time)>, sync: &mut ObservationSync) -> Option<(Command, Time)> {
        let repeated = sync.take_repeated();
        if let Some(f) = fresh {
            self.sent = Some(f);
            return Some(f);
        }
        let again = self.sent.filter(|(_, t)| repeated && Some(*t) == sync.last())?;
        self.repeats += 1;
        Some(again)
    }

    /// Answers sent again.
    pub fn repeats(&self) -> u64 {
        self.repeats
    }
}
