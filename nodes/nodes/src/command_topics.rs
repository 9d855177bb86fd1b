//! The command topics of either vehicle (oil_msgs/CarControl or
//! UavControl, chosen by `vehicle`), shared by the simulator (subscriber),
//! the teachers and the control node (publishers).

use crate::NodeError;
use oil_core::{Command, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::{CarControl, UavControl};
use oil_msgs::topics;
use oil_ros::convert::{self, ControlMsg};
use oil_ros::executor::drain;
use oil_ros::{qos, Executor, RosNode};
use ros2_client::{Publisher, Subscription};

/// The command subscription of either vehicle.
pub enum CommandSub {
    /// oil_msgs/CarControl.
    Car(Subscription<CarControl>),
    /// oil_msgs/UavControl.
    Uav(Subscription<UavControl>),
}

impl CommandSub {
    /// Subscribes to `topic` for `vehicle`'s command type.
    pub fn new(node: &mut RosNode, vehicle: VehicleKind, topic: &str) -> Result<CommandSub, NodeError> {
        Ok(match vehicle {
            VehicleKind::Car => CommandSub::Car(node.subscription(topic, qos::of(topics::CMD.qos))?),
            VehicleKind::Uav => CommandSub::Uav(node.subscription(topic, qos::of(topics::CMD.qos))?),
        })
    }

    /// Every command waiting, with its stamp; undecodable samples are
    /// counted in `unreadable`, logged and skipped.
    pub fn drain(&self, unreadable: &mut u64) -> Vec<(Command, Time)> {
        let mut out = Vec::new();
        match self {
            CommandSub::Car(s) => drain(|| s.take(), |(c, _)| out.push((convert::car_command(&c), c.header.stamp)), unreadable),
            CommandSub::Uav(s) => drain(|| s.take(), |(c, _)| out.push((convert::uav_command(&c), c.header.stamp)), unreadable),
        };
        out
    }

    /// Wakes `exec` when a command arrives.
    pub fn watch(&mut self, exec: &mut Executor) -> Result<(), NodeError> {
        match self {
            CommandSub::Car(s) => exec.watch(s)?,
            CommandSub::Uav(s) => exec.watch(s)?,
        }
        Ok(())
    }
}

/// The command publisher of either vehicle.
pub enum CommandPub {
    /// oil_msgs/CarControl.
    Car(Publisher<CarControl>),
    /// oil_msgs/UavControl.
    Uav(Publisher<UavControl>),
}

impl CommandPub {
    /// Publishes on `topic` for `vehicle`.
    pub fn new(node: &mut RosNode, vehicle: VehicleKind, topic: &str) -> Result<CommandPub, NodeError> {
        Ok(match vehicle {
            VehicleKind::Car => CommandPub::Car(node.publisher(topic, qos::of(topics::CMD.qos))?),
            VehicleKind::Uav => CommandPub::Uav(node.publisher(topic, qos::of(topics::CMD.qos))?),
        })
    }

    /// Sends `cmd` stamped `stamp`.
    pub fn send(&self, cmd: &Command, stamp: Time) {
        let r = match (self, convert::control(cmd, stamp)) {
            (CommandPub::Car(p), ControlMsg::Car(m)) => p.publish(m).map_err(|e| e.to_string()),
            (CommandPub::Uav(p), ControlMsg::Uav(m)) => p.publish(m).map_err(|e| e.to_string()),
            _ => Err("command for the other vehicle".to_string()),
        };
        if let Err(e) = r {
            tracing::warn!(error = %e, "command not sent");
        }
    }
}
