//! The paper's scoring protocol ("Experimental Setup").
//!
//! Car: one lap; scored by the mean distance to the lane centre and the lap
//! time; invisible checkpoints every 50 m must each be reached within 15 s of
//! the previous one, or the car is reset at the next checkpoint (the time
//! counts). UAV: two laps; scored by the share of gates flown through and the
//! total time; the next gate must be reached within 10 s, or the UAV is reset
//! at it and the gate counts as missed.
//!
//! A vehicle in a terminal state (off the road, crashed) stays where it is
//! until its timeout runs out, then it is reset like any other late vehicle:
//! crashing never saves time. The mean error counts only the steps driven.

use crate::simulator::{Simulator, TerminalReason};
use crate::track::{CarTrack, Gate, Track, UavTrack};
use crate::SimConfig;
use nalgebra::Vector3;
use oil_core::{Command, Observation, Policy};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Protocol constants (paper defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProtocolConfig {
    /// Car: seconds allowed between checkpoints.
    pub car_checkpoint_timeout_s: f64,
    /// UAV: seconds allowed between gates.
    pub uav_gate_timeout_s: f64,
    /// UAV: laps to fly.
    pub uav_laps: usize,
    /// UAV: a crossing of a gate's plane counts (as passed or missed) only within
    /// this many gate sizes of its centre.
    pub gate_capture_sizes: f32,
    /// Keep every n-th step in the recorded trajectory (1 = all).
    pub trajectory_stride: usize,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        ProtocolConfig {
            car_checkpoint_timeout_s: 15.0,
            uav_gate_timeout_s: 10.0,
            uav_laps: 2,
            gate_capture_sizes: 3.0,
            trajectory_stride: 1,
        }
    }
}

/// The score of one run on one track, in the paper's metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TrackScore {
    /// The car's: mean distance to the lane centre and lap time.
    Car {
        /// The track (or `mean` for an average).
        name: String,
        /// Mean distance to the lane centre, metres.
        error_m: f64,
        /// Time for the laps, seconds.
        time_s: f64,
        /// Times the car was put back on the road.
        resets: u32,
    },
    /// The UAV's: gates flown through and time.
    Uav {
        /// The track (or `mean` for an average).
        name: String,
        /// Gates flown through.
        gates_passed: u32,
        /// Gates on the course (times the laps).
        gates_total: u32,
        /// Time for the laps, seconds.
        time_s: f64,
        /// Times the UAV was put back on the course.
        resets: u32,
    },
}

impl TrackScore {
    /// The track's name.
    pub fn name(&self) -> &str {
        match self {
            TrackScore::Car { name, .. } | TrackScore::Uav { name, .. } => name,
        }
    }

    /// Completion time, seconds.
    pub fn time_s(&self) -> f64 {
        match self {
            TrackScore::Car { time_s, .. } | TrackScore::Uav { time_s, .. } => *time_s,
        }
    }

    /// Resets the protocol had to make.
    pub fn resets(&self) -> u32 {
        match self {
            TrackScore::Car { resets, .. } | TrackScore::Uav { resets, .. } => *resets,
        }
    }
}

/// One recorded point of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Simulated time, seconds.
    pub t: f64,
    /// World position (x, y, z), metres.
    pub position: [f32; 3],
    /// Forward speed, m/s.
    pub speed: f32,
    /// The vehicle was put back on the track just before this sample.
    pub reset: bool,
}

/// What became of one gate of a UAV run, in the order the gates were due.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GateOutcome {
    /// The gate's index on the track, from 0.
    pub gate: usize,
    /// The lap, from 0.
    pub lap: usize,
    /// When it was decided (crossed, or given up on and the UAV reset past
    /// it), seconds.
    pub t: f64,
    /// Flown through its opening.
    pub passed: bool,
    /// Where its plane was crossed, from the centre of the opening: metres
    /// along the gate's width (left of the direction of flight positive) and
    /// up. `None`: not crossed, the UAV was late and reset past it (or, in a
    /// recording, crossed the next gate first).
    pub offset_m: Option<[f32; 2]>,
    /// How far the UAV's body (its radius counted) passed inside the
    /// opening's nearest edge, metres ([`crate::track::Gate::clearance`]);
    /// negative: through the frame or outside it. `None` with `offset_m`.
    pub clearance_m: Option<f32>,
    /// Speed when it was decided, m/s.
    pub speed: f32,
}

impl GateOutcome {
    /// The `due`-th gate of the run (every lap's gates counted from 0, `n`
    /// gates a lap), whose plane a UAV of `radius` metres crossed at `x`.
    pub fn crossed(gate: &Gate, due: usize, n: usize, t: f64, x: &Vector3<f32>, radius: f32, speed: f32) -> GateOutcome {
        let clearance = gate.clearance(x, radius);
        GateOutcome {
            gate: due % n,
            lap: due / n,
            t,
            passed: clearance >= 0.0,
            offset_m: Some(gate.offset_of(x)),
            clearance_m: Some(clearance),
            speed,
        }
    }

    /// The `due`-th gate of the run, missed without its plane being crossed.
    pub fn not_crossed(due: usize, n: usize, t: f64, speed: f32) -> GateOutcome {
        GateOutcome { gate: due % n, lap: due / n, t, passed: false, offset_m: None, clearance_m: None, speed }
    }
}

/// A full protocol run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// The run's score in the paper's metrics.
    pub score: TrackScore,
    /// Where the vehicle went, for plots.
    pub trajectory: Vec<TrajectorySample>,
    /// Control steps executed (frozen time excluded).
    pub steps: u64,
    /// Commands that were NaN or for the wrong vehicle and were replaced by the safe command.
    pub rejected_commands: u64,
    /// When and why the vehicle reached a terminal state (each then waited for its reset).
    pub terminals: Vec<(f64, TerminalReason)>,
    /// UAV: every gate of every lap, passed or missed and where (empty for the car).
    #[serde(default)]
    pub gates: Vec<GateOutcome>,
}

/// Runs the protocol for `policy` on `track` with ground-truth waypoints.
pub fn evaluate(track: &Track, sim_cfg: &SimConfig, protocol: &ProtocolConfig, policy: &mut dyn Policy) -> EpisodeResult {
    evaluate_with(track, sim_cfg, protocol, policy, &mut Simulator::observe)
}

/// Runs the protocol with observations from `observe` (e.g. waypoints predicted
/// by a perception network from the rendered image instead of ground truth).
pub fn evaluate_with(
    track: &Track,
    sim_cfg: &SimConfig,
    protocol: &ProtocolConfig,
    policy: &mut dyn Policy,
    observe: &mut dyn FnMut(&Simulator) -> Observation,
) -> EpisodeResult {
    evaluate_logged(track, sim_cfg, protocol, policy, observe, &mut |_, _, _| {})
}

/// [`evaluate_with`], calling `log` at every control step with the
/// simulator before the step, what the policy observed and what it commanded
/// (a flight recorder: see `oil eval --trace`).
pub fn evaluate_logged(
    track: &Track,
    sim_cfg: &SimConfig,
    protocol: &ProtocolConfig,
    policy: &mut dyn Policy,
    observe: &mut dyn FnMut(&Simulator) -> Observation,
    log: &mut dyn FnMut(&Simulator, &Observation, &Command),
) -> EpisodeResult {
    let rec = Recorder { protocol, trajectory: Vec::new(), steps: 0, rejected: 0, pending_reset: false, terminals: Vec::new(), log };
    match track {
        Track::Car(t) => run_car(Arc::new(t.clone()), sim_cfg, rec, policy, observe),
        Track::Uav(t) => run_uav(Arc::new(t.clone()), sim_cfg, rec, policy, observe),
    }
}

struct Recorder<'a> {
    log: &'a mut dyn FnMut(&Simulator, &Observation, &Command),
    protocol: &'a ProtocolConfig,
    trajectory: Vec<TrajectorySample>,
    steps: u64,
    rejected: u64,
    pending_reset: bool,
    terminals: Vec<(f64, TerminalReason)>,
}

impl Recorder<'_> {
    fn drive(
        &mut self,
        sim: &mut Simulator,
        policy: &mut dyn Policy,
        observe: &mut dyn FnMut(&Simulator) -> Observation,
    ) -> crate::StepInfo {
        let obs = observe(sim);
        let cmd = policy.act(&obs, sim.dt());
        (self.log)(sim, &obs, &cmd);
        let info = sim.step(cmd);
        if info.rejected.is_some() {
            self.rejected += 1;
        }
        if let Some(reason) = info.reason {
            self.terminals.push((sim.time(), reason));
        }
        if self.steps.is_multiple_of(self.protocol.trajectory_stride.max(1) as u64) || self.pending_reset {
            self.trajectory.push(TrajectorySample {
                t: sim.time(),
                position: sim.position(),
                speed: sim.speed(),
                reset: self.pending_reset,
            });
            self.pending_reset = false;
        }
        self.steps += 1;
        info
    }
}

fn run_car(
    track: Arc<CarTrack>,
    sim_cfg: &SimConfig,
    mut rec: Recorder,
    policy: &mut dyn Policy,
    observe: &mut dyn FnMut(&Simulator) -> Observation,
) -> EpisodeResult {
    let checkpoints = track.checkpoints();
    let mut sim = Simulator::new_car(track.clone(), Arc::new(sim_cfg.clone()));
    policy.reset();
    let protocol = rec.protocol;
    let timeout = protocol.car_checkpoint_timeout_s;
    let (mut next, mut last_cp_time, mut resets) = (0usize, 0.0f64, 0u32);
    let (mut err_sum, mut err_n) = (0.0f64, 0u64);
    while next < checkpoints.len() {
        if sim.is_terminal() {
            sim.wait((last_cp_time + timeout - sim.time()).max(0.0));
        } else {
            let info = rec.drive(&mut sim, policy, observe);
            if !info.terminal {
                err_sum += info.error_m as f64;
                err_n += 1;
            }
            let progress = sim.track_position().progress as f32;
            while next < checkpoints.len() && progress >= checkpoints[next] {
                next += 1;
                last_cp_time = sim.time();
            }
        }
        if next < checkpoints.len() && sim.time() - last_cp_time >= timeout - 1e-9 {
            sim.place_at(checkpoints[next] as f64);
            next += 1;
            last_cp_time = sim.time();
            resets += 1;
            rec.pending_reset = true;
            policy.reset();
        }
    }
    let score = TrackScore::Car {
        name: track.name.clone(),
        error_m: if err_n > 0 { err_sum / err_n as f64 } else { 0.0 },
        time_s: sim.time(),
        resets,
    };
    EpisodeResult {
        score,
        trajectory: rec.trajectory,
        steps: rec.steps,
        rejected_commands: rec.rejected,
        terminals: rec.terminals,
        gates: Vec::new(),
    }
}

fn run_uav(
    track: Arc<UavTrack>,
    sim_cfg: &SimConfig,
    mut rec: Recorder,
    policy: &mut dyn Policy,
    observe: &mut dyn FnMut(&Simulator) -> Observation,
) -> EpisodeResult {
    let protocol = rec.protocol;
    let n = track.gates.len();
    let total = n * protocol.uav_laps.max(1);
    let lap = track.length() as f64;
    let mut sim = Simulator::new_uav(track.clone(), Arc::new(sim_cfg.clone()));
    policy.reset();
    let timeout = protocol.uav_gate_timeout_s;
    let radius = sim_cfg.uav.radius_m;
    let (mut target, mut passed, mut resets, mut last_time) = (0usize, 0u32, 0u32, 0.0f64);
    let mut gates = Vec::with_capacity(total);
    while target < total {
        if sim.is_terminal() {
            sim.wait((last_time + timeout - sim.time()).max(0.0));
        } else {
            let before = Vector3::from(sim.position());
            rec.drive(&mut sim, policy, observe);
            let after = Vector3::from(sim.position());
            let gate = &track.gates[target % n];
            if let Some(x) = gate.crossing(&before, &after, protocol.gate_capture_sizes) {
                let outcome = GateOutcome::crossed(gate, target, n, sim.time(), &x, radius, sim.speed());
                passed += outcome.passed as u32;
                gates.push(outcome);
                target += 1;
                last_time = sim.time();
            }
        }
        if target < total && sim.time() - last_time >= timeout - 1e-9 {
            // Reset just past the gate that was not reached; it counts as missed.
            gates.push(GateOutcome::not_crossed(target, n, sim.time(), sim.speed()));
            let s = track.gate_arc_lengths()[target % n] as f64 + 1.0;
            sim.place_at((target / n) as f64 * lap + s);
            target += 1;
            last_time = sim.time();
            resets += 1;
            rec.pending_reset = true;
            policy.reset();
        }
    }
    let score = TrackScore::Uav { name: track.name.clone(), gates_passed: passed, gates_total: total as u32, time_s: sim.time(), resets };
    EpisodeResult { score, trajectory: rec.trajectory, steps: rec.steps, rejected_commands: rec.rejected, terminals: rec.terminals, gates }
}

/// The paper's claim between two track averages: `a` beats `b` on both
/// metrics at once — car: lower centre error and lower lap time; UAV: at
/// least as many gates and a lower time.
pub fn beats(a: &TrackScore, b: &TrackScore) -> bool {
    match (a, b) {
        (TrackScore::Car { error_m: e1, time_s: t1, .. }, TrackScore::Car { error_m: e2, time_s: t2, .. }) => e1 < e2 && t1 < t2,
        (TrackScore::Uav { gates_passed: g1, time_s: t1, .. }, TrackScore::Uav { gates_passed: g2, time_s: t2, .. }) => g1 >= g2 && t1 < t2,
        _ => false,
    }
}

/// The per-track scores' average, in the same metrics (gates summed).
pub fn mean_score(scores: &[TrackScore]) -> Option<TrackScore> {
    let n = scores.len() as f64;
    match scores.first()? {
        TrackScore::Car { .. } => {
            let (mut e, mut t, mut r) = (0.0, 0.0, 0);
            for s in scores {
                if let TrackScore::Car { error_m, time_s, resets, .. } = s {
                    e += error_m;
                    t += time_s;
                    r += resets;
                }
            }
            Some(TrackScore::Car { name: "mean".into(), error_m: e / n, time_s: t / n, resets: r })
        }
        TrackScore::Uav { .. } => {
            let (mut p, mut g, mut t, mut r) = (0, 0, 0.0, 0);
            for s in scores {
                if let TrackScore::Uav { gates_passed, gates_total, time_s, resets, .. } = s {
                    p += gates_passed;
                    g += gates_total;
                    t += time_s;
                    r += resets;
                }
            }
            Some(TrackScore::Uav { name: "mean".into(), gates_passed: p, gates_total: g, time_s: t / n, resets: r })
        }
    }
}
