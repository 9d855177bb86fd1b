//! `oil node simulator`: the vehicle simulator as a ROS 2 node. Publishes
//! `/track` (oil_msgs/TrackInfo, latched), `/odom` (nav_msgs/Odometry),
//! `/waypoints` (nav_msgs/Path, ground truth in the heading frame), `/clock`
//! (rosgraph_msgs/Clock), `/sim/step` (oil_msgs/SimStep: what each step did,
//! for scoring over the graph) and, with `-p camera:=true`,
//! `/camera/image_raw` (rgb8) and `/camera/camera_info`; subscribes to
//! `/cmd` (oil_msgs/CarControl or UavControl) and `/sim/control`
//! (oil_msgs/SimControl: snapshot, restore, reset, forget — what OIL's
//! supervisor rolls its drivers out with), answered on `/sim/control_result`.
//!
//! Time: the published stamps never repeat. After a restore or a reset the
//! clock skips ahead by `episode_gap_s` (the simulated state's own time, which
//! the scoring protocol uses, is restored with it), so every frame has its
//! own stamp and controllers see a new episode by the gap.
//!
//! Own parameters: `vehicle` (car|uav), `mode` (`lockstep`: a step as soon
//! as the command stamped with the current frame's time arrives — faster
//! than real time and deterministic; `realtime`: steps at `rate_hz` with the
//! newest command), `track` (a committed track's name, default the first
//! test track) or `track_file`, `max_steps` (0 = until SIGINT/SIGTERM),
//! `camera`, `watchdog_s` (realtime: the safe command — brake, or level
//! hover — once commands are older than this; lockstep: the frame is sent
//! again after this long without its command), `episode_gap_s` (default 1;
//! more than oil_ros's SKIP_AHEAD_S).
//!
//! On exit it prints one JSON line: steps, simulated time, distance along
//! the track, mean centre error, resets, safe commands, rejected commands,
//! control requests, and steps per second from the first step to the last.

use super::NodeSetup;
use crate::defaults::Split;
use crate::setup::{find_track, load_tracks};
use anyhow::{bail, Result};
use oil_core::Command;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{SimControl, SimControlResult, SimStep, TrackInfo};
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_nodes::command_topics::CommandSub;
pub use oil_nodes::simulator_params::{SimMode, SimulatorParams};
use oil_ros::convert;
use oil_ros::executor::drain;
use oil_ros::{Executor, RosNode, Wake};
use oil_sim::render::SceneRenderer;
use oil_sim::{Simulator, Track};
use ros2_client::{Publisher, Subscription};
use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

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

/// What the simulator node keeps between steps: the simulation, the states
/// kept for `/sim/control`, and the offset of its published clock.
struct World {
    sim: Simulator,
    track: Track,
    /// The committed tracks a reset may name.
    tracks: Vec<Track>,
    snapshots: BTreeMap<u32, Simulator>,
    /// Published stamp = simulated time + offset (0 until the first restore or reset).
    clock_offset: f64,
    episode_gap: f64,
    /// The latest answers, so that a repeated request is answered, not redone.
    answered: VecDeque<SimControlResult>,
    requests: u64,
}

impl World {
    fn stamp(&self) -> Time {
        Time::from_secs_f64(self.sim.time() + self.clock_offset)
    }

    /// Answers `req`: a request seen before gets its first answer again
    /// (nothing is redone); a new one is carried out. True when the state
    /// changed (a new episode starts).
    fn answer(&mut self, req: &SimControl, cfg: &oil_sim::SimConfig) -> (SimControlResult, bool) {
        if let Some(a) = self.answered.iter().find(|a| a.request_id == req.request_id && a.op == req.op) {
            return (a.clone(), false);
        }
        self.requests += 1;
        let (result, changed) = self.handle(req, cfg);
        if !result.ok {
            tracing::warn!(op = %req.op, reason = %result.message, "control request refused");
        }
        self.answered.push_back(result.clone());
        if self.answered.len() > 64 {
            self.answered.pop_front();
        }
        (result, changed)
    }

    /// Carries out `req`; true when the state changed (a new episode starts).
    fn handle(&mut self, req: &SimControl, cfg: &oil_sim::SimConfig) -> (SimControlResult, bool) {
        let before = self.stamp();
        let (ok, message, changed) = match req.op.as_str() {
            "snapshot" => {
                self.snapshots.insert(req.snapshot_id, self.sim.clone());
                (true, String::new(), false)
            }
            "forget" => match self.snapshots.remove(&req.snapshot_id) {
                Some(_) => (true, String::new(), false),
                None => (false, format!("no snapshot {}", req.snapshot_id), false),
            },
            "restore" => match self.snapshots.get(&req.snapshot_id) {
                Some(s) => {
                    self.sim = s.clone();
                    if let Some(t) = self.tracks.iter().find(|t| t.name() == self.sim.track_name()) {
                        self.track = t.clone();
                    }
                    (true, String::new(), true)
                }
                None => (false, format!("no snapshot {}", req.snapshot_id), false),
            },
            "reset" => {
                let name = if req.track.is_empty() { self.track.name().to_string() } else { req.track.clone() };
                match self.tracks.iter().find(|t| t.name() == name) {
                    Some(t) => {
                        self.track = t.clone();
                        self.sim = Simulator::new(t, cfg.clone());
                        if req.progress_m > 0.0 && req.progress_m.is_finite() {
                            self.sim.place_at(req.progress_m);
                        }
                        (true, String::new(), true)
                    }
                    None => {
                        let names: Vec<&str> = self.tracks.iter().map(|t| t.name()).collect();
                        (false, format!("no {} track `{name}`: one of {}", self.sim.vehicle(), names.join(", ")), false)
                    }
                }
            }
            other => (false, format!("unknown op `{other}`: snapshot, restore, reset or forget"), false),
        };
        if changed {
            // The new episode starts episode_gap after the frame it replaces.
            self.clock_offset = before.as_secs_f64() + self.episode_gap - self.sim.time();
        }
        let result = SimControlResult {
            header: Header::new(self.stamp(), "map"),
            request_id: req.request_id,
            op: req.op.clone(),
            snapshot_id: req.snapshot_id,
            ok,
            message,
            track: self.track.name().to_string(),
            progress_m: self.sim.track_position().progress,
            lap_length_m: self.sim.lap_length() as f64,
        };
        (result, changed)
    }
}

/// The `/sim/control` side of the node.
struct Control {
    requests: Subscription<SimControl>,
    results: Publisher<SimControlResult>,
}

impl Control {
    /// Answers every waiting request; true when the state changed.
    fn serve(&self, world: &mut World, cfg: &oil_sim::SimConfig, unreadable: &mut u64) -> bool {
        let mut changed = false;
        drain(
            || self.requests.take(),
            |(req, _)| {
                let (result, c) = world.answer(&req, cfg);
                changed |= c;
                if let Err(e) = self.results.publish(result) {
                    tracing::warn!(error = %e, "control result not published");
                }
            },
            unreadable,
        );
        changed
    }
}

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<SimulatorParams>(args)?;
    let params: SimulatorParams = ns.config.params("simulator")?;
    let vehicle = ns.setup.vehicle;
    let (mode, max_steps, episode_gap) = (params.mode, params.max_steps, params.episode_gap_s);
    let watchdog = Duration::from_secs_f64(params.watchdog_s.max(1e-3));
    if episode_gap.is_nan() || episode_gap <= oil_ros::sync::SKIP_AHEAD_S {
        bail!(
            "parameter episode_gap_s:=`{episode_gap}`: more than {} s, so that controllers see the new episode",
            oil_ros::sync::SKIP_AHEAD_S
        );
    }
    let track = find_track(vehicle, params.track.as_deref(), params.track_file.as_deref().map(std::path::Path::new))?;
    let mut tracks = load_tracks(vehicle, &[], Split::Test)?;
    tracks.extend(load_tracks(vehicle, &[], Split::Train)?);
    if !tracks.iter().any(|t| t.name() == track.name()) {
        tracks.push(track.clone());
    }
    let sim_cfg = ns.setup.sim.clone();
    let sim = Simulator::new(&track, sim_cfg.clone());
    let mut world =
        World { sim, track, tracks, snapshots: BTreeMap::new(), clock_offset: 0.0, episode_gap, answered: VecDeque::new(), requests: 0 };
    let mut exec = Executor::new(None)?;
    let mut node = RosNode::new("simulator", ns.config.ros.clone())?;
    let camera = if params.camera {
        let renderer = SceneRenderer::for_simulator(&world.sim, sim_cfg.camera.clone());
        Some((node.publish_on(&topics::CAMERA_IMAGE)?, node.publish_on(&topics::CAMERA_INFO)?, renderer))
    } else {
        None
    };
    let mut out = Outputs {
        odom: node.publish_on(&topics::ODOM)?,
        path: node.publish_on(&topics::WAYPOINTS)?,
        clock: node.publish_on(&topics::CLOCK)?,
        camera,
    };
    let mut commands = CommandSub::new(&mut node, vehicle, topics::CMD.name)?;
    commands.watch(&mut exec)?;
    let step_pub: Publisher<SimStep> = node.publish_on(&topics::SIM_STEP)?;
    let mut control =
        Control { requests: node.subscribe_to(&topics::SIM_CONTROL)?, results: node.publish_on(&topics::SIM_CONTROL_RESULT)? };
    exec.watch(&mut control.requests)?;
    let mut unreadable = 0u64;
    // Latched, so that a recorder started later still learns what the run was driven on.
    let track_pub: Publisher<TrackInfo> = node.publish_on(&topics::TRACK)?;
    let publish_track = |world: &World| {
        if let Err(e) = track_pub.publish(track_info(&world.track, world.stamp())) {
            tracing::warn!(error = %e, "could not publish /track");
        }
    };
    publish_track(&world);
    tracing::info!(track = world.track.name(), mode = mode.as_str(), "simulator running");
    let dt = Duration::from_secs_f64(world.sim.dt() as f64);
    let (mut steps, mut progress, mut error_sum, mut resets, mut safe, mut rejected) = (0u64, 0.0f64, 0.0f64, 0u64, 0u64, 0u64);
    let mut latest: Option<(Command, Instant)> = None;
    let mut next_tick = Instant::now();
    let mut shown_track = world.track.name().to_string();
    // From the first step to the last: the stepping rate, discovery left out.
    let (mut first_step, mut stepping) = (None::<Instant>, Duration::ZERO);
    'frames: while !exec.stopping() && (max_steps == 0 || steps < max_steps) {
        if world.track.name() != shown_track {
            shown_track = world.track.name().to_string();
            publish_track(&world);
            if let Some((_, _, renderer)) = &mut out.camera {
                *renderer = SceneRenderer::for_simulator(&world.sim, sim_cfg.camera.clone());
            }
        }
        let stamp = world.stamp();
        out.publish(&world.sim, stamp);
        let cmd = if mode == SimMode::Lockstep {
            // Wait for the command answering this frame; send the frame again if it is slow.
            let mut sent = Instant::now();
            loop {
                if control.serve(&mut world, &sim_cfg, &mut unreadable) {
                    continue 'frames;
                }
                if let Some((c, _)) = commands.drain(&mut unreadable).into_iter().rev().find(|(_, t)| *t == stamp) {
                    break Some(c);
                }
                match exec.wait(Some(sent + watchdog))? {
                    Wake::Stop | Wake::Idle => break None,
                    Wake::Ready => {}
                    Wake::Deadline => {
                        tracing::debug!(?stamp, "no command for this frame yet; sending it again");
                        out.publish(&world.sim, stamp);
                        sent = Instant::now();
                    }
                }
            }
        } else {
            next_tick += dt;
            // Inputs wait in their readers until the tick.
            while !matches!(exec.wait(Some(next_tick))?, Wake::Deadline | Wake::Stop | Wake::Idle) {}
            if exec.stopping() {
                break;
            }
            if control.serve(&mut world, &sim_cfg, &mut unreadable) {
                continue 'frames;
            }
            for (c, _) in commands.drain(&mut unreadable) {
                latest = Some((c, Instant::now()));
            }
            match latest {
                Some((c, at)) if at.elapsed() <= watchdog => Some(c),
                _ => {
                    safe += 1;
                    Some(world.sim.safe_command())
                }
            }
        };
        let Some(cmd) = cmd else { break };
        let started = *first_step.get_or_insert_with(Instant::now);
        stepping = started.elapsed();
        let sim = &mut world.sim;
        let info = sim.step(cmd);
        steps += 1;
        progress += info.progress_m as f64;
        error_sum += info.error_m as f64;
        if let Some(e) = &info.rejected {
            rejected += 1;
            tracing::warn!(error = %e, "command rejected; safe command applied");
        }
        let reason = info.reason.map(|r| format!("{r:?}")).unwrap_or_default();
        if info.terminal {
            resets += 1;
            tracing::info!(reason = %reason, "vehicle reset onto the track");
            sim.place_at(sim.track_position().progress);
        }
        let step = SimStep {
            header: Header::new(stamp, "map"),
            progress_m: info.progress_m,
            error_m: info.error_m,
            forward_speed: info.forward_speed,
            terminal: info.terminal,
            reason,
            rejected: info.rejected.is_some(),
        };
        if let Err(e) = step_pub.publish(step) {
            tracing::warn!(error = %e, "could not publish /sim/step");
        }
    }
    tracing::info!(steps, resets, "simulator stopped");
    let summary = serde_json::json!({
        "node": node.name(),
        "track": world.track.name(),
        "mode": mode.as_str(),
        "steps": steps,
        "sim_time_s": world.sim.time(),
        "progress_m": progress,
        "mean_error_m": error_sum / steps.max(1) as f64,
        "resets": resets,
        "safe_commands": safe,
        "rejected_commands": rejected,
        "control_requests": world.requests,
        "steps_per_s": if steps > 1 { (steps - 1) as f64 / stepping.as_secs_f64().max(1e-9) } else { 0.0 },
    });
    println!("{summary}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::{CarCommand, Command, VehicleKind};

    fn world() -> (World, oil_sim::SimConfig) {
        let mut tracks = load_tracks(VehicleKind::Car, &[], Split::Train).unwrap();
        let cfg = oil_sim::SimConfig::for_vehicle(VehicleKind::Car);
        let track = tracks.remove(0);
        let sim = Simulator::new(&track, cfg.clone());
        let w = World {
            sim,
            track: track.clone(),
            tracks: vec![track],
            snapshots: BTreeMap::new(),
            clock_offset: 0.0,
            episode_gap: 1.0,
            answered: VecDeque::new(),
            requests: 0,
        };
        (w, cfg)
    }

    fn req(id: u32, op: &str) -> SimControl {
        SimControl { request_id: id, op: op.into(), snapshot_id: 1, ..SimControl::default() }
    }

    fn drive(w: &mut World, steps: usize) {
        for _ in 0..steps {
            w.sim.step(Command::Car(CarCommand { throttle: 0.6, steering: 0.05 }));
        }
    }

    #[test]
    fn restore_brings_the_state_back_and_the_clock_skips_ahead() {
        let (mut w, cfg) = world();
        drive(&mut w, 40);
        let (r, changed) = w.answer(&req(1, "snapshot"), &cfg);
        assert!(r.ok && !changed, "{r:?}");
        let kept = (w.sim.observe(), w.stamp());
        drive(&mut w, 60);
        let before = w.stamp();
        let (r, changed) = w.answer(&req(2, "restore"), &cfg);
        assert!(r.ok && changed, "{r:?}");
        assert_eq!(w.sim.observe(), kept.0, "the kept state, exactly");
        assert_eq!(r.header.stamp, w.stamp());
        assert!((w.stamp().as_secs_f64() - before.as_secs_f64() - 1.0).abs() < 1e-6, "one episode gap after the abandoned frame");
        assert!(w.stamp() > kept.1, "stamps never repeat");
        // The same request again is answered again, not redone.
        drive(&mut w, 10);
        let again = w.answer(&req(2, "restore"), &cfg);
        assert_eq!(again, (r, false));
        assert_ne!(w.sim.observe(), kept.0);
        assert_eq!(w.requests, 2);
    }

    #[test]
    fn bad_requests_are_refused_with_the_reason_and_change_nothing() {
        let (mut w, cfg) = world();
        drive(&mut w, 20);
        let state = w.sim.observe();
        let (r, changed) = w.answer(&req(1, "restore"), &cfg);
        assert!(!r.ok && !changed && r.message.contains("no snapshot 1"), "{r:?}");
        let (r, _) = w.answer(&req(2, "teleport"), &cfg);
        assert!(!r.ok && r.message.contains("unknown op `teleport`"), "{r:?}");
        let (r, _) = w.answer(&SimControl { track: "nowhere".into(), ..req(3, "reset") }, &cfg);
        assert!(!r.ok && r.message.contains("no car track `nowhere`") && r.message.contains(w.track.name()), "{r:?}");
        let (r, _) = w.answer(&req(4, "forget"), &cfg);
        assert!(!r.ok, "{r:?}");
        assert_eq!(w.sim.observe(), state);
        // A reset to the current track starts the lap over, at the given place.
        let (r, changed) = w.answer(&SimControl { progress_m: 100.0, ..req(5, "reset") }, &cfg);
        assert!(r.ok && changed && (r.progress_m - 100.0).abs() < 1.0, "{r:?}");
    }
}
