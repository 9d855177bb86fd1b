//! `simulator`: the vehicle simulator as a ROS 2 node on the committed
//! tracks (`oil node simulator`). Publishes
//! `/track` (oil_msgs/TrackInfo, latched), `/odom` (nav_msgs/Odometry),
//! `/waypoints` (nav_msgs/Path, ground truth in the heading frame), `/tf`
//! and latched `/tf_static` (tf2_msgs/TFMessage), latched `/track/markers`
//! and per frame `/waypoints/markers` (visualization_msgs/MarkerArray, what
//! a 3D view draws: [`crate::markers`]), `/clock`
//! (rosgraph_msgs/Clock), `/sim/step` (oil_msgs/SimStep: what each step did,
//! for scoring over the graph) and, with `-p camera:=true`,
//! `/camera/image_raw` (rgb8) and `/camera/camera_info`; subscribes to
//! `/cmd` (oil_msgs/CarControl or UavControl) and `/sim/control`
//! (oil_msgs/SimControl: snapshot, restore, reset, forget — what OIL's
//! supervisor rolls its drivers out with), answered on `/sim/control_result`.
//! A ROS user's services beside it ([`crate::sim_services`]): `/sim/reset`
//! (to a track position or a pose), `/sim/pause`, `/sim/step_frames` (a
//! paused simulation steps N frames), and `/sim/events` (crashes, leaving
//! the road, laps, resets, pauses).
//!
//! Time: the published stamps never repeat. After a restore or a reset the
//! clock skips ahead by `episode_gap_s` (the simulated state's own time, which
//! the scoring protocol uses, is restored with it), so every frame has its
//! own stamp and controllers see a new episode by the gap.
//!
//! Modes ([`SimulatorParams`]): `lockstep`, a step as soon as the command
//! stamped with the current frame's time arrives — faster than real time
//! and deterministic; `realtime`, steps at `rate_hz` with the newest
//! command and the safe command (brake, or level hover) once commands are
//! older than `watchdog_s`.
//!
//! On exit it prints one JSON line: steps, simulated time, distance along
//! the track, mean centre error, resets, safe commands, rejected commands,
//! control requests, and steps per second from the first step to the last.

use crate::command_topics::CommandSub;
use crate::sim_services::SimServices;
use crate::simulator_params::{SimMode, SimulatorParams};
use crate::NodeError;
use oil_core::{Command, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{SimControl, SimControlResult, SimStep, TrackInfo};
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::services::{ResetVehicleRequest, ResetVehicleResponse};
use oil_msgs::std_msgs::Header;
use oil_msgs::tf2_msgs::TFMessage;
use oil_msgs::topics;
use oil_msgs::visualization_msgs::MarkerArray;
use oil_ros::executor::drain;
use oil_ros::{convert, Executor, ParameterServices, ParameterTable, RosArgs, RosNode, Wake};
use oil_ros::{Publisher, Subscription};
use oil_sim::render::SceneRenderer;
use oil_sim::{SimConfig, Simulator, Track};
use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

struct Outputs {
    odom: Publisher<Odometry>,
    path: Publisher<Path>,
    clock: Publisher<Clock>,
    tf: Publisher<TFMessage>,
    markers: Publisher<MarkerArray>,
    camera: Option<(Publisher<Image>, Publisher<CameraInfo>, SceneRenderer)>,
}

impl Outputs {
    fn publish(&self, sim: &Simulator, stamp: Time) {
        let mut failures = Vec::new();
        if let Err(e) = self.clock.publish(Clock { clock: stamp }) {
            failures.push(format!("clock: {e}"));
        }
        if let Some((image, info, renderer)) = &self.camera {
            let frame = renderer.render(sim);
            let (w, h) = (frame.width, frame.height);
            let header = Header::new(stamp, convert::frames::CAMERA_OPTICAL);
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
        self.observation(sim, stamp, true, &mut failures);
        if !failures.is_empty() {
            tracing::warn!(?failures, "publishing failed");
        }
    }

    /// The frame's waypoints and odometry, the two inputs a controller
    /// answers, with the waypoints' markers when `markers`; again (without
    /// the markers, which a viewer needs once) after `publish`.
    fn observation(&self, sim: &Simulator, stamp: Time, markers: bool, failures: &mut Vec<String>) {
        let obs = sim.observe();
        let path = convert::path(&obs.waypoints, sim.vehicle(), stamp);
        if markers {
            if let Err(e) = self.markers.publish(crate::markers::waypoint_markers(&path, "waypoints", crate::markers::GROUND_TRUTH)) {
                failures.push(format!("waypoint markers: {e}"));
            }
        }
        if let Err(e) = self.path.publish(path) {
            failures.push(format!("waypoints: {e}"));
        }
        let odom = convert::odometry(&obs.state, sim.position(), stamp);
        if let Err(e) = self.tf.publish(convert::tf(&odom, sim.vehicle())) {
            failures.push(format!("tf: {e}"));
        }
        if let Err(e) = self.odom.publish(odom) {
            failures.push(format!("odom: {e}"));
        }
    }

    /// Realtime: the frame's waypoints and odometry once more, while its command has not come.
    fn resend(&self, sim: &Simulator, stamp: Time) {
        let mut failures = Vec::new();
        self.observation(sim, stamp, false, &mut failures);
        if !failures.is_empty() {
            tracing::warn!(?failures, "sending the frame again failed");
        }
    }
}

/// `/tf_static` of the simulated vehicle: the camera where the renderer mounts it.
pub fn static_frames(sim: &Simulator, stamp: Time) -> TFMessage {
    let cam = &sim.config().camera;
    convert::tf_static(cam.mount_position, cam.mount_pitch_deg, stamp)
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
    fn serve(&self, logic: &mut SimulatorNode, unreadable: &mut u64) -> bool {
        let mut changed = false;
        drain(
            || self.requests.take(),
            |(req, _)| {
                let (result, c) = logic.on_control(&req);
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

/// What the node counted, for its summary.
#[derive(Debug, Default)]
struct Counts {
    steps: u64,
    progress_m: f64,
    error_sum_m: f64,
    resets: u64,
    safe: u64,
    rejected: u64,
    /// Realtime: steps driven by the command answering their own frame.
    answered: u64,
    /// Realtime: steps driven by an older frame's command (within the watchdog).
    stale: u64,
    /// Realtime: frames sent again while their command had not come.
    resent: u64,
    /// Realtime: times the watchdog stopped a vehicle that had been driven, and the
    /// longest time from the last command's arrival to the safe command's step.
    watchdog_stops: u64,
    longest_stop: Option<Duration>,
    /// Realtime: safe commands before the first command came (discovery).
    waiting: u64,
    /// The first lap, the protocol's score: (steps, mean centre error, resets) when the progress first reached a lap.
    first_lap: Option<(u64, f64, u64)>,
    /// From the first step to the last: the stepping rate, discovery left out.
    first_step: Option<Instant>,
    stepping: Duration,
}

/// Realtime: the newest command received (newest by its stamp), and when it arrived.
#[derive(Debug, Clone, Copy)]
struct Received {
    cmd: Command,
    /// The stamp of the frame it answers.
    stamp: Time,
    at: Instant,
}

/// The simulator's logic, without DDS: requests on `/sim/control` are
/// answered by [`SimulatorNode::on_control`], a command steps it with
/// [`SimulatorNode::step`], which returns the `/sim/step` to publish.
pub struct SimulatorNode {
    world: World,
    cfg: SimConfig,
    counts: Counts,
    /// Realtime: the newest command, and whether the watchdog has taken over from it.
    latest: Option<Received>,
    stopped: bool,
}

impl SimulatorNode {
    /// Drives `track` (one of `tracks`, which a reset may name) with `cfg`;
    /// the clock skips `episode_gap_s` after a restore or reset.
    pub fn new(track: Track, mut tracks: Vec<Track>, cfg: SimConfig, episode_gap_s: f64) -> Result<SimulatorNode, NodeError> {
        if episode_gap_s.is_nan() || episode_gap_s <= oil_ros::sync::SKIP_AHEAD_S {
            return Err(NodeError::Config(format!(
                "parameter episode_gap_s:=`{episode_gap_s}`: more than {} s, so that controllers see the new episode",
                oil_ros::sync::SKIP_AHEAD_S
            )));
        }
        if !tracks.iter().any(|t| t.name() == track.name()) {
            tracks.push(track.clone());
        }
        let sim = Simulator::new(&track, cfg.clone());
        let world = World {
            sim,
            track,
            tracks,
            snapshots: BTreeMap::new(),
            clock_offset: 0.0,
            episode_gap: episode_gap_s,
            answered: VecDeque::new(),
            requests: 0,
        };
        Ok(SimulatorNode { world, cfg, counts: Counts::default(), latest: None, stopped: false })
    }

    /// The stamp of the current frame.
    pub fn stamp(&self) -> Time {
        self.world.stamp()
    }

    /// The simulation.
    pub fn sim(&self) -> &Simulator {
        &self.world.sim
    }

    /// The track driven now.
    pub fn track(&self) -> &Track {
        &self.world.track
    }

    /// Input: a `/sim/control` request. Output: its answer, and whether a new episode starts.
    pub fn on_control(&mut self, req: &SimControl) -> (SimControlResult, bool) {
        self.world.answer(req, &self.cfg)
    }

    /// Input: a `/sim/reset` request. Output: its answer, and whether a new
    /// episode starts. A request that cannot be done (an unknown track, a
    /// place off the road, numbers that are not finite) changes nothing.
    pub fn on_reset(&mut self, req: &ResetVehicleRequest) -> (ResetVehicleResponse, bool) {
        let refuse = |message: String, w: &World| {
            let track = w.track.name().to_string();
            (
                ResetVehicleResponse {
                    success: false,
                    message,
                    track,
                    progress_m: w.sim.track_position().progress,
                    lap_length_m: w.sim.lap_length() as f64,
                },
                false,
            )
        };
        let p = &req.pose;
        let numbers = [req.progress_m, req.lateral_m, req.heading_offset_rad, p.position.x, p.position.y, p.position.z, p.orientation.w];
        if numbers.iter().any(|v| !v.is_finite()) {
            return refuse("progress_m, lateral_m, heading_offset_rad and the pose must be finite numbers".into(), &self.world);
        }
        let before = (self.world.sim.clone(), self.world.track.clone(), self.world.clock_offset);
        let as_control = SimControl { op: "reset".into(), track: req.track.clone(), ..SimControl::default() };
        let (result, changed) = self.world.handle(&as_control, &self.cfg);
        if !result.ok {
            return refuse(result.message, &self.world);
        }
        let sim = &self.world.sim;
        let (progress, lateral, heading) = if req.at_pose {
            let at = nalgebra::Vector3::new(p.position.x as f32, p.position.y as f32, p.position.z as f32);
            let on = sim.path().project(&at, None);
            let (_, _, yaw) = p.orientation.to_euler();
            (on.s as f64, on.lateral, oil_sim::geometry::wrap_angle(yaw as f32 - sim.path().heading_at(on.s)))
        } else {
            (req.progress_m, req.lateral_m as f32, req.heading_offset_rad as f32)
        };
        let road = match &self.world.track {
            Track::Car(t) => Some(t.width_m),
            Track::Uav(_) => None,
        };
        if let Some(width) = road.filter(|w| lateral.abs() > w * 0.5) {
            (self.world.sim, self.world.track, self.world.clock_offset) = before;
            return refuse(format!("{lateral:.2} m from the centre is off the {width} m road"), &self.world);
        }
        let sim = &mut self.world.sim;
        sim.place(progress, lateral, heading);
        let response = ResetVehicleResponse {
            success: true,
            message: String::new(),
            track: self.world.track.name().to_string(),
            progress_m: sim.track_position().progress,
            lap_length_m: sim.lap_length() as f64,
        };
        (response, changed)
    }

    /// Laps driven since the node started (progress over the lap length, whole laps).
    pub fn laps(&self) -> u64 {
        (self.counts.progress_m / self.world.sim.lap_length().max(1.0) as f64).floor().max(0.0) as u64
    }

    /// Input: the command for the frame stamped `stamp`. Output: what the step did.
    pub fn step(&mut self, cmd: Command, stamp: Time) -> SimStep {
        let c = &mut self.counts;
        let started = *c.first_step.get_or_insert_with(Instant::now);
        c.stepping = started.elapsed();
        let sim = &mut self.world.sim;
        let info = sim.step(cmd);
        c.steps += 1;
        c.progress_m += info.progress_m as f64;
        c.error_sum_m += info.error_m as f64;
        if c.first_lap.is_none() && c.progress_m >= sim.lap_length() as f64 {
            c.first_lap = Some((c.steps, c.error_sum_m / c.steps as f64, c.resets + info.terminal as u64));
        }
        if let Some(e) = &info.rejected {
            c.rejected += 1;
            tracing::warn!(error = %e, "command rejected; safe command applied");
        }
        let reason = info.reason.map(|r| format!("{r:?}")).unwrap_or_default();
        if info.terminal {
            c.resets += 1;
            tracing::info!(reason = %reason, "vehicle reset onto the track");
            sim.place_at(sim.track_position().progress);
        }
        SimStep {
            header: Header::new(stamp, "map"),
            progress_m: info.progress_m,
            error_m: info.error_m,
            forward_speed: info.forward_speed,
            terminal: info.terminal,
            reason,
            rejected: info.rejected.is_some(),
        }
    }

    /// The safe command, counted: realtime, when commands are older than the watchdog.
    pub fn safe_command(&mut self) -> Command {
        self.counts.safe += 1;
        self.world.sim.safe_command()
    }

    /// Realtime input: a command for the frame `stamp` that arrived `at`;
    /// kept if it answers a frame no older than the newest kept one.
    pub fn on_command(&mut self, cmd: Command, stamp: Time, at: Instant) {
        if self.latest.is_none_or(|l| stamp >= l.stamp) {
            self.latest = Some(Received { cmd, stamp, at });
        }
    }

    /// Realtime: the command for the step of the frame `stamp` at `now` — the
    /// newest received if it arrived within `watchdog`, else the safe command;
    /// counted as answered (it answers this frame), stale (an older frame's) or
    /// safe, and the first safe command after a driven step as a watchdog stop.
    pub fn realtime_command(&mut self, stamp: Time, now: Instant, watchdog: Duration) -> Command {
        match self.latest {
            Some(r) if now.saturating_duration_since(r.at) <= watchdog => {
                self.stopped = false;
                if r.stamp == stamp {
                    self.counts.answered += 1;
                } else {
                    self.counts.stale += 1;
                }
                r.cmd
            }
            Some(r) => {
                if !self.stopped {
                    self.stopped = true;
                    let gap = now.saturating_duration_since(r.at);
                    self.counts.watchdog_stops += 1;
                    self.counts.longest_stop = Some(self.counts.longest_stop.map_or(gap, |g| g.max(gap)));
                    tracing::warn!(since_ms = gap.as_secs_f64() * 1e3, "no command within the watchdog: safe command");
                }
                self.safe_command()
            }
            None => {
                self.counts.waiting += 1;
                self.safe_command()
            }
        }
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.counts.steps
    }

    /// Its counts in the node's `/diagnostics`: safe, stale and rejected
    /// commands and watchdog stops are problems; steps, resets, resent
    /// frames and control requests are counts; the mode and track values.
    pub fn report(&self, h: &mut oil_ros::Health, mode: SimMode) {
        let c = &self.counts;
        h.total("steps", c.steps);
        h.total("resets", c.resets);
        h.total("resent_frames", c.resent);
        h.total("control_requests", self.world.requests);
        // Before the first command the safe command holds the vehicle: waiting, not a fault.
        h.problem_total("safe_commands", c.safe.saturating_sub(c.waiting));
        h.problem_total("stale_commands", c.stale);
        h.problem_total("rejected_commands", c.rejected);
        h.problem_total("watchdog_stops", c.watchdog_stops);
        h.set("mode", mode.as_str());
        h.set("track", self.world.track.name());
    }

    /// What the node prints on exit: the counts; `lap_time_s`, `lap_mean_error_m`
    /// and `lap_resets`, the protocol's car score of the first lap from the
    /// start (null until a lap is driven; resets are the simulator's, no
    /// checkpoint timeouts); realtime, the share of steps after the first
    /// command that their own frame's command drove (`answered_share`).
    pub fn summary(&self, name: &str, mode: SimMode) -> serde_json::Value {
        let c = &self.counts;
        let dt = self.world.sim.dt() as f64;
        let driven = c.steps.saturating_sub(c.waiting);
        serde_json::json!({
            "node": name,
            "track": self.world.track.name(),
            "mode": mode.as_str(),
            "steps": c.steps,
            "sim_time_s": self.world.sim.time(),
            "progress_m": c.progress_m,
            "mean_error_m": c.error_sum_m / c.steps.max(1) as f64,
            "resets": c.resets,
            "safe_commands": c.safe,
            "answered": c.answered,
            "answered_share": if driven > 0 { c.answered as f64 / driven as f64 } else { 0.0 },
            "waiting_for_first_command": c.waiting,
            "lap_time_s": c.first_lap.map(|(steps, _, _)| steps as f64 * dt),
            "lap_mean_error_m": c.first_lap.map(|(_, e, _)| e),
            "lap_resets": c.first_lap.map(|(_, _, r)| r),
            "stale_commands": c.stale,
            "resent_frames": c.resent,
            "watchdog_stops": c.watchdog_stops,
            "watchdog_stop_ms": c.longest_stop.map(|d| d.as_secs_f64() * 1e3),
            "rejected_commands": c.rejected,
            "control_requests": self.world.requests,
            "steps_per_s": if c.steps > 1 { (c.steps - 1) as f64 / c.stepping.as_secs_f64().max(1e-9) } else { 0.0 },
        })
    }
}

/// The node's topics.
struct Io {
    out: Outputs,
    commands: CommandSub,
    control: Control,
    steps: Publisher<SimStep>,
    track: Publisher<TrackInfo>,
    tf_static: Publisher<TFMessage>,
    track_markers: Publisher<MarkerArray>,
    unreadable: u64,
    timing: Timing,
    parameters: Option<Parameters>,
    services: SimServices,
}

/// What a frame's wait ended with.
enum Frame {
    /// Step with this command.
    Step(Command),
    /// A control request changed the state: publish the new frame.
    NewEpisode,
    /// The simulation was paused and may step again: publish the frame.
    Resumed,
    /// Stop.
    Stop,
}

impl Io {
    fn connect(node: &mut RosNode, exec: &mut Executor, vehicle: VehicleKind, camera: Option<SceneRenderer>) -> Result<Io, NodeError> {
        let camera = match camera {
            Some(r) => Some((node.publish_on(&topics::CAMERA_IMAGE)?, node.publish_on(&topics::CAMERA_INFO)?, r)),
            None => None,
        };
        let out = Outputs {
            odom: node.publish_on(&topics::ODOM)?,
            path: node.publish_on(&topics::WAYPOINTS)?,
            clock: node.publish_on(&topics::CLOCK)?,
            tf: node.publish_on(&topics::TF)?,
            markers: node.publish_on(&topics::WAYPOINT_MARKERS)?,
            camera,
        };
        let mut commands = CommandSub::new(node, vehicle, topics::CMD.name)?;
        commands.watch(exec)?;
        let mut control =
            Control { requests: node.subscribe_to(&topics::SIM_CONTROL)?, results: node.publish_on(&topics::SIM_CONTROL_RESULT)? };
        exec.watch(&mut control.requests)?;
        // Latched, so that a recorder started later still learns what the run was driven on.
        let track = node.publish_on(&topics::TRACK)?;
        let tf_static = node.publish_on(&topics::TF_STATIC)?;
        let track_markers = node.publish_on(&topics::TRACK_MARKERS)?;
        let steps = node.publish_on(&topics::SIM_STEP)?;
        let timing = Timing::of(&SimulatorParams::default());
        let services = SimServices::new(node, exec)?;
        Ok(Io { out, commands, control, steps, track, tf_static, track_markers, unreadable: 0, timing, parameters: None, services })
    }

    /// The latched `/track`, `/tf_static` and `/track/markers` of the episode.
    fn publish_track(&self, logic: &SimulatorNode) {
        if let Err(e) = self.track.publish(track_info(logic.track(), logic.stamp())) {
            tracing::warn!(error = %e, "could not publish /track");
        }
        if let Err(e) = self.tf_static.publish(static_frames(logic.sim(), logic.stamp())) {
            tracing::warn!(error = %e, "could not publish /tf_static");
        }
        if let Err(e) = self.track_markers.publish(crate::markers::track_markers(logic.track(), logic.stamp())) {
            tracing::warn!(error = %e, "could not publish /track/markers");
        }
    }

    /// Lockstep: waits for the command answering the frame `stamp`, sending the frame again when it is slow.
    fn lockstep(&mut self, logic: &mut SimulatorNode, exec: &mut Executor, stamp: Time) -> Result<Frame, NodeError> {
        let mut sent = Instant::now();
        loop {
            if self.serve_requests(logic) {
                return Ok(Frame::NewEpisode);
            }
            let waiting = self.commands.drain(&mut self.unreadable, exec.health());
            if let Some((c, _)) = waiting.into_iter().rev().find(|(_, t)| *t == stamp) {
                return Ok(Frame::Step(c));
            }
            match exec.wait(Some(sent + self.timing.lockstep_resend))? {
                Wake::Stop | Wake::Idle => return Ok(Frame::Stop),
                Wake::Ready => {}
                Wake::Deadline => {
                    tracing::debug!(?stamp, "no command for this frame yet; sending it again");
                    self.out.publish(logic.sim(), stamp);
                    sent = Instant::now();
                }
            }
        }
    }

    /// Realtime: takes commands as they arrive until the tick, sending the
    /// frame's observation again every `resend_s` while its own command
    /// has not come; then steps with the newest command (the safe one when it
    /// is older than the watchdog).
    fn realtime(&mut self, logic: &mut SimulatorNode, exec: &mut Executor, stamp: Time, tick: Instant) -> Result<Frame, NodeError> {
        let mut answered = false;
        let resend = self.timing.resend;
        let mut resend_at = (resend > Duration::ZERO).then(|| Instant::now() + resend);
        loop {
            let deadline = match resend_at {
                Some(r) if !answered => r.min(tick),
                _ => tick,
            };
            let wake = exec.wait(Some(deadline))?;
            if exec.stopping() || matches!(wake, Wake::Stop) {
                return Ok(Frame::Stop);
            }
            self.serve_parameters();
            if self.services.serve(logic) {
                return Ok(Frame::NewEpisode);
            }
            let now = Instant::now();
            for (c, t) in self.commands.drain(&mut self.unreadable, exec.health()) {
                answered |= t == stamp;
                logic.on_command(c, t, now);
            }
            if now >= tick {
                break;
            }
            if resend_at.is_some_and(|r| !answered && now >= r) {
                self.out.resend(logic.sim(), stamp);
                logic.counts.resent += 1;
                resend_at = Some(now + resend);
            }
        }
        if self.control.serve(logic, &mut self.unreadable) {
            self.services.event(logic, "reset", "/sim/control");
            return Ok(Frame::NewEpisode);
        }
        Ok(Frame::Step(logic.realtime_command(stamp, Instant::now(), self.timing.watchdog)))
    }

    /// Answers parameter, service and `/sim/control` requests; true when a new episode starts.
    fn serve_requests(&mut self, logic: &mut SimulatorNode) -> bool {
        self.serve_parameters();
        let reset = self.services.serve(logic);
        let controlled = self.control.serve(logic, &mut self.unreadable);
        if controlled {
            self.services.event(logic, "reset", "/sim/control");
        }
        reset || controlled
    }

    /// Paused: waits, answering requests, until the simulation may step again
    /// (resumed, or asked to step) or a reset starts a new episode.
    fn hold(&mut self, logic: &mut SimulatorNode, exec: &mut Executor) -> Result<Frame, NodeError> {
        loop {
            if self.serve_requests(logic) {
                return Ok(Frame::NewEpisode);
            }
            if self.services.may_step() {
                return Ok(Frame::Resumed);
            }
            match exec.wait(None)? {
                Wake::Stop | Wake::Idle => return Ok(Frame::Stop),
                Wake::Ready | Wake::Deadline => {}
            }
        }
    }

    /// Answers `ros2 param` requests; the timings change at once.
    fn serve_parameters(&mut self) {
        let Some(p) = &mut self.parameters else { return };
        let (params, timing) = (&mut p.params, &mut self.timing);
        p.services.serve(&mut p.table, &mut |changes| {
            retime(params, changes)?;
            *timing = Timing::of(params);
            Ok(())
        });
    }
}

/// The simulator's parameters that take effect while it runs: its timings.
pub const LIVE_PARAMETERS: &[&str] = &["watchdog_s", "resend_s", "lockstep_resend_s"];

/// Applies `changes` to `params`, checked as a parameter file's are.
pub fn retime(params: &mut SimulatorParams, changes: &[oil_ros::parameters::Change]) -> Result<(), String> {
    let mut v = serde_json::to_value(&*params).map_err(|e| e.to_string())?;
    for (name, value) in changes {
        v[name.as_str()] = oil_ros::parameters::json_of_value(value);
    }
    let changed: SimulatorParams = serde_json::from_value(v).map_err(|e| e.to_string())?;
    changed.check().map_err(|e| e.to_string())?;
    *params = changed;
    Ok(())
}

/// The watchdog and the resend periods, as the parameters say now.
struct Timing {
    watchdog: Duration,
    resend: Duration,
    lockstep_resend: Duration,
}

impl Timing {
    fn of(p: &SimulatorParams) -> Timing {
        Timing {
            watchdog: Duration::from_secs_f64(p.watchdog_s),
            resend: Duration::from_secs_f64(p.resend_s),
            lockstep_resend: Duration::from_secs_f64(p.lockstep_resend_s),
        }
    }
}

/// The node's parameter services, its table and the parameters it runs with.
struct Parameters {
    services: ParameterServices,
    table: ParameterTable,
    params: SimulatorParams,
}

/// Runs the simulator over DDS until stopped or `max_steps`; returns its summary.
///
/// With `table` it answers ROS 2's parameter services; [`LIVE_PARAMETERS`] change at once.
pub fn spin(
    mut logic: SimulatorNode,
    params: &SimulatorParams,
    ros: RosArgs,
    table: Option<ParameterTable>,
) -> Result<serde_json::Value, NodeError> {
    params.check()?;
    let mut exec = Executor::new(None)?;
    let mut node = RosNode::new("simulator", ros)?;
    let renderer = |logic: &SimulatorNode| SceneRenderer::for_simulator(logic.sim(), logic.cfg.camera.clone());
    let mut io = Io::connect(&mut node, &mut exec, logic.sim().vehicle(), params.camera.then(|| renderer(&logic)))?;
    io.timing = Timing::of(params);
    if let Some(table) = table {
        let services = ParameterServices::new(&mut node, &mut exec)?;
        io.parameters = Some(Parameters { services, table, params: params.clone() });
    }
    exec.report_health(&mut node, logic.sim().vehicle().as_str())?;
    let published: Vec<String> = [&topics::ODOM, &topics::WAYPOINTS, &topics::CLOCK, &topics::TF, &topics::WAYPOINT_MARKERS]
        .into_iter()
        .chain(params.camera.then_some([&topics::CAMERA_IMAGE, &topics::CAMERA_INFO]).into_iter().flatten())
        .map(|t| node.resolve(t.name))
        .collect();
    io.publish_track(&logic);
    tracing::info!(track = logic.track().name(), mode = params.mode.as_str(), "simulator running");
    let dt = Duration::from_secs_f64(logic.sim().dt() as f64);
    let (mut next_tick, mut shown_track) = (Instant::now(), logic.track().name().to_string());
    while !exec.stopping() && (params.max_steps == 0 || logic.steps() < params.max_steps) {
        if logic.track().name() != shown_track {
            shown_track = logic.track().name().to_string();
            io.publish_track(&logic);
            if let Some((_, _, r)) = &mut io.out.camera {
                *r = renderer(&logic);
            }
        }
        if !io.services.may_step() {
            match io.hold(&mut logic, &mut exec)? {
                Frame::Stop => break,
                _ => {
                    // Time did not pass while paused: the next tick is a frame from now.
                    next_tick = Instant::now();
                    continue;
                }
            }
        }
        let stamp = logic.stamp();
        io.out.publish(logic.sim(), stamp);
        let health = exec.health();
        published.iter().for_each(|t| health.sent(t));
        logic.report(health, params.mode);
        health.problem_total("unreadable_samples", io.unreadable);
        let frame = match params.mode {
            SimMode::Lockstep => io.lockstep(&mut logic, &mut exec, stamp)?,
            SimMode::Realtime => {
                next_tick += dt;
                io.realtime(&mut logic, &mut exec, stamp, next_tick)?
            }
        };
        match frame {
            Frame::Step(cmd) => {
                let laps = logic.laps();
                let step = logic.step(cmd, stamp);
                if step.terminal {
                    io.services.event_at(&logic, stamp, "terminal", &step.reason);
                }
                if logic.laps() > laps {
                    io.services.event(&logic, "lap", &format!("lap {}", logic.laps()));
                }
                if let Err(e) = io.steps.publish(step) {
                    tracing::warn!(error = %e, "could not publish /sim/step");
                }
                io.services.stepped(&logic);
            }
            Frame::NewEpisode | Frame::Resumed => {}
            Frame::Stop => break,
        }
    }
    tracing::info!(steps = logic.steps(), "simulator stopped");
    logic.report(exec.health(), params.mode);
    let summary = logic.summary(node.name(), params.mode);
    exec.finish(&summary);
    Ok(summary)
}

/// `simulator` from its command line: `vehicle` and [`SimulatorParams`] —
/// `mode` (lockstep, realtime), `track` (a committed track's name, default
/// the first test track) or `track_file`, `max_steps` (0 = until
/// SIGINT/SIGTERM), `camera`, `watchdog_s`, `episode_gap_s` — on the
/// committed tracks ([`crate::tracks`]); a reset may name any of them.
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = crate::config::NodeConfig::for_node::<SimulatorParams>(args)?;
    let params: SimulatorParams = config.params("simulator")?;
    let track = crate::tracks::find_track(config.vehicle, params.track.as_deref(), params.track_file.as_deref().map(std::path::Path::new))?;
    let logic = SimulatorNode::new(track, crate::tracks::committed_tracks(config.vehicle)?, config.sim.clone(), params.episode_gap_s)?;
    let table = config.parameter_table("simulator", &params, &|name| LIVE_PARAMETERS.contains(&name))?;
    spin(logic, &params, config.ros_for("simulator")?, Some(table))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::CarCommand;
    use ros2_client::parameters::ParameterValue;

    fn world() -> (World, oil_sim::SimConfig) {
        let track = oil_sim::track::generate::track_set(VehicleKind::Car, oil_sim::track::generate::UNSEEN_SET, 1).unwrap().remove(0);
        let cfg = oil_sim::SimConfig::for_vehicle(VehicleKind::Car);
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
    fn the_static_camera_frame_looks_where_the_renderer_looks() {
        for vehicle in [VehicleKind::Car, VehicleKind::Uav] {
            let (track, cfg) = (
                oil_sim::track::generate::track_set(vehicle, oil_sim::track::generate::UNSEEN_SET, 1).unwrap().remove(0),
                oil_sim::SimConfig::for_vehicle(vehicle),
            );
            let sim = Simulator::new(&track, cfg.clone());
            let st = static_frames(&sim, Time::from_secs_f64(0.0));
            let q = |k: usize| {
                let r = st.transforms[k].transform.rotation;
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z))
            };
            // The optical axis (z of camera_optical_frame) in base_link, against the renderer's forward ray.
            let ours = (q(1) * q(2)) * nalgebra::Vector3::z();
            let fwd = cfg.camera.mount_rotation() * nalgebra::Vector3::<f32>::x();
            assert!((ours - nalgebra::Vector3::new(fwd.x as f64, fwd.y as f64, fwd.z as f64)).norm() < 1e-6, "{vehicle}: {ours} vs {fwd}");
            let t = st.transforms[1].transform.translation;
            assert_eq!([t.x as f32, t.y as f32, t.z as f32], cfg.camera.mount_position);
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

    #[test]
    fn a_step_is_published_with_its_frames_stamp_and_a_crash_resets_the_vehicle() {
        let track = oil_sim::track::generate::track_set(VehicleKind::Car, oil_sim::track::generate::UNSEEN_SET, 1).unwrap().remove(0);
        let cfg = SimConfig::for_vehicle(VehicleKind::Car);
        assert!(SimulatorNode::new(track.clone(), Vec::new(), cfg.clone(), 0.1).is_err(), "a gap a controller would not see");
        let mut node = SimulatorNode::new(track, Vec::new(), cfg, 1.0).unwrap();
        let mut terminal = 0;
        for _ in 0..600 {
            let stamp = node.stamp();
            let step = node.step(Command::Car(CarCommand { throttle: 1.0, steering: 1.0 }), stamp);
            assert_eq!(step.header.stamp, stamp);
            terminal += step.terminal as u64;
        }
        assert!(node.stamp().as_secs_f64() > 9.9, "600 steps at 60 Hz");
        let s = node.summary("simulator", SimMode::Lockstep);
        assert_eq!((s["steps"].as_u64(), s["resets"].as_u64()), (Some(600), Some(terminal)));
        assert!(terminal > 0, "full lock at full throttle leaves the road");
        assert_eq!(node.safe_command(), Command::safe(VehicleKind::Car));
        assert_eq!(node.summary("simulator", SimMode::Realtime)["safe_commands"], 1);
    }

    #[test]
    fn realtime_steps_are_answered_stale_or_safe_and_the_watchdog_stop_is_measured() {
        let track = oil_sim::track::generate::track_set(VehicleKind::Car, oil_sim::track::generate::UNSEEN_SET, 1).unwrap().remove(0);
        let mut node = SimulatorNode::new(track, Vec::new(), SimConfig::for_vehicle(VehicleKind::Car), 1.0).unwrap();
        let drive = Command::Car(CarCommand { throttle: 0.6, steering: 0.0 });
        let watchdog = Duration::from_millis(80);
        let t0 = Instant::now();
        let stamp = |k: u32| Time::from_secs_f64(k as f64 / 60.0);
        // Nobody drives yet: safe, but no stop (nothing was driving).
        assert_eq!(node.realtime_command(stamp(0), t0, watchdog), Command::safe(VehicleKind::Car));
        node.on_command(drive, stamp(1), t0);
        // An older frame's answer arriving late does not replace the newer one.
        node.on_command(Command::safe(VehicleKind::Car), stamp(0), t0);
        assert_eq!(node.realtime_command(stamp(1), t0, watchdog), drive);
        assert_eq!(node.realtime_command(stamp(2), t0 + Duration::from_millis(17), watchdog), drive);
        // 80 ms after the last command's arrival it still drives; after that, the safe command, once counted as a stop.
        assert_eq!(node.realtime_command(stamp(6), t0 + watchdog, watchdog), drive);
        let late = t0 + Duration::from_millis(97);
        assert_eq!(node.realtime_command(stamp(7), late, watchdog), Command::safe(VehicleKind::Car));
        assert_eq!(node.realtime_command(stamp(8), late + watchdog, watchdog), Command::safe(VehicleKind::Car));
        let s = node.summary("simulator", SimMode::Realtime);
        assert_eq!((s["answered"].as_u64(), s["stale_commands"].as_u64(), s["safe_commands"].as_u64()), (Some(1), Some(2), Some(3)));
        assert_eq!(s["watchdog_stops"], 1);
        assert!((s["watchdog_stop_ms"].as_f64().unwrap() - 97.0).abs() < 1e-6, "{s}");
    }

    #[test]
    fn a_running_simulators_timings_change_checked_and_the_rest_only_at_start() {
        let mut p = SimulatorParams::default();
        retime(&mut p, &[("watchdog_s".into(), ParameterValue::Double(0.2))]).unwrap();
        assert_eq!(Timing::of(&p).watchdog, Duration::from_millis(200));
        let err = retime(&mut p, &[("resend_s".into(), ParameterValue::Double(-1.0))]).unwrap_err();
        assert!(err.contains("resend_s"), "{err}");
        assert_eq!(p.resend_s, SimulatorParams::default().resend_s, "refused: unchanged");
        let args: Vec<String> = ["--ros-args", "-p", "mode:=realtime"].iter().map(|a| a.to_string()).collect();
        let config = crate::config::NodeConfig::for_node::<SimulatorParams>(&args).unwrap();
        let params: SimulatorParams = config.params("simulator").unwrap();
        let table = config.parameter_table("simulator", &params, &|n| LIVE_PARAMETERS.contains(&n)).unwrap();
        assert_eq!(table.get("mode"), Some(&ParameterValue::String("realtime".into())));
        assert!(table.check("watchdog_s", &ParameterValue::Double(0.1)).is_ok());
        assert!(table.check("mode", &ParameterValue::String("lockstep".into())).unwrap_err().contains("restart it"));
        assert!(table.get("rate_hz").is_some(), "the simulation's configuration is listed too");
    }

    #[test]
    fn a_reset_places_the_car_where_asked_and_a_bad_one_changes_nothing() {
        let track = oil_sim::track::generate::track_set(VehicleKind::Car, oil_sim::track::generate::UNSEEN_SET, 1).unwrap().remove(0);
        let mut node = SimulatorNode::new(track.clone(), Vec::new(), SimConfig::for_vehicle(VehicleKind::Car), 1.0).unwrap();
        for _ in 0..30 {
            let stamp = node.stamp();
            node.step(Command::Car(CarCommand { throttle: 0.5, steering: 0.0 }), stamp);
        }
        let (state, stamp) = (node.sim().observe(), node.stamp());
        let bad = [
            ResetVehicleRequest { progress_m: f64::NAN, ..ResetVehicleRequest::default() },
            ResetVehicleRequest { track: "nowhere".into(), ..ResetVehicleRequest::default() },
            ResetVehicleRequest { progress_m: 50.0, lateral_m: 40.0, ..ResetVehicleRequest::default() },
        ];
        for (req, needle) in bad.iter().zip(["finite", "no car track `nowhere`", "off the"]) {
            let (r, changed) = node.on_reset(req);
            assert!(!r.success && !changed && r.message.contains(needle), "{r:?}");
            assert_eq!((node.sim().observe(), node.stamp()), (state, stamp), "nothing changed");
        }
        let (r, changed) = node.on_reset(&ResetVehicleRequest { progress_m: 120.0, lateral_m: 1.5, ..ResetVehicleRequest::default() });
        assert!(r.success && changed && (r.progress_m - 120.0).abs() < 1e-3, "{r:?}");
        assert!((node.sim().track_position().lateral - 1.5).abs() < 0.05, "{:?}", node.sim().track_position());
        assert!(node.stamp() > stamp, "a new episode, a later stamp");
        // At a pose: the nearest track point, the pose's heading.
        let Track::Car(car) = &track else { unreachable!() };
        let (p, yaw) = (car.centerline().point_at(300.0), car.centerline().heading_at(300.0) as f64 + 0.2);
        let pose = oil_msgs::geometry_msgs::Pose {
            position: oil_msgs::geometry_msgs::Point { x: p.x as f64, y: p.y as f64, z: 0.0 },
            orientation: oil_msgs::geometry_msgs::Quaternion::from_euler(0.0, 0.0, yaw),
        };
        let (r, _) = node.on_reset(&ResetVehicleRequest { at_pose: true, pose, ..ResetVehicleRequest::default() });
        assert!(r.success && (r.progress_m - 300.0).abs() < 0.5, "{r:?}");
        assert!((node.sim().observe().state.orientation.yaw as f64 - yaw).abs() < 1e-3);
    }

    #[test]
    fn simulator_timings_that_cannot_work_are_refused_by_name() {
        for (p, needle) in [
            (SimulatorParams { watchdog_s: 0.0, ..SimulatorParams::default() }, "watchdog_s:=`0`"),
            (SimulatorParams { watchdog_s: f64::NAN, ..SimulatorParams::default() }, "watchdog_s:=`NaN`"),
            (SimulatorParams { lockstep_resend_s: -1.0, ..SimulatorParams::default() }, "lockstep_resend_s"),
            (SimulatorParams { resend_s: f64::INFINITY, ..SimulatorParams::default() }, "resend_s:=`inf`"),
        ] {
            let err = p.check().unwrap_err().to_string();
            assert!(err.contains(needle), "{err}");
        }
        assert!(SimulatorParams { resend_s: 0.0, ..SimulatorParams::default() }.check().is_ok(), "0 = never");
    }
}
