//! The scoring protocol's rules: the 15 s checkpoint and 10 s gate timeouts,
//! waiting out a terminal state, and counting passed and missed gates (and
//! where each was crossed).

use oil_core::{BoxedPolicy, CarCommand, Command, Observation, Policy, UavCommand, VehicleKind};
use oil_sim::protocol::{evaluate, GateOutcome, ProtocolConfig, TrackScore};
use oil_sim::recorded::{score_recording, RecordedSample};
use oil_sim::track::{generate, Gate, UavTrack};
use oil_sim::{SimConfig, TerminalReason, Track};

/// Sends the same command forever.
#[derive(Clone)]
struct Constant(Command);

impl Policy for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn vehicle(&self) -> VehicleKind {
        self.0.vehicle()
    }
    fn act(&mut self, _: &Observation, _: f32) -> Command {
        self.0
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

/// A simple UAV line follower that keeps the racing line `offset` metres to
/// its left (a negative offset: it flies left of the line).
#[derive(Clone)]
struct Flyer {
    offset: f32,
}

impl Policy for Flyer {
    fn name(&self) -> &str {
        "flyer"
    }
    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Uav
    }
    fn act(&mut self, o: &Observation, _: f32) -> Command {
        let w = o.waypoints.0;
        let (y0, y2) = (w[0].y - self.offset, w[2].y - self.offset);
        Command::Uav(UavCommand {
            throttle: 0.4 + 0.25 * w[0].z - 0.12 * o.state.velocity[2],
            aileron: -0.2 * y0 + 0.1 * o.state.velocity[1],
            elevator: (0.1 * (7.0 - o.state.speed)).clamp(-0.4, 0.4),
            rudder: 1.5 * y2.atan2(w[2].x) - 0.1 * o.state.angular_rate[2],
        })
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

fn car_track() -> Track {
    Track::Car(generate::car_track("c", 31).unwrap())
}

/// A big square course with wide gates, easy to fly slowly.
fn square_course() -> Track {
    let gates = [(20.0, 0.0, 90.0), (20.0, 40.0, 180.0), (-20.0, 40.0, 270.0), (-20.0, 0.0, 0.0)]
        .iter()
        .map(|&(x, y, yaw)| Gate { position: [x, y, 3.0], yaw_deg: yaw, width_m: 3.0, height_m: 3.0 })
        .collect();
    Track::Uav(UavTrack::new("square".into(), 0, gates, Vec::new()))
}

#[test]
fn a_car_that_never_moves_is_reset_at_every_checkpoint_after_15_s() {
    let track = car_track();
    let Track::Car(t) = &track else { unreachable!() };
    let n = t.checkpoints().len();
    let r = evaluate(&track, &SimConfig::default(), &ProtocolConfig::default(), &mut Constant(Command::Car(CarCommand::SAFE)));
    let TrackScore::Car { resets, time_s, error_m, .. } = r.score else { panic!() };
    assert_eq!(resets as usize, n);
    assert!((time_s - 15.0 * n as f64).abs() < 0.05, "{time_s} vs {}", 15.0 * n as f64);
    assert!(error_m < 0.01);
    assert!(r.terminals.is_empty());
    assert!(r.gates.is_empty(), "a car has no gates");
}

#[test]
fn a_car_off_the_road_waits_out_its_15_s_then_is_reset() {
    let track = car_track();
    let hard_left = Command::Car(CarCommand { throttle: 1.0, steering: 1.0 });
    let r = evaluate(&track, &SimConfig::default(), &ProtocolConfig::default(), &mut Constant(hard_left));
    let TrackScore::Car { resets, time_s, .. } = r.score else { panic!() };
    assert!(!r.terminals.is_empty());
    assert!(r.terminals.iter().all(|(_, why)| *why == TerminalReason::OffRoad));
    // Each crash costs the rest of its 15 s; the lap takes at least that long.
    assert!(resets as usize >= r.terminals.len());
    assert!(time_s >= 15.0 * resets as f64 - 1e-6);
    assert!(r.trajectory.iter().any(|s| s.reset));
}

#[test]
fn a_hovering_uav_misses_every_gate_at_10_s_each() {
    let track = square_course();
    let hover = Command::Uav(UavCommand { throttle: 0.4, ..UavCommand::default() });
    let r = evaluate(&track, &SimConfig::for_vehicle(VehicleKind::Uav), &ProtocolConfig::default(), &mut Constant(hover));
    let TrackScore::Uav { gates_passed, gates_total, resets, time_s, .. } = r.score else { panic!() };
    assert_eq!((gates_passed, gates_total, resets), (0, 8, 8));
    assert!((time_s - 80.0).abs() < 0.05, "{time_s}");
    // Every gate given up on after its 10 s, in flying order, never crossed.
    let order: Vec<(usize, usize)> = r.gates.iter().map(|g| (g.lap, g.gate)).collect();
    assert_eq!(order, (0..8).map(|k| (k / 4, k % 4)).collect::<Vec<_>>());
    for (k, g) in r.gates.iter().enumerate() {
        assert!(!g.passed && g.offset_m.is_none() && g.clearance_m.is_none(), "{g:?}");
        assert!((g.t - 10.0 * (k + 1) as f64).abs() < 0.05, "{g:?}");
    }
}

#[test]
fn a_uav_without_thrust_crashes_into_the_ground() {
    let track = square_course();
    let r = evaluate(
        &track,
        &SimConfig::for_vehicle(VehicleKind::Uav),
        &ProtocolConfig::default(),
        &mut Constant(Command::Uav(UavCommand::default())),
    );
    assert!(r.terminals.iter().any(|(_, why)| *why == TerminalReason::Collision));
    let TrackScore::Uav { gates_passed, resets, .. } = r.score else { panic!() };
    assert_eq!((gates_passed, resets), (0, 8));
}

#[test]
fn gates_flown_through_count_and_gates_flown_past_are_missed() {
    let track = square_course();
    let cfg = SimConfig::for_vehicle(VehicleKind::Uav);
    let r = evaluate(&track, &cfg, &ProtocolConfig::default(), &mut Flyer { offset: 0.0 });
    assert_eq!(
        r.score,
        TrackScore::Uav { name: "square".into(), gates_passed: 8, gates_total: 8, time_s: r.score.time_s(), resets: 0 },
        "{:?}",
        r.terminals
    );
    // Four metres inside the loop: every gate plane is crossed, but outside the opening.
    let r = evaluate(&track, &cfg, &ProtocolConfig::default(), &mut Flyer { offset: -4.0 });
    let TrackScore::Uav { gates_passed, gates_total, resets, .. } = r.score else { panic!() };
    let path: Vec<_> = r.trajectory.iter().step_by(30).map(|s| (s.t as i32, s.position.map(|v| v as i32))).collect();
    assert_eq!((gates_passed, gates_total, resets), (0, 8, 0), "{:?} {:?}", r.terminals, path);
}

/// The (side, up) offsets of a run's gate crossings.
fn offsets(gates: &[GateOutcome]) -> Vec<[f32; 2]> {
    gates.iter().map(|g| g.offset_m.expect("crossed")).collect()
}

#[test]
fn each_gate_says_where_it_was_crossed_and_a_recording_of_the_run_says_the_same() {
    let track = square_course();
    let cfg = SimConfig::for_vehicle(VehicleKind::Uav);
    let protocol = ProtocolConfig::default();
    // On the line every gate is flown through, off its centre by the flyer's
    // tracking error; four metres left of it (inside the loop) every plane is
    // crossed left of the opening.
    for (offset, through, side_range) in [(0.0f32, true, -1.2..1.2), (-4.0, false, 3.0..10.0)] {
        let r = evaluate(&track, &cfg, &protocol, &mut Flyer { offset });
        let TrackScore::Uav { gates_passed, gates_total, .. } = r.score else { panic!() };
        assert_eq!(r.gates.len(), gates_total as usize);
        assert_eq!(r.gates.iter().filter(|g| g.passed).count() as u32, gates_passed);
        assert!(r.gates.iter().all(|g| g.passed == through), "offset {offset}: {:?}", r.gates);
        for [side, up] in offsets(&r.gates) {
            assert!(side_range.contains(&side), "offset {offset}: crossed {side:.2} m to the side");
            assert!(up.abs() < 0.6, "offset {offset}: crossed {up:.2} m up");
        }
        // The clearance is the margin to the nearest edge (3 m square, 0.2 m radius here).
        for g in &r.gates {
            let ([side, up], clearance) = (g.offset_m.expect("crossed"), g.clearance_m.expect("crossed"));
            assert!((clearance - (1.3 - side.abs().max(up.abs()))).abs() < 1e-5, "{g:?}");
            assert_eq!(g.passed, clearance >= 0.0, "{g:?}");
        }
        assert!(r.gates.windows(2).all(|w| w[0].t < w[1].t) && r.gates.iter().all(|g| g.speed > 1.0));
        // The same flight scored after the fact, from its trajectory: the same gates, crossed at the same places.
        let samples: Vec<RecordedSample> =
            r.trajectory.iter().map(|s| RecordedSample { t: s.t, position: s.position, speed: s.speed }).collect();
        let recorded = score_recording(&track, &protocol, cfg.uav.radius_m, &samples).expect("score").result;
        assert_eq!(
            recorded.gates.iter().map(|g| (g.lap, g.gate, g.passed)).collect::<Vec<_>>(),
            r.gates.iter().map(|g| (g.lap, g.gate, g.passed)).collect::<Vec<_>>()
        );
        for (a, b) in recorded.gates.iter().zip(&r.gates) {
            let (pa, pb) = (a.offset_m.expect("crossed"), b.offset_m.expect("crossed"));
            assert!((pa[0] - pb[0]).abs() < 1e-3 && (pa[1] - pb[1]).abs() < 1e-3, "{a:?} vs {b:?}");
            assert!((a.clearance_m.expect("crossed") - b.clearance_m.expect("crossed")).abs() < 1e-3);
        }
    }
}
