//! How far the waypoints a UAV's driver saw were off the truth as it
//! approached each gate, from a traced flight ([`crate::fly_traced`]): the
//! first waypoint's sideways error over the last seconds before the gate was
//! decided — its mean (the bias: the network's reading of those views,
//! which a filter cannot average away), its spread, and its change from one
//! frame to the next (the jitter a filter can). A gate is threaded or hit
//! by a decimetre there, so these, not a mean over the lap, say what a
//! perception model costs a tight pair.

use crate::flights::TraceStep;
use oil_sim::protocol::GateOutcome;

/// The window before a gate's decision the error is taken over, seconds.
pub const APPROACH_WINDOW_S: f64 = 1.5;

/// Fewer frames than this in the window (a reset just before the gate, a
/// timeout) give no figure.
pub const MIN_APPROACH_FRAMES: usize = 3;

/// The first waypoint's sideways error (seen − truth, metres, left
/// positive) over one approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachError {
    /// Control steps in the window.
    pub frames: usize,
    /// Mean error.
    pub bias_m: f64,
    /// Its standard deviation about that mean.
    pub spread_m: f64,
    /// The standard deviation of its change from one frame to the next.
    pub jitter_m: f64,
}

/// The error over the `window_s` seconds before `gate_t` (steps in time
/// order, as traced); `None` with fewer than [`MIN_APPROACH_FRAMES`] steps.
pub fn approach_error(steps: &[TraceStep], gate_t: f64, window_s: f64) -> Option<ApproachError> {
    let from = steps.partition_point(|s| s.t < gate_t - window_s);
    let to = steps.partition_point(|s| s.t < gate_t);
    let errors: Vec<f64> = steps[from..to.max(from)].iter().map(|s| f64::from(s.seen.0[0].y - s.truth.0[0].y)).collect();
    if errors.len() < MIN_APPROACH_FRAMES {
        return None;
    }
    let changes: Vec<f64> = errors.windows(2).map(|w| w[1] - w[0]).collect();
    let (bias_m, spread_m) = mean_sd(&errors);
    Some(ApproachError { frames: errors.len(), bias_m, spread_m, jitter_m: mean_sd(&changes).1 })
}

/// [`approach_error`] over [`APPROACH_WINDOW_S`] for each gate, in order:
/// before the gate was decided, or, for a gate missed, before the last step
/// traced since the previous gate's decision and not before that decision —
/// a crashed UAV is not traced while it waits out its timeout, so that is
/// the approach that ended in the crash.
pub fn approach_errors(steps: &[TraceStep], gates: &[GateOutcome]) -> Vec<Option<ApproachError>> {
    let mut since = f64::NEG_INFINITY;
    gates
        .iter()
        .map(|g| {
            let error = match g.passed {
                true => approach_error(steps, g.t, APPROACH_WINDOW_S),
                false => {
                    let (from, to) = (steps.partition_point(|s| s.t <= since), steps.partition_point(|s| s.t < g.t));
                    steps[from..to.max(from)].last().and_then(|last| {
                        let end = last.t + 1e-6;
                        approach_error(steps, end, APPROACH_WINDOW_S.min(end - since))
                    })
                }
            };
            since = g.t;
            error
        })
        .collect()
}

/// Over the approaches that have a figure: (their number, mean |bias|,
/// mean jitter); `None` when none has.
pub fn approach_summary<'a>(errors: impl IntoIterator<Item = &'a ApproachError>) -> Option<(usize, f64, f64)> {
    let (mut n, mut bias, mut jitter) = (0usize, 0.0, 0.0);
    for e in errors {
        n += 1;
        bias += e.bias_m.abs();
        jitter += e.jitter_m;
    }
    (n > 0).then(|| (n, bias / n as f64, jitter / n as f64))
}

/// Mean and population standard deviation (0 for an empty slice).
fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::{Command, UavCommand, VehicleState, Waypoints};

    fn step(t: f64, error: f32) -> TraceStep {
        // The truth 1 m to the left, the driver's view `error` beside it.
        let (mut truth, mut seen) = (Waypoints::default(), Waypoints::default());
        truth.0[0].y = 1.0;
        seen.0[0].y = 1.0 + error;
        TraceStep { t, position: [0.0; 3], state: VehicleState::default(), truth, seen, command: Command::Uav(UavCommand::default()) }
    }

    fn gate(t: f64) -> GateOutcome {
        GateOutcome { gate: 0, lap: 0, t, passed: true, offset_m: None, clearance_m: None, speed: 0.0 }
    }

    #[test]
    fn the_error_is_taken_over_the_window_before_the_gate_only() {
        // 10 Hz; errors 0.2, 0.4 alternate inside [1.0, 2.5), 5.0 outside it.
        let steps: Vec<TraceStep> = (0..40)
            .map(|k| {
                let t = k as f64 * 0.1;
                let inside = (1.0 - 1e-9..2.5 - 1e-9).contains(&t);
                step(t, if inside { [0.2, 0.4][k % 2] } else { 5.0 })
            })
            .collect();
        let e = approach_error(&steps, 2.5 - 1e-9, 1.5).expect("15 frames");
        assert_eq!(e.frames, 15);
        // 8 of 0.2 (k even, 10..=24) and 7 of 0.4: mean 4.4 / 15.
        assert!((e.bias_m - 4.4 / 15.0).abs() < 1e-6, "{e:?}");
        assert!((e.spread_m - (56.0f64).sqrt() / 15.0 * 0.2).abs() < 1e-6, "{e:?}");
        // Every change is ±0.2: their sd about their mean (0) is 0.2.
        assert!((e.jitter_m - 0.2).abs() < 1e-6, "{e:?}");
    }

    #[test]
    fn a_missed_gate_is_taken_over_the_approach_that_ended_in_the_crash() {
        // Traced at 10 Hz until 3.0 s (error 0.1 after the first gate at 1.0 s, 9.0 before),
        // then nothing: a crash, the gate decided at 8.0 s by the timeout.
        let steps: Vec<TraceStep> = (0..=30).map(|k| step(k as f64 * 0.1, if k <= 10 { 9.0 } else { 0.1 })).collect();
        let missed = GateOutcome { passed: false, t: 8.0, ..gate(8.0) };
        let errors = approach_errors(&steps, &[gate(1.0 + 1e-9), missed]);
        let e = errors[1].expect("the last 1.5 s traced");
        assert_eq!(e.frames, 15, "{e:?}");
        assert!((e.bias_m - 0.1).abs() < 1e-6, "{e:?}");
        // The same gate passed: the window before its decision holds no frames.
        assert_eq!(approach_errors(&steps, &[gate(1.0 + 1e-9), gate(8.0)])[1], None);
        // A crash just after the previous gate: only the frames since it count.
        let e = approach_errors(&steps, &[gate(2.55), missed])[1].expect("frames 2.6-3.0");
        assert_eq!(e.frames, 5, "{e:?}");
    }

    #[test]
    fn too_few_frames_give_no_figure_and_the_summary_skips_them() {
        let steps = vec![step(0.0, 0.3), step(0.1, -0.3), step(3.0, 0.5), step(3.1, 0.5), step(3.2, 0.5)];
        let errors = approach_errors(&steps, &[gate(0.15), gate(3.25), gate(9.0)]);
        assert_eq!(errors[0], None, "two frames before the first gate");
        assert_eq!(errors[2], None, "nothing traced in the last gate's window");
        let e = errors[1].expect("three frames");
        assert!((e.bias_m - 0.5).abs() < 1e-6 && e.spread_m.abs() < 1e-6 && e.jitter_m.abs() < 1e-6, "{e:?}");
        let negative = ApproachError { frames: 3, bias_m: -0.3, spread_m: 0.0, jitter_m: 0.1 };
        let (n, bias, jitter) = approach_summary(errors.iter().flatten().chain([&negative])).expect("two figures");
        assert_eq!(n, 2);
        assert!((bias - 0.4).abs() < 1e-6 && (jitter - 0.05).abs() < 1e-6, "|bias| averaged: {bias}, {jitter}");
        assert_eq!(approach_summary(std::iter::empty()), None);
    }
}
