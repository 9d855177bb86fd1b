//! The paper's metrics for a trajectory that was recorded rather than run
//! here: a bag of a drive on the ROS 2 graph, or of a real vehicle. The
//! protocol's rules that need control over the vehicle (resetting a late
//! vehicle at the next checkpoint or gate) cannot be applied after the fact,
//! so they are reported instead: late checkpoints / gates are counted, and a
//! reset the simulator did on its own shows as a jump in position.
//!
//! Car: mean distance to the centre line over every sample, and the time
//! from the first sample until one lap's length has been driven along the
//! centre line. UAV: gates flown through (the protocol's plane-crossing rule),
//! a gate counted missed when the next one is crossed first, and the time
//! until the protocol's laps are flown.

use crate::protocol::{EpisodeResult, GateOutcome, ProtocolConfig, TrackScore, TrajectorySample};
use crate::track::{CarTrack, Track, UavTrack};
use nalgebra::Vector3;

/// One recorded pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordedSample {
    /// Seconds (the message stamps' time line).
    pub t: f64,
    /// World position (x, y, z), metres.
    pub position: [f32; 3],
    /// Forward speed, m/s.
    pub speed: f32,
}

/// A jump between two samples longer than this is a reset (teleport), not driving.
pub const RESET_JUMP_M: f32 = 10.0;

/// A recording's score.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedScore {
    /// The score in the paper's metrics, and the trajectory for plotting.
    pub result: EpisodeResult,
    /// Whether the recording covers the whole lap (car) or all laps (UAV);
    /// if not, the time is the recording's length.
    pub completed: bool,
    /// Checkpoints (car) or gates (UAV) reached later than the protocol allows.
    pub late: u32,
    /// Metres driven along the track.
    pub distance_m: f64,
}

/// Why a recording cannot be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordedError {
    #[error("the recording has no samples")]
    /// Nothing to score.
    Empty,
    #[error("sample {index} is not finite or goes back in time")]
    /// A sample that is not finite or goes back in time.
    BadSample {
        /// Its index.
        index: usize,
    },
}

/// Scores `samples` (in time order) on `track`; `radius_m` is the UAV's size for the gate rule.
pub fn score_recording(
    track: &Track,
    protocol: &ProtocolConfig,
    radius_m: f32,
    samples: &[RecordedSample],
) -> Result<RecordedScore, RecordedError> {
    if samples.is_empty() {
        return Err(RecordedError::Empty);
    }
    for (i, s) in samples.iter().enumerate() {
        let back = i > 0 && s.t < samples[i - 1].t;
        if back || !s.t.is_finite() || !s.speed.is_finite() || s.position.iter().any(|v| !v.is_finite()) {
            return Err(RecordedError::BadSample { index: i });
        }
    }
    Ok(match track {
        Track::Car(t) => score_car(t, protocol, samples),
        Track::Uav(t) => score_uav(t, protocol, radius_m, samples),
    })
}

fn trajectory(samples: &[RecordedSample], resets: &[bool]) -> Vec<TrajectorySample> {
    samples
        .iter()
        .zip(resets)
        .map(|(s, r)| TrajectorySample { t: s.t - samples[0].t, position: s.position, speed: s.speed, reset: *r })
        .collect()
}

fn jumped(a: &RecordedSample, b: &RecordedSample) -> bool {
    (Vector3::from(b.position) - Vector3::from(a.position)).xy().norm() > RESET_JUMP_M
}

fn score_car(track: &CarTrack, protocol: &ProtocolConfig, samples: &[RecordedSample]) -> RecordedScore {
    let path = track.centerline();
    let lap = path.length() as f64;
    let checkpoints = track.checkpoints();
    let t0 = samples[0].t;
    let mut hint = None;
    let (mut prev_s, mut progress, mut err_sum) = (None::<f32>, 0.0f64, 0.0f64);
    let (mut resets, mut resets_flag) = (0u32, vec![false; samples.len()]);
    let (mut next_cp, mut last_cp_t, mut late) = (0usize, t0, 0u32);
    let mut end = None;
    for (i, s) in samples.iter().enumerate() {
        if i > 0 && jumped(&samples[i - 1], s) {
            resets += 1;
            resets_flag[i] = true;
            hint = None;
        }
        let p = path.project(&Vector3::from(s.position), hint.map(|seg| (seg, 8)));
        hint = Some(p.segment);
        err_sum += p.lateral.abs() as f64;
        if let Some(prev) = prev_s {
            let mut ds = (p.s - prev) as f64;
            if ds > lap / 2.0 {
                ds -= lap;
            } else if ds < -lap / 2.0 {
                ds += lap;
            }
            progress += ds;
        }
        prev_s = Some(p.s);
        while next_cp < checkpoints.len() && progress >= (checkpoints[next_cp] - checkpoints[0]) as f64 {
            if s.t - last_cp_t > protocol.car_checkpoint_timeout_s + 1e-9 {
                late += 1;
            }
            next_cp += 1;
            last_cp_t = s.t;
        }
        if progress >= lap {
            end = Some(i);
            break;
        }
    }
    let used = &samples[..=end.unwrap_or(samples.len() - 1)];
    let time_s = used[used.len() - 1].t - t0;
    let score = TrackScore::Car { name: track.name.clone(), error_m: err_sum / used.len() as f64, time_s, resets };
    scored(score, used, &resets_flag, end.is_some(), late, progress.min(lap))
}

fn score_uav(track: &UavTrack, protocol: &ProtocolConfig, radius_m: f32, samples: &[RecordedSample]) -> RecordedScore {
    let n = track.gates.len();
    let total = n * protocol.uav_laps.max(1);
    let t0 = samples[0].t;
    let (mut target, mut passed, mut late, mut last_t) = (0usize, 0u32, 0u32, t0);
    let (mut resets, mut resets_flag) = (0u32, vec![false; samples.len()]);
    let mut end = None;
    let mut gates = Vec::with_capacity(total);
    // Gate g's outcome if the segment a -> b crosses its plane (see Gate::crossing).
    let crossing = |g: usize, a: Vector3<f32>, b: Vector3<f32>, t: f64, speed: f32| -> Option<GateOutcome> {
        let gate = &track.gates[g % n];
        gate.crossing(&a, &b, protocol.gate_capture_sizes).map(|x| GateOutcome::crossed(gate, g, n, t, &x, radius_m, speed))
    };
    for i in 1..samples.len() {
        let (a, b) = (Vector3::from(samples[i - 1].position), Vector3::from(samples[i].position));
        if jumped(&samples[i - 1], &samples[i]) {
            resets += 1;
            resets_flag[i] = true;
            continue;
        }
        let (t, speed) = (samples[i].t, samples[i].speed);
        if let Some(outcome) = crossing(target, a, b, t, speed) {
            passed += outcome.passed as u32;
            gates.push(outcome);
        } else if let Some(outcome) = (target + 1 < total).then(|| crossing(target + 1, a, b, t, speed)).flatten() {
            // The target gate was skipped: missed; the crossed one is scored.
            gates.push(GateOutcome::not_crossed(target, n, t, speed));
            passed += outcome.passed as u32;
            gates.push(outcome);
            target += 1;
        } else {
            continue;
        }
        if t - last_t > protocol.uav_gate_timeout_s + 1e-9 {
            late += 1;
        }
        target += 1;
        last_t = t;
        if target >= total {
            end = Some(i);
            break;
        }
    }
    let used = &samples[..=end.unwrap_or(samples.len() - 1)];
    let time_s = used[used.len() - 1].t - t0;
    let score = TrackScore::Uav { name: track.name.clone(), gates_passed: passed, gates_total: total as u32, time_s, resets };
    let distance = target.min(total) as f64 / n.max(1) as f64 * track.length() as f64;
    let mut recorded = scored(score, used, &resets_flag, end.is_some(), late, distance);
    recorded.result.gates = gates;
    recorded
}

/// The score with the trajectory of the samples it used.
fn scored(score: TrackScore, used: &[RecordedSample], resets: &[bool], completed: bool, late: u32, distance_m: f64) -> RecordedScore {
    let result = EpisodeResult {
        score,
        trajectory: trajectory(used, resets),
        steps: used.len() as u64,
        rejected_commands: 0,
        terminals: Vec::new(),
        gates: Vec::new(),
    };
    RecordedScore { result, completed, late, distance_m }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::evaluate;
    use crate::SimConfig;
    use oil_core::{CarCommand, Command, Observation, Policy, VehicleKind};

    /// Drives along the centre line with a simple proportional controller.
    #[derive(Clone)]
    struct Follow;
    impl Policy for Follow {
        fn name(&self) -> &str {
            "follow"
        }
        fn vehicle(&self) -> VehicleKind {
            VehicleKind::Car
        }
        fn act(&mut self, obs: &Observation, _dt: f32) -> Command {
            let w = obs.waypoints.0[2];
            let heading = w.y.atan2(w.x.max(0.1));
            let throttle = if obs.state.speed < 8.0 { 0.3 } else { 0.0 };
            Command::Car(CarCommand { throttle, steering: (heading * 1.0).clamp(-1.0, 1.0) })
        }
        fn boxed_clone(&self) -> oil_core::BoxedPolicy {
            Box::new(Follow)
        }
    }

    fn car_track() -> Track {
        Track::Car(crate::track::generate::car_track("recorded_test", 3).expect("track"))
    }

    #[test]
    fn a_recorded_protocol_run_scores_like_the_protocol() {
        let track = car_track();
        let protocol = ProtocolConfig::default();
        let run = evaluate(&track, &SimConfig::default(), &protocol, &mut Follow);
        let TrackScore::Car { error_m, time_s, resets, .. } = run.score else { panic!("car") };
        let samples: Vec<RecordedSample> =
            run.trajectory.iter().map(|s| RecordedSample { t: s.t, position: s.position, speed: s.speed }).collect();
        let got = score_recording(&track, &protocol, 0.0, &samples).expect("score");
        let TrackScore::Car { error_m: e, time_s: t, resets: r, .. } = got.result.score else { panic!("car") };
        assert_eq!((resets, r), (0, 0), "the follower should not need resets (error {error_m}, time {time_s})");
        assert!(got.completed);
        assert!((e - error_m).abs() < 0.05 + 0.1 * error_m, "error {e} vs protocol {error_m}");
        assert!((t - time_s).abs() < 0.5, "time {t} vs protocol {time_s}");
    }

    #[test]
    fn an_unfinished_lap_says_so_and_a_teleport_is_a_reset() {
        let track = car_track();
        let Track::Car(t) = &track else { unreachable!() };
        let path = t.centerline();
        let mut samples: Vec<RecordedSample> = (0..100)
            .map(|i| {
                let p = path.point_at(i as f32 * 0.5);
                RecordedSample { t: i as f64 * 0.05, position: [p.x, p.y, 0.0], speed: 10.0 }
            })
            .collect();
        let far = path.point_at(200.0);
        samples.push(RecordedSample { t: 5.0, position: [far.x, far.y, 0.0], speed: 0.0 });
        let got = score_recording(&track, &ProtocolConfig::default(), 0.0, &samples).expect("score");
        assert!(!got.completed);
        assert_eq!(got.result.score.resets(), 1);
        assert!(got.result.trajectory.last().is_some_and(|s| s.reset));
    }

    #[test]
    fn bad_recordings_are_refused() {
        let track = car_track();
        let p = ProtocolConfig::default();
        assert_eq!(score_recording(&track, &p, 0.0, &[]), Err(RecordedError::Empty));
        let s = |t: f64, x: f32| RecordedSample { t, position: [x, 0.0, 0.0], speed: 1.0 };
        assert_eq!(score_recording(&track, &p, 0.0, &[s(1.0, 0.0), s(0.5, 0.1)]), Err(RecordedError::BadSample { index: 1 }));
        assert_eq!(score_recording(&track, &p, 0.0, &[s(0.0, f32::NAN)]), Err(RecordedError::BadSample { index: 0 }));
    }
}
