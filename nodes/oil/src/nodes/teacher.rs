//! `oil node teacher_pid`: one PID teacher as a ROS 2 node. Subscribes to
//! `/waypoints` (nav_msgs/Path) and `/odom` (nav_msgs/Odometry); when both of
//! one stamp have arrived it publishes its command, with that stamp, on
//! `/teacher_K/cmd` (remap it to `/cmd` to drive the simulator directly).
//!
//! Own parameters: `vehicle` (car|uav), `teacher_id` (1-5), `max_idle_s`
//! (exit after this long without input; 0 = never). A Path that is not five
//! finite poses is dropped with a warning (at most one a second) and the node
//! keeps running.

use super::command_topics::CommandPub;
use super::{shutdown_flag, stopping, NodeSetup};
use anyhow::Result;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::topics;
use oil_ros::{convert, ObservationSync, RosNode};
use std::time::{Duration, Instant};

const OWN: &[&str] = &["teacher_id", "max_idle_s"];

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let vehicle = ns.setup.vehicle;
    let id: usize = ns.get("teacher_id", 1)?;
    let max_idle: f64 = ns.get("max_idle_s", 0.0)?;
    let mut teacher = ns.setup.teacher(id)?;
    let stop = shutdown_flag()?;
    let mut node = RosNode::new(&format!("teacher_{id}"), ns.ros.clone())?;
    let paths = node.subscribe_to::<Path>(&topics::WAYPOINTS)?;
    let odoms = node.subscribe_to::<Odometry>(&topics::ODOM)?;
    let out = CommandPub::new(&mut node, vehicle, &topics::teacher_cmd(id))?;
    let dt_default = ns.setup.sim.dt() as f64;
    let mut sync = ObservationSync::new();
    let (mut last_input, mut last_warning) = (Instant::now(), None::<Instant>);
    let (mut sent, mut dropped) = (0u64, 0u64);
    while !stopping(&stop) {
        if super::drain_inputs(&paths, &odoms, &mut sync) {
            last_input = Instant::now();
        } else if max_idle > 0.0 && last_input.elapsed().as_secs_f64() > max_idle {
            tracing::info!("no input for {max_idle} s; exiting");
            break;
        }
        let mut previous = sync.last();
        let Some((stamp, path, odom)) = sync.take_ready() else {
            std::thread::sleep(Duration::from_micros(50));
            continue;
        };
        if sync.take_restarted() {
            teacher.reset();
            previous = None;
        }
        match convert::observation(&path, &odom) {
            Ok(obs) => {
                // The stamps' spacing, or the simulator's own step where they agree
                // (stamps are rounded to the nanosecond), so that a lockstep run
                // over DDS computes exactly what the same teacher does in process.
                let measured = previous.map(|l| stamp.as_secs_f64() - l.as_secs_f64()).unwrap_or(dt_default);
                let dt = if (measured - dt_default).abs() < 1e-6 { dt_default } else { measured.max(1e-4) };
                let cmd = teacher.act(&obs, dt as f32);
                out.send(&cmd, stamp);
                sent += 1;
            }
            Err(e) => {
                dropped += 1;
                if last_warning.is_none_or(|w| w.elapsed() > Duration::from_secs(1)) {
                    tracing::warn!(error = %e, dropped, "waypoints dropped");
                    last_warning = Some(Instant::now());
                }
            }
        }
    }
    println!("{}", serde_json::json!({ "node": node.name(), "commands": sent, "dropped": dropped }));
    Ok(())
}
