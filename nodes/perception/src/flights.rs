//! Views from flights: the frames a vehicle sees while a driver runs the
//! scoring protocol on a track, labelled with the simulator's ground-truth
//! waypoints. Poses sampled along the track ([`crate::dataset`]) cover it
//! evenly; these cover the states a driver actually reaches — its speed, its
//! attitude, the drift it recovers from — and, with a perception network in
//! the loop, the states that network's own errors lead to (DAgger's idea,
//! applied to perception: the data follows the deployed policy).
//!
//! [`fly`] is also how a policy is evaluated from perception: the protocol
//! with the waypoints the network predicts from each rendered frame;
//! [`fly_traced`] records that frame by frame beside the truth.

use crate::architecture::InputSize;
use crate::dataset::{camera_for, Sample};
use crate::runtime::PerceptionModel;
use oil_core::{Command, Observation, Policy, VehicleState, Waypoints};
use oil_sim::protocol::{evaluate_logged, EpisodeResult, ProtocolConfig};
use oil_sim::render::SceneRenderer;
use oil_sim::{SimConfig, Simulator, Track};

/// Which frames of a flight to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepViews {
    /// Rendered at this size.
    pub input: InputSize,
    /// Every this many control steps (the first step included); 0 is read as 1.
    pub every: usize,
    /// Only while the first ground-truth waypoint lies within this many
    /// degrees of straight ahead: a vehicle spun round or sliding sideways
    /// (a crash on its way) shows no road ahead to read waypoints from.
    pub max_angle_deg: f32,
    /// Where the line turns — its last waypoint at least `turn_angle_deg`
    /// off straight ahead — every this many steps instead (0 is read as 1):
    /// the corners, where a driver from perception misses gates, are a small
    /// share of a flight's frames.
    pub turn_every: usize,
    /// See `turn_every`.
    pub turn_angle_deg: f32,
}

impl KeepViews {
    /// Wide enough for every pose [`crate::DatasetConfig`] samples (under
    /// 55 degrees with the defaults), narrow enough to drop spins.
    pub const DEFAULT_MAX_ANGLE_DEG: f32 = 60.0;
    /// A corner: the line 20 m ahead is about 7 m to the side.
    pub const DEFAULT_TURN_ANGLE_DEG: f32 = 20.0;

    /// Every `every`-th frame at `input`, within the default angle, corners no denser.
    pub fn every(input: InputSize, every: usize) -> KeepViews {
        KeepViews {
            input,
            every,
            max_angle_deg: Self::DEFAULT_MAX_ANGLE_DEG,
            turn_every: every,
            turn_angle_deg: Self::DEFAULT_TURN_ANGLE_DEG,
        }
    }

    /// Whether the frame of control step `step` with these ground-truth waypoints is due.
    fn due(&self, step: usize, waypoints: &oil_core::Waypoints) -> bool {
        let turning = off_ahead(&waypoints.0[waypoints.0.len() - 1]) >= self.turn_angle_deg.to_radians();
        step.is_multiple_of(if turning { self.turn_every.max(1) } else { self.every.max(1) })
    }

    /// Whether a due frame is dropped: its first waypoint more than
    /// `max_angle_deg` off straight ahead, or not a direction at all.
    fn facing_away(&self, waypoints: &oil_core::Waypoints) -> bool {
        let off = off_ahead(&waypoints.0[0]);
        off > self.max_angle_deg.to_radians() || off.is_nan()
    }
}

/// How far `w` lies off straight ahead, radians (0 to pi).
fn off_ahead(w: &oil_core::Waypoint) -> f32 {
    w.y.atan2(w.x).abs()
}

/// A flight: the protocol's result and the kept views.
pub struct Flight {
    /// The protocol's score of the flight.
    pub result: EpisodeResult,
    /// In the order flown; labels are ground truth whatever the driver saw.
    pub samples: Vec<Sample>,
    /// Frames due to be kept but dropped, the vehicle facing away from the line.
    pub facing_away: u64,
    /// Frames the perception model could not use (the policy then got
    /// non-finite waypoints, hence its safe command).
    pub perception_failures: u64,
    /// The first such failure, to say why.
    pub first_failure: Option<String>,
    /// Every control step, from [`fly_traced`] (empty from [`fly`]).
    pub trace: Vec<TraceStep>,
}

/// One control step of a traced flight: where the vehicle was, the
/// ground-truth waypoints, the ones the driver saw (predicted, or the truth
/// without perception) and what it commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceStep {
    /// Simulated time, seconds.
    pub t: f64,
    /// World position (x, y, z), metres.
    pub position: [f32; 3],
    /// The state the driver observed.
    pub state: VehicleState,
    /// The ground-truth waypoints.
    pub truth: Waypoints,
    /// The waypoints the driver saw (the network's, when it drove from perception).
    pub seen: Waypoints,
    /// What the driver commanded.
    pub command: Command,
}

/// Lazily built renderer (the protocol makes its own simulator).
struct Eye {
    camera: oil_sim::camera::CameraConfig,
    renderer: Option<SceneRenderer>,
}

impl Eye {
    fn new(sim_cfg: &SimConfig, input: InputSize) -> Eye {
        Eye { camera: camera_for(&sim_cfg.camera, input), renderer: None }
    }

    fn render(&mut self, sim: &Simulator) -> oil_sim::render::RgbImage {
        let camera = &self.camera;
        self.renderer.get_or_insert_with(|| SceneRenderer::for_simulator(sim, camera.clone())).render(sim)
    }
}

/// Runs the scoring protocol for `policy` on `track`: from ground-truth
/// waypoints, or from those `perception` predicts from each rendered frame;
/// with `keep`, every `keep.every`-th frame (`keep.turn_every`-th in
/// corners) is kept with its ground-truth waypoints. Keeping views does not
/// change the flight.
pub fn fly(
    track: &Track,
    sim_cfg: &SimConfig,
    protocol: &ProtocolConfig,
    policy: &mut dyn Policy,
    perception: Option<&PerceptionModel>,
    keep: Option<KeepViews>,
) -> Flight {
    fly_with(track, sim_cfg, protocol, policy, perception, keep, false)
}

/// [`fly`] without keeping views, recording every control step in
/// [`Flight::trace`]: what the driver saw beside the truth, frame by frame.
pub fn fly_traced(
    track: &Track,
    sim_cfg: &SimConfig,
    protocol: &ProtocolConfig,
    policy: &mut dyn Policy,
    perception: Option<&PerceptionModel>,
) -> Flight {
    fly_with(track, sim_cfg, protocol, policy, perception, None, true)
}

fn fly_with(
    track: &Track,
    sim_cfg: &SimConfig,
    protocol: &ProtocolConfig,
    policy: &mut dyn Policy,
    perception: Option<&PerceptionModel>,
    keep: Option<KeepViews>,
    tracing: bool,
) -> Flight {
    let mut model_eye = perception.map(|m| Eye::new(sim_cfg, m.input()));
    // A kept view at the model's size is the frame the model saw.
    let same_size = matches!((perception, keep), (Some(m), Some(k)) if m.input() == k.input);
    let mut keep_eye = keep.filter(|_| !same_size).map(|k| Eye::new(sim_cfg, k.input));
    let (mut samples, mut failures, mut first_failure, mut step, mut facing_away) = (Vec::new(), 0u64, None, 0usize, 0u64);
    let mut observe = |sim: &Simulator| -> Observation {
        let mut obs = sim.observe();
        let mut keeping = keep.is_some_and(|k| k.due(step, &obs.waypoints));
        step += 1;
        if keeping && keep.is_some_and(|k| k.facing_away(&obs.waypoints)) {
            facing_away += 1;
            keeping = false;
        }
        let seen = model_eye.as_mut().map(|eye| eye.render(sim));
        if keeping {
            // Its own eye, or (same size) the frame the model saw.
            let rgb = match keep_eye.as_mut() {
                Some(eye) => Some(eye.render(sim).data),
                None => seen.as_ref().map(|frame| frame.data.clone()),
            };
            samples.extend(rgb.map(|rgb| Sample { rgb, waypoints: obs.waypoints }));
        }
        if let (Some(model), Some(frame)) = (perception, seen) {
            match model.predict_rgb(&frame.data, frame.width, frame.height) {
                Ok(w) => obs.waypoints = w,
                Err(e) => {
                    failures += 1;
                    first_failure.get_or_insert_with(|| e.to_string());
                    obs.waypoints.0.iter_mut().for_each(|w| w.x = f32::NAN);
                }
            }
        }
        obs
    };
    let mut trace = Vec::new();
    let mut log = |sim: &Simulator, seen: &Observation, command: &Command| {
        if tracing {
            let truth = sim.observe().waypoints;
            trace.push(TraceStep {
                t: sim.time(),
                position: sim.position(),
                state: seen.state,
                truth,
                seen: seen.waypoints,
                command: *command,
            });
        }
    };
    let result = evaluate_logged(track, sim_cfg, protocol, policy, &mut observe, &mut log);
    Flight { result, samples, facing_away, perception_failures: failures, first_failure, trace }
}
