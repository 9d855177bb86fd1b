//! `oil node teacher_pid`: one PID teacher as a ROS 2 node. Subscribes to
//! `/waypoints` (nav_msgs/Path) and `/odom` (nav_msgs/Odometry); when both of
//! one stamp have arrived it publishes its command, with that stamp, on
//! `/teacher_K/cmd` (remap it to `/cmd` to drive the simulator directly).
//!
//! Own parameters: `vehicle` (car|uav), `teacher_id` (1-5), `max_idle_s`
//! (exit after this long without input; 0 = never). A Path that is not five
//! finite poses is dropped with a warning (at most one a second) and the node
//! keeps running.

use super::simulator::CommandPub;
use super::{shutdown_flag, stopping, NodeSetup};
use anyhow::Result;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_ros::{convert, qos, RosNode};
use std::collections::BTreeMap;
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
    let paths = node.subscription::<Path>("/waypoints", qos::lockstep())?;
    let odoms = node.subscription::<Odometry>("/odom", qos::lockstep())?;
    let out = CommandPub::new(&mut node, vehicle, &format!("/teacher_{id}/cmd"))?;
    let dt_default = ns.setup.sim.dt() as f64;
    let (mut pending_paths, mut pending_odoms) = (BTreeMap::<Time, Path>::new(), BTreeMap::<Time, Odometry>::new());
    let mut last: Option<Time> = None;
    let (mut last_input, mut last_warning) = (Instant::now(), None::<Instant>);
    let (mut sent, mut dropped) = (0u64, 0u64);
    while !stopping(&stop) {
        let mut got = false;
        while let Ok(Some((p, _))) = paths.take() {
            pending_paths.insert(p.header.stamp, p);
            got = true;
        }
        while let Ok(Some((o, _))) = odoms.take() {
            pending_odoms.insert(o.header.stamp, o);
            got = true;
        }
        if got {
            last_input = Instant::now();
        } else if max_idle > 0.0 && last_input.elapsed().as_secs_f64() > max_idle {
            tracing::info!("no input for {max_idle} s; exiting");
            break;
        }
        // Act on the newest stamp that has both messages and is newer than the last one acted on.
        let ready = pending_paths.keys().rev().find(|t| pending_odoms.contains_key(t) && last.is_none_or(|l| **t > l)).copied();
        if let Some(stamp) = ready {
            let (path, odom) = (&pending_paths[&stamp], &pending_odoms[&stamp]);
            match convert::observation(path, odom) {
                Ok(obs) => {
                    // The stamps' spacing, or the simulator's own step where they agree
                    // (stamps are rounded to the nanosecond), so that a lockstep run
                    // over DDS computes exactly what the same teacher does in process.
                    let measured = last.map(|l| stamp.as_secs_f64() - l.as_secs_f64()).unwrap_or(dt_default);
                    let dt = if (measured - dt_default).abs() < 1e-6 { dt_default } else { measured.max(1e-4) };
                    if last.is_some_and(|l| stamp < l) {
                        teacher.reset();
                    }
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
            last = Some(stamp);
            pending_paths.retain(|t, _| *t > stamp);
            pending_odoms.retain(|t, _| *t > stamp);
        } else {
            std::thread::sleep(Duration::from_micros(50));
        }
    }
    println!("{}", serde_json::json!({ "node": node.name(), "commands": sent, "dropped": dropped }));
    Ok(())
}
