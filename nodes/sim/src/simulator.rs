//! The simulator of one vehicle on one track: steps the dynamics under a
//! command, tracks where the vehicle is along the track, reports terminal
//! states (off the road, crashed, lost) and builds the policy's observation.
//!
//! Each simulator is an immutable context (track, configuration; shared) plus
//! a [`SimState`] that is the complete dynamic state: `state()` and `restore()`
//! (or `Clone` of the whole simulator) are OIL's snapshot and restore, and a
//! restored run replays bit for bit.

use crate::car::{CarBody, CarPose};
use crate::config::SimConfig;
use crate::geometry::ClosedPath;
use crate::track::{CarTrack, Gate, Track, UavTrack};
use crate::uav::{UavBody, UavPose};
use crate::waypoints::waypoints_along;
use nalgebra::Vector3;
use oil_core::{CarCommand, Command, CommandError, Observation, Orientation, UavCommand, VehicleKind, VehicleState};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How far past a gate's arc length (metres) the UAV may be and still be
/// on its way through it: the gate's plane and the arc-length projection of
/// a point beside the racing line need not agree exactly.
const GATE_ARC_SLACK_M: f32 = 2.0;

/// The gate the UAV at arc length `s` flies towards next.
fn upcoming_gate(track: &UavTrack, s: f32) -> Option<usize> {
    let lap = track.length();
    track
        .gate_arc_lengths()
        .iter()
        .enumerate()
        .map(|(i, g)| (i, (g - s + GATE_ARC_SLACK_M).rem_euclid(lap)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// The step from `a` to `b` as an attempt at `gate`, by the protocol's rule:
/// `None` when it does not cross the gate's plane in the direction of flight
/// within the protocol's capture distance of the gate, else whether it
/// crossed through the opening (at least `radius` of clearance to the frame).
fn gate_attempt(gate: &Gate, a: &Vector3<f32>, b: &Vector3<f32>, radius: f32) -> Option<bool> {
    let capture = crate::protocol::ProtocolConfig::default().gate_capture_sizes;
    gate.crossing(a, b, capture).map(|x| gate.clearance(&x, radius) >= 0.0)
}

/// Segments searched on either side of the previous projection.
const TRACK_WINDOW: usize = 40;

/// Why a vehicle reached a terminal state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TerminalReason {
    /// The car's centre left the road.
    OffRoad,
    /// The UAV touched the ground, a gate or a pole.
    Collision,
    /// The UAV strayed too far from the racing line.
    Lost,
    /// The UAV flew above the ceiling.
    Ceiling,
    /// The UAV crossed its next gate's plane outside the opening (a terminal
    /// state only where [`Simulator::end_at_missed_gates`] asked for it: in
    /// training rollouts; the protocol counts such a gate as missed and flies on).
    MissedGate,
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// The vehicle is in a terminal state (paper: S_end) after this step.
    pub terminal: bool,
    /// Why, when it is.
    pub reason: Option<TerminalReason>,
    /// Distance to the lane centre / racing line after the step, metres.
    pub error_m: f32,
    /// Arc length gained along the track in this step (negative when going backwards), metres.
    pub progress_m: f32,
    /// Speed along the track direction after the step, m/s.
    pub forward_speed: f32,
    /// Set when the command was unusable and the safe command ran instead.
    pub rejected: Option<CommandError>,
}

/// Where the vehicle is along its track.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackPosition {
    /// Arc length of the nearest track point, [0, lap length).
    pub s: f32,
    /// Segment of the nearest point (a hint for the next projection).
    pub segment: usize,
    /// Signed horizontal offset, positive left of the track direction.
    pub lateral: f32,
    /// Height above the racing line (UAV), metres.
    pub vertical: f32,
    /// Arc length travelled since the start, across laps.
    pub progress: f64,
}

/// Complete dynamic state of a car simulation.
#[derive(Clone, Serialize, Deserialize)]
pub struct CarState {
    body: CarBody,
    pos: TrackPosition,
    time: f64,
    steps: u64,
    terminal: Option<TerminalReason>,
}

/// Complete dynamic state of a UAV simulation.
#[derive(Clone, Serialize, Deserialize)]
pub struct UavState {
    body: UavBody,
    pos: TrackPosition,
    time: f64,
    steps: u64,
    terminal: Option<TerminalReason>,
    /// A gate flown past outside its opening is terminal (training only).
    #[serde(default)]
    missed_gate_terminal: bool,
    /// With `missed_gate_terminal`: the last gate flown through (or, after a
    /// placement, the one behind the vehicle).
    #[serde(default)]
    gate_cleared: Option<usize>,
}

/// A snapshot of either simulator.
#[derive(Clone, Serialize, Deserialize)]
pub enum SimState {
    /// A car's state.
    Car(Box<CarState>),
    /// A UAV's state.
    Uav(Box<UavState>),
}

/// A car or UAV simulation.
#[derive(Clone)]
pub enum Simulator {
    /// A car on a road course.
    Car {
        /// The course.
        track: Arc<CarTrack>,
        /// The configuration.
        cfg: Arc<SimConfig>,
        /// The state, which snapshots copy.
        state: Box<CarState>,
    },
    /// A UAV on a gate course.
    Uav {
        /// The course.
        track: Arc<UavTrack>,
        /// The configuration.
        cfg: Arc<SimConfig>,
        /// The state, which snapshots copy.
        state: Box<UavState>,
    },
}

/// A snapshot that does not fit the simulator it is restored into.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot restore a {found} snapshot into a {expected} simulator")]
pub struct RestoreError {
    /// The simulator's vehicle.
    pub expected: VehicleKind,
    /// The snapshot's vehicle.
    pub found: VehicleKind,
}

fn project(path: &ClosedPath, p: &Vector3<f32>, prev: Option<&TrackPosition>) -> TrackPosition {
    let pr = path.project(p, prev.map(|t| (t.segment, TRACK_WINDOW)));
    let progress = match prev {
        Some(t) => {
            let l = path.length();
            let mut ds = pr.s - t.s;
            if ds > l * 0.5 {
                ds -= l;
            } else if ds < -l * 0.5 {
                ds += l;
            }
            t.progress + ds as f64
        }
        None => 0.0,
    };
    TrackPosition { s: pr.s, segment: pr.segment, lateral: pr.lateral, vertical: pr.vertical, progress }
}

impl Simulator {
    /// A simulation of `track` with the vehicle at the start line.
    pub fn new(track: &Track, cfg: SimConfig) -> Simulator {
        let cfg = Arc::new(cfg);
        match track {
            Track::Car(t) => Simulator::new_car(Arc::new(t.clone()), cfg),
            Track::Uav(t) => Simulator::new_uav(Arc::new(t.clone()), cfg),
        }
    }

    /// A car simulation at the start line of `track`, at rest.
    pub fn new_car(track: Arc<CarTrack>, cfg: Arc<SimConfig>) -> Simulator {
        let body = CarBody::new(cfg.car.clone(), CarPose::default(), cfg.dt());
        let state = Box::new(CarState { body, pos: TrackPosition::default(), time: 0.0, steps: 0, terminal: None });
        let mut sim = Simulator::Car { track, cfg, state };
        sim.place_at(0.0);
        sim.reset_clock();
        sim
    }

    /// A UAV simulation hovering on the racing line a few metres before the first gate.
    pub fn new_uav(track: Arc<UavTrack>, cfg: Arc<SimConfig>) -> Simulator {
        let body = UavBody::new(cfg.uav.clone(), &track, UavPose::default(), cfg.dt());
        let state = Box::new(UavState {
            body,
            pos: TrackPosition::default(),
            time: 0.0,
            steps: 0,
            terminal: None,
            missed_gate_terminal: false,
            gate_cleared: None,
        });
        let start = track.gate_arc_lengths().first().copied().unwrap_or(0.0) - 6.0;
        let mut sim = Simulator::Uav { track, cfg, state };
        sim.place_at(start as f64);
        sim.reset_clock();
        sim
    }

    /// Which vehicle this simulates.
    pub fn vehicle(&self) -> VehicleKind {
        match self {
            Simulator::Car { .. } => VehicleKind::Car,
            Simulator::Uav { .. } => VehicleKind::Uav,
        }
    }

    /// The name of the track driven.
    pub fn track_name(&self) -> &str {
        match self {
            Simulator::Car { track, .. } => &track.name,
            Simulator::Uav { track, .. } => &track.name,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &SimConfig {
        match self {
            Simulator::Car { cfg, .. } | Simulator::Uav { cfg, .. } => cfg,
        }
    }

    /// The track's centre line (car) or racing line (UAV).
    pub fn path(&self) -> &ClosedPath {
        match self {
            Simulator::Car { track, .. } => track.centerline(),
            Simulator::Uav { track, .. } => track.racing_line(),
        }
    }

    /// Lap length, metres.
    pub fn lap_length(&self) -> f32 {
        self.path().length()
    }

    /// Seconds per step.
    pub fn dt(&self) -> f32 {
        self.config().dt()
    }

    /// Simulated time since the start, seconds.
    pub fn time(&self) -> f64 {
        match self {
            Simulator::Car { state, .. } => state.time,
            Simulator::Uav { state, .. } => state.time,
        }
    }

    /// Steps taken since the start.
    pub fn steps(&self) -> u64 {
        match self {
            Simulator::Car { state, .. } => state.steps,
            Simulator::Uav { state, .. } => state.steps,
        }
    }

    /// Adds `seconds` of simulated time without moving (a crashed vehicle waiting for its reset).
    pub fn wait(&mut self, seconds: f64) {
        match self {
            Simulator::Car { state, .. } => state.time += seconds,
            Simulator::Uav { state, .. } => state.time += seconds,
        }
    }

    /// True once the vehicle has left the road, crashed or got lost.
    pub fn is_terminal(&self) -> bool {
        self.terminal_reason().is_some()
    }

    /// Why the vehicle is in a terminal state, if it is.
    pub fn terminal_reason(&self) -> Option<TerminalReason> {
        match self {
            Simulator::Car { state, .. } => state.terminal,
            Simulator::Uav { state, .. } => state.terminal,
        }
    }

    /// Where the vehicle is along the track.
    pub fn track_position(&self) -> TrackPosition {
        match self {
            Simulator::Car { state, .. } => state.pos,
            Simulator::Uav { state, .. } => state.pos,
        }
    }

    /// World position of the vehicle, metres.
    pub fn position(&self) -> [f32; 3] {
        match self {
            Simulator::Car { state, .. } => {
                let p = state.body.pose();
                [p.x, p.y, 0.0]
            }
            Simulator::Uav { state, .. } => state.body.pose().position,
        }
    }

    /// The car's pose, if this is a car.
    pub fn car_pose(&self) -> Option<CarPose> {
        match self {
            Simulator::Car { state, .. } => Some(state.body.pose()),
            Simulator::Uav { .. } => None,
        }
    }

    /// The UAV's pose, if this is a UAV.
    pub fn uav_pose(&self) -> Option<UavPose> {
        match self {
            Simulator::Uav { state, .. } => Some(state.body.pose()),
            Simulator::Car { .. } => None,
        }
    }

    /// The world velocity, m/s.
    pub fn velocity(&self) -> [f32; 3] {
        match self {
            Simulator::Car { state, .. } => {
                let (vx, vy) = state.body.body_velocity();
                let yaw = state.body.pose().yaw;
                let (s, c) = yaw.sin_cos();
                [c * vx - s * vy, s * vx + c * vy, 0.0]
            }
            Simulator::Uav { state, .. } => state.body.velocity(),
        }
    }

    /// Speed, m/s.
    pub fn speed(&self) -> f32 {
        let v = self.velocity();
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }

    /// Zeroes the clock, the step count and the distance travelled.
    fn reset_clock(&mut self) {
        match self {
            Simulator::Car { state, .. } => (state.time, state.steps, state.pos.progress) = (0.0, 0, 0.0),
            Simulator::Uav { state, .. } => (state.time, state.steps, state.pos.progress) = (0.0, 0, 0.0),
        }
    }

    /// Places the vehicle on the track at distance `progress` from the start
    /// (wrapped to a lap), on the centre, pointing along the track, at rest (the
    /// car) or hovering level (the UAV), and clears a terminal state.
    pub fn place_at(&mut self, progress: f64) {
        self.place(progress, 0.0, 0.0);
    }

    /// Like [`Simulator::place_at`], `lateral` metres to the left of the centre
    /// and turned `heading_offset` radians (left positive) from the track direction.
    pub fn place(&mut self, progress: f64, lateral: f32, heading_offset: f32) {
        self.place_with_attitude(progress, lateral, 0.0, heading_offset, 0.0, 0.0);
    }

    /// Like [`Simulator::place`], and for the UAV also `vertical` metres above
    /// the racing line and tilted by `roll` and `pitch` radians (a car stays on
    /// the ground and level).
    pub fn place_with_attitude(&mut self, progress: f64, lateral: f32, vertical: f32, heading_offset: f32, roll: f32, pitch: f32) {
        let s = self.path().wrap(progress as f32);
        match self {
            Simulator::Car { track, state, .. } => {
                let cl = track.centerline();
                let t = cl.tangent_at(s);
                let p = cl.point_at(s) + Vector3::new(-t.y, t.x, 0.0) * lateral;
                state.body.teleport(CarPose { x: p.x, y: p.y, yaw: cl.heading_at(s) + heading_offset }, 0.0);
                state.pos = project(cl, &p, None);
                state.pos.progress = progress;
                state.terminal = None;
            }
            Simulator::Uav { track, state, .. } => {
                let line = track.racing_line();
                let t = line.tangent_at(s);
                let p = line.point_at(s) + Vector3::new(-t.y, t.x, 0.0).normalize() * lateral + Vector3::new(0.0, 0.0, vertical);
                let orientation = Orientation { roll, pitch, yaw: line.heading_at(s) + heading_offset };
                state.body.teleport(UavPose { position: [p.x, p.y, p.z], orientation });
                state.pos = project(line, &p, None);
                state.pos.progress = progress;
                state.terminal = None;
                // The gates behind a placed vehicle count as flown.
                state.gate_cleared = upcoming_gate(track, state.pos.s).map(|g| (g + track.gates.len() - 1) % track.gates.len());
            }
        }
    }

    /// UAV: from now on, crossing the next gate's plane outside its opening
    /// is a terminal state ([`TerminalReason::MissedGate`]) — the paper's
    /// S_end, "leaves the course", as OIL's training rollouts see it. Off by
    /// default: the protocol counts a missed gate and flies on. Copies of
    /// this simulator keep the setting. No effect on a car.
    pub fn end_at_missed_gates(&mut self, on: bool) {
        if let Simulator::Uav { state, .. } = self {
            state.missed_gate_terminal = on;
        }
    }

    /// Advances one step. An unusable command (NaN, wrong vehicle) is replaced by
    /// the safe command and reported in [`StepInfo::rejected`]. Stepping a
    /// vehicle in a terminal state only advances time.
    pub fn step(&mut self, cmd: Command) -> StepInfo {
        let (cmd, rejected) = cmd.sanitized(self.vehicle());
        let dt = self.dt() as f64;
        match self {
            Simulator::Car { track, state, .. } => {
                if state.terminal.is_none() {
                    if let Command::Car(c) = cmd {
                        state.body.step(c);
                    }
                }
                state.time += dt;
                state.steps += 1;
                let pose = state.body.pose();
                let before = state.pos.progress;
                state.pos = project(track.centerline(), &Vector3::new(pose.x, pose.y, 0.0), Some(&state.pos));
                if state.terminal.is_none() && state.pos.lateral.abs() > track.width_m * 0.5 {
                    state.terminal = Some(TerminalReason::OffRoad);
                }
                let (vx, _) = state.body.body_velocity();
                StepInfo {
                    terminal: state.terminal.is_some(),
                    reason: state.terminal,
                    error_m: state.pos.lateral.abs(),
                    progress_m: (state.pos.progress - before) as f32,
                    forward_speed: vx,
                    rejected,
                }
            }
            Simulator::Uav { track, cfg, state } => {
                let from = Vector3::from(state.body.pose().position);
                if state.terminal.is_none() {
                    if let Command::Uav(c) = cmd {
                        state.body.step(c);
                    }
                }
                state.time += dt;
                state.steps += 1;
                let p = Vector3::from(state.body.pose().position);
                let before = state.pos.progress;
                let line = track.racing_line();
                let upcoming = if state.missed_gate_terminal { upcoming_gate(track, state.pos.s) } else { None };
                state.pos = project(line, &p, Some(&state.pos));
                if state.terminal.is_none() {
                    let missed = upcoming.is_some_and(|g| {
                        match gate_attempt(&track.gates[g], &from, &p, cfg.uav.radius_m) {
                            Some(true) => state.gate_cleared = Some(g),
                            Some(false) => return true,
                            None => {}
                        }
                        // Past the gate along the line without flying through it (around it, wide).
                        let next = upcoming_gate(track, state.pos.s);
                        next == Some((g + 1) % track.gates.len()) && state.gate_cleared != Some(g)
                    });
                    state.terminal = if state.body.crashed() {
                        Some(TerminalReason::Collision)
                    } else if state.pos.lateral.abs() > cfg.uav_max_deviation_m {
                        Some(TerminalReason::Lost)
                    } else if p.z > cfg.uav_ceiling_m {
                        Some(TerminalReason::Ceiling)
                    } else if missed {
                        Some(TerminalReason::MissedGate)
                    } else {
                        None
                    };
                }
                let v = Vector3::from(state.body.velocity());
                StepInfo {
                    terminal: state.terminal.is_some(),
                    reason: state.terminal,
                    error_m: (state.pos.lateral.powi(2) + state.pos.vertical.powi(2)).sqrt(),
                    progress_m: (state.pos.progress - before) as f32,
                    forward_speed: v.dot(&line.tangent_at(state.pos.s)),
                    rejected,
                }
            }
        }
    }

    /// The policy's observation: ground-truth waypoints and the vehicle state.
    pub fn observe(&self) -> Observation {
        match self {
            Simulator::Car { track, cfg, state } => {
                let pose = state.body.pose();
                let (vx, vy) = state.body.body_velocity();
                let origin = Vector3::new(pose.x, pose.y, 0.0);
                Observation {
                    waypoints: waypoints_along(track.centerline(), state.pos.s, &origin, pose.yaw, &cfg.waypoints),
                    state: VehicleState {
                        speed: vx,
                        velocity: [vx, vy, 0.0],
                        orientation: Orientation { roll: 0.0, pitch: 0.0, yaw: pose.yaw },
                        angular_rate: [0.0, 0.0, state.body.yaw_rate()],
                        altitude: 0.0,
                    },
                }
            }
            Simulator::Uav { track, cfg, state } => {
                let pose = state.body.pose();
                let w = state.body.velocity();
                let (sy, cy) = pose.orientation.yaw.sin_cos();
                let v = [cy * w[0] + sy * w[1], -sy * w[0] + cy * w[1], w[2]];
                let origin = Vector3::from(pose.position);
                Observation {
                    waypoints: waypoints_along(track.racing_line(), state.pos.s, &origin, pose.orientation.yaw, &cfg.waypoints),
                    state: VehicleState {
                        speed: v[0],
                        velocity: v,
                        orientation: pose.orientation,
                        angular_rate: state.body.body_rates(),
                        altitude: pose.position[2],
                    },
                }
            }
        }
    }

    /// The command that holds the vehicle safe: brake (car), level hover (UAV).
    pub fn safe_command(&self) -> Command {
        match self {
            Simulator::Car { .. } => Command::Car(CarCommand::SAFE),
            Simulator::Uav { cfg, .. } => Command::Uav(UavCommand { throttle: cfg.uav.hover_throttle(), ..UavCommand::LEVEL }),
        }
    }

    /// A copy of the complete dynamic state.
    pub fn state(&self) -> SimState {
        match self {
            Simulator::Car { state, .. } => SimState::Car(state.clone()),
            Simulator::Uav { state, .. } => SimState::Uav(state.clone()),
        }
    }

    /// Returns to a state taken with [`Simulator::state`].
    pub fn restore(&mut self, snapshot: SimState) -> Result<(), RestoreError> {
        match (self, snapshot) {
            (Simulator::Car { state, .. }, SimState::Car(s)) => *state = s,
            (Simulator::Uav { state, .. }, SimState::Uav(s)) => *state = s,
            (me, s) => {
                let found = match s {
                    SimState::Car(_) => VehicleKind::Car,
                    SimState::Uav(_) => VehicleKind::Uav,
                };
                return Err(RestoreError { expected: me.vehicle(), found });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::generate;

    fn car_sim() -> Simulator {
        Simulator::new(&Track::Car(generate::car_track("c", 3).unwrap()), SimConfig::for_vehicle(VehicleKind::Car))
    }

    #[test]
    fn car_starts_on_the_centre_and_progresses() {
        let mut sim = car_sim();
        let o = sim.observe();
        assert!(o.waypoints.0[0].x > 4.0 && o.waypoints.0[0].y.abs() < 0.5, "{:?}", o.waypoints);
        let mut total = 0.0;
        for _ in 0..240 {
            total += sim.step(Command::Car(CarCommand { throttle: 1.0, steering: 0.0 })).progress_m;
        }
        assert!(total > 10.0, "{total}");
        assert!((sim.track_position().progress as f32 - total).abs() < 1e-2, "{total} {:?}", sim.track_position());
    }

    #[test]
    fn leaving_the_road_is_terminal_and_freezes() {
        let mut sim = car_sim();
        let mut terminal = false;
        for _ in 0..1200 {
            terminal |= sim.step(Command::Car(CarCommand { throttle: 1.0, steering: 1.0 })).terminal;
            if terminal {
                break;
            }
        }
        assert!(terminal && sim.is_terminal());
        let p = sim.position();
        sim.step(Command::Car(CarCommand { throttle: 1.0, steering: 0.0 }));
        assert_eq!(p, sim.position());
        sim.place_at(100.0);
        assert_eq!(sim.track_position().progress, 100.0);
        assert!(!sim.is_terminal());
    }

    #[test]
    fn nan_command_is_replaced_and_reported() {
        let mut sim = car_sim();
        let info = sim.step(Command::Car(CarCommand { throttle: f32::NAN, steering: 0.0 }));
        assert!(info.rejected.is_some());
    }

    #[test]
    fn restore_rejects_other_vehicle() {
        let mut car = car_sim();
        let uav = Simulator::new(&Track::Uav(generate::uav_track("u", 3).unwrap()), SimConfig::for_vehicle(VehicleKind::Uav));
        assert!(car.restore(uav.state()).is_err());
    }

    /// Flies straight ahead from `vertical` metres above the racing line, 4 m
    /// before the first gate, until a terminal state or 300 steps; returns the
    /// terminal reason and whether the UAV ended past the gate's plane.
    fn fly_at_gate(vertical: f32, missed_gates_end: bool) -> (Option<TerminalReason>, bool) {
        let track = generate::uav_track("u", 3).unwrap();
        let gate = track.gates[0];
        let s0 = track.gate_arc_lengths()[0] as f64 - 4.0;
        let mut sim = Simulator::new(&Track::Uav(track), SimConfig::for_vehicle(VehicleKind::Uav));
        sim.end_at_missed_gates(missed_gates_end);
        sim.place_with_attitude(s0, 0.0, vertical, 0.0, 0.0, 0.0);
        let hover = SimConfig::for_vehicle(VehicleKind::Uav).uav.hover_throttle();
        for _ in 0..300 {
            let info = sim.step(Command::Uav(UavCommand { throttle: hover * 1.08, elevator: 0.25, ..UavCommand::default() }));
            if info.terminal {
                break;
            }
        }
        let past = (Vector3::from(sim.position()) - gate.center()).dot(&gate.normal()) > 0.0;
        (sim.terminal_reason(), past)
    }

    #[test]
    fn a_gate_flown_over_is_terminal_only_when_asked() {
        let track = generate::uav_track("u", 3).unwrap();
        let over = track.gates[0].height_m * 0.5 + 1.2;
        assert_eq!(fly_at_gate(over, true).0, Some(TerminalReason::MissedGate));
        let (why, past) = fly_at_gate(over, false);
        assert!(past && why != Some(TerminalReason::MissedGate), "{why:?} past {past}: the protocol's simulator flies on");
        // A gate flown through is not terminal: oil-train's tests/claim.rs flies
        // teacher1 two laps of two tracks with missed gates terminal.
    }
}
