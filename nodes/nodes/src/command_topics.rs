//! The command topics of either vehicle (oil_msgs/CarControl or
//! UavControl, chosen by `vehicle`), shared by the simulator (subscriber),
//! the teachers and the control node (publishers). Each counts what it
//! carries in the node's [`Health`] (its `/diagnostics`), under the topic's
//! resolved name.

use crate::NodeError;
use oil_core::{Command, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::{CarControl, UavControl};
use oil_msgs::topics;
use oil_ros::convert::{self, ControlMsg};
use oil_ros::executor::drain;
use oil_ros::{qos, Executor, Health, RosNode};
use oil_ros::{Publisher, Subscription};
use std::time::Instant;

enum Sub {
    Car(Subscription<CarControl>),
    Uav(Subscription<UavControl>),
}

/// The command subscription of either vehicle.
pub struct CommandSub {
    topic: String,
    sub: Sub,
}

impl CommandSub {
    /// Subscribes to `topic` for `vehicle`'s command type.
    pub fn new(node: &mut RosNode, vehicle: VehicleKind, topic: &str) -> Result<CommandSub, NodeError> {
        let sub = match vehicle {
            VehicleKind::Car => Sub::Car(node.subscription(topic, qos::of(topics::CMD.qos))?),
            VehicleKind::Uav => Sub::Uav(node.subscription(topic, qos::of(topics::CMD.qos))?),
        };
        Ok(CommandSub { topic: node.resolve(topic), sub })
    }

    /// Every command waiting, with its stamp, counted in `health`;
    /// undecodable samples are counted in `unreadable`, logged and skipped.
    pub fn drain(&self, unreadable: &mut u64, health: &mut Health) -> Vec<(Command, Time)> {
        let mut out = Vec::new();
        match &self.sub {
            Sub::Car(s) => drain(|| s.take(), |(c, _)| out.push((convert::car_command(&c), c.header.stamp)), unreadable),
            Sub::Uav(s) => drain(|| s.take(), |(c, _)| out.push((convert::uav_command(&c), c.header.stamp)), unreadable),
        };
        health.received(&self.topic, out.len(), Instant::now());
        out
    }

    /// Wakes `exec` when a command arrives.
    pub fn watch(&mut self, exec: &mut Executor) -> Result<(), NodeError> {
        match &mut self.sub {
            Sub::Car(s) => exec.watch(s)?,
            Sub::Uav(s) => exec.watch(s)?,
        }
        Ok(())
    }
}

enum Pub {
    Car(Publisher<CarControl>),
    Uav(Publisher<UavControl>),
}

/// The command publisher of either vehicle.
pub struct CommandPub {
    topic: String,
    publisher: Pub,
}

impl CommandPub {
    /// Publishes on `topic` for `vehicle`.
    pub fn new(node: &mut RosNode, vehicle: VehicleKind, topic: &str) -> Result<CommandPub, NodeError> {
        let publisher = match vehicle {
            VehicleKind::Car => Pub::Car(node.publisher(topic, qos::of(topics::CMD.qos))?),
            VehicleKind::Uav => Pub::Uav(node.publisher(topic, qos::of(topics::CMD.qos))?),
        };
        Ok(CommandPub { topic: node.resolve(topic), publisher })
    }

    /// Sends `cmd` stamped `stamp`, counted in `health`.
    pub fn send(&self, cmd: &Command, stamp: Time, health: &mut Health) {
        let r = match (&self.publisher, convert::control(cmd, stamp)) {
            (Pub::Car(p), ControlMsg::Car(m)) => p.publish(m).map_err(|e| e.to_string()),
            (Pub::Uav(p), ControlMsg::Uav(m)) => p.publish(m).map_err(|e| e.to_string()),
            _ => Err("command for the other vehicle".to_string()),
        };
        match r {
            Ok(()) => health.sent(&self.topic),
            Err(e) => tracing::warn!(error = %e, "command not sent"),
        }
    }
}
