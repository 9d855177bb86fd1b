//! `oil node simulator`: the vehicle simulator as a ROS 2 node. Publishes
//! `/track` (oil_msgs/TrackInfo, latched), `/odom` (nav_msgs/Odometry), `/waypoints` (nav_msgs/Path, ground truth in
//! the heading frame), `/clock` (rosgraph_msgs/Clock) and, with
//! `-p camera:=true`, `/camera/image_raw` (rgb8) and `/camera/camera_info`;
//! subscribes to `/cmd` (oil_msgs/CarControl or UavControl).
//!
//! Own parameters: `vehicle` (car|uav), `mode` (`lockstep`: a step as soon
//! as the command stamped with the current frame's time arrives — faster
//! than real time and deterministic; `realtime`: steps at `rate_hz` with the
//! newest command), `track` (a committed track's name, default the first
//! test track) or `track_file`, `max_steps` (0 = until SIGINT/SIGTERM),
//! `camera`, `watchdog_s` (realtime: the safe command — brake, or level
//! hover — once commands are older than this; lockstep: the frame is sent
//! again after this long without its command).
//!
//! On exit it prints one JSON line: steps, simulated time, distance along
//! the track, mean centre error, resets, safe commands, rejected commands.

use super::command_topics::CommandSub;
use super::{shutdown_flag, stopping, NodeSetup};
use crate::setup::find_track;
use anyhow::{bail, Result};
use oil_core::Command;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::TrackInfo;
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::std_msgs::Header;
use oil_ros::convert;
use oil_ros::{qos, RosNode};
use oil_sim::render::SceneRenderer;
use oil_sim::{Simulator, Track};
use ros2_client::Publisher;
use std::time::{Duration, Instant};

const OWN: &[&str] = &["mode", "track", "track_file", "max_steps", "camera", "watchdog_s"];

fn pick_track(ns: &NodeSetup) -> Result<Track> {
    find_track(ns.setup.vehicle, ns.own.get("track").map(String::as_str), ns.own.get("track_file").map(std::path::Path::new))
}

struct Outputs {
    odom: Publisher<Odometry>,
    path: Publisher<Path>,
    clock: Publisher<Clock>,
    camera: Option<(Publisher<Image>, Publisher<CameraInfo>, SceneRenderer)>,
}

impl Outputs {
    fn publish(&self, sim: &Simulator, stamp: Time) {
        let obs = sim.observe();
        let mut failures = Vec::new();
        if let Err(e) = self.clock.publish(Clock { clock: stamp }) {
            failures.push(format!("clock: {e}"));
        }
        if let Some((image, info, renderer)) = &self.camera {
            let frame = renderer.render(sim);
            let (w, h) = (frame.width, frame.height);
            let header = Header::new(stamp, "camera");
            if let Err(e) = image.publish(Image::rgb8(header.clone(), w, h, frame.data)) {
                failures.push(format!("image: {e}"));
            }
            let c = renderer.camera();
            let mut camera_info = CameraInfo::pinhole(header, w, h, c.fx as f64);
            camera_info.k = [c.fx as f64, 0.0, c.cx as f64, 0.0, c.fy as f64, c.cy as f64, 0.0, 0.0, 1.0];
            camera_info.p = [c.fx as f64, 0.0, c.cx as f64, 0.0, 0.0, c.fy as f64, c.cy as f64, 0.0, 0.0, 0.0, 1.0, 0.0];
            if let Err(e) = info.publish(camera_info) {
                failures.push(format!("camera_info: {e}"));
            }
        }
        if let Err(e) = self.path.publish(convert::path(&obs.waypoints, sim.vehicle(), stamp)) {
            failures.push(format!("waypoints: {e}"));
        }
        if let Err(e) = self.odom.publish(convert::odometry(&obs.state, sim.position(), stamp)) {
            failures.push(format!("odom: {e}"));
        }
        if !failures.is_empty() {
            tracing::warn!(?failures, "publishing failed");
        }
    }
}

/// What `/track` says about `track`.
pub fn track_info(track: &Track, stamp: Time) -> TrackInfo {
    let header = Header { stamp, frame_id: "map".into() };
    match track {
        Track::Car(t) => TrackInfo {
            header,
            name: t.name.clone(),
            vehicle: "car".into(),
            lap_length_m: t.length() as f64,
            width_m: t.width_m as f64,
            gates: 0,
        },
        Track::Uav(t) => TrackInfo {
            header,
            name: t.name.clone(),
            vehicle: "uav".into(),
            lap_length_m: t.length() as f64,
            width_m: 0.0,
            gates: t.gates.len() as u32,
        },
    }
}

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let vehicle = ns.setup.vehicle;
    let mode = ns.get("mode", "lockstep".to_string())?;
    if mode != "lockstep" && mode != "realtime" {
        bail!("parameter mode:=`{mode}`: lockstep or realtime");
    }
    let max_steps: u64 = ns.get("max_steps", 0)?;
    let watchdog = Duration::from_secs_f64(ns.get("watchdog_s", 0.5f64)?.max(1e-3));
    let track = pick_track(&ns)?;
    let mut sim = Simulator::new(&track, ns.setup.sim.clone());
    let stop = shutdown_flag()?;
    let mut node = RosNode::new("simulator", ns.ros.clone())?;
    let camera = if ns.get("camera", false)? {
        let renderer = SceneRenderer::for_simulator(&sim, ns.setup.sim.camera.clone());
        Some((
            node.publisher("/camera/image_raw", qos::sensor_data())?,
            node.publisher("/camera/camera_info", qos::sensor_data())?,
            renderer,
        ))
    } else {
        None
    };
    let out = Outputs {
        odom: node.publisher("/odom", qos::lockstep())?,
        path: node.publisher("/waypoints", qos::lockstep())?,
        clock: node.publisher("/clock", qos::clock())?,
        camera,
    };
    let commands = CommandSub::new(&mut node, vehicle, "/cmd")?;
    // Latched, so that a recorder started later still learns what the run was driven on.
    let track_pub: Publisher<TrackInfo> = node.publisher("/track", qos::latched())?;
    if let Err(e) = track_pub.publish(track_info(&track, Time::from_secs_f64(sim.time()))) {
        tracing::warn!(error = %e, "could not publish /track");
    }
    tracing::info!(track = track.name(), %mode, "simulator running");
    let dt = Duration::from_secs_f64(sim.dt() as f64);
    let (mut steps, mut progress, mut error_sum, mut resets, mut safe, mut rejected) = (0u64, 0.0f64, 0.0f64, 0u64, 0u64, 0u64);
    let mut latest: Option<(Command, Instant)> = None;
    let mut next_tick = Instant::now();
    while !stopping(&stop) && (max_steps == 0 || steps < max_steps) {
        let stamp = Time::from_secs_f64(sim.time());
        out.publish(&sim, stamp);
        let cmd = if mode == "lockstep" {
            // Wait for the command answering this frame; send the frame again if it is slow.
            let mut sent = Instant::now();
            loop {
                if stopping(&stop) {
                    break None;
                }
                if let Some((c, _)) = commands.drain().into_iter().rev().find(|(_, t)| *t == stamp) {
                    break Some(c);
                }
                if sent.elapsed() > watchdog {
                    tracing::debug!(?stamp, "no command for this frame yet; sending it again");
                    out.publish(&sim, stamp);
                    sent = Instant::now();
                }
                std::thread::sleep(Duration::from_micros(50));
            }
        } else {
            next_tick += dt;
            if let Some(wait) = next_tick.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            for (c, _) in commands.drain() {
                latest = Some((c, Instant::now()));
            }
            match latest {
                Some((c, at)) if at.elapsed() <= watchdog => Some(c),
                _ => {
                    safe += 1;
                    Some(sim.safe_command())
                }
            }
        };
        let Some(cmd) = cmd else { break };
        let info = sim.step(cmd);
        steps += 1;
        progress += info.progress_m as f64;
        error_sum += info.error_m as f64;
        if let Some(e) = &info.rejected {
            rejected += 1;
            tracing::warn!(error = %e, "command rejected; safe command applied");
        }
        if info.terminal {
            resets += 1;
            tracing::info!(reason = ?info.reason, "vehicle reset onto the track");
            sim.place_at(sim.track_position().progress);
        }
    }
    let summary = serde_json::json!({
        "node": node.name(),
        "track": track.name(),
        "mode": mode,
        "steps": steps,
        "sim_time_s": sim.time(),
        "progress_m": progress,
        "mean_error_m": error_sum / steps.max(1) as f64,
        "resets": resets,
        "safe_commands": safe,
        "rejected_commands": rejected,
    });
    println!("{summary}");
    Ok(())
}
