//! The two inputs of every node that drives from an observation: the
//! waypoints on `/waypoints` (nav_msgs/Path) and the odometry on `/odom`
//! (nav_msgs/Odometry), paired by stamp in the node's logic.

use crate::NodeError;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::{Executor, ObservationSync, RosNode};
use ros2_client::Subscription;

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
    unreadable: u64,
}

impl ObservationInputs {
    /// Subscribes through `node` and wakes `exec` when either has data.
    pub fn new(node: &mut RosNode, exec: &mut Executor) -> Result<ObservationInputs, NodeError> {
        let mut paths = node.subscribe_to::<Path>(&topics::WAYPOINTS)?;
        let mut odoms = node.subscribe_to::<Odometry>(&topics::ODOM)?;
        exec.watch(&mut paths)?;
        exec.watch(&mut odoms)?;
        Ok(ObservationInputs { paths, odoms, unreadable: 0 })
    }

    /// Hands everything waiting to `logic`; restarts `exec`'s idle timeout when anything came.
    pub fn drain_into(&mut self, logic: &mut impl Observes, exec: &mut Executor) {
        let got = drain(|| self.paths.take(), |(p, _)| logic.on_path(p), &mut self.unreadable)
            + drain(|| self.odoms.take(), |(o, _)| logic.on_odometry(o), &mut self.unreadable);
        if got > 0 {
            exec.input_arrived();
        }
    }
}
