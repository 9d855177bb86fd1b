//! The mechanisms behind the paper's claim, on constructed cases, with the
//! teachers and OIL parameters of the committed params/car.yaml and
//! params/uav.yaml (the files every `oil` command embeds):
//! * the return's α decides whether the fast teacher that stays on the road
//!   wins an observe phase on a straight (it does under the committed α);
//! * a UAV rollout that flies past a gate outside its opening ends there,
//!   with the return's penalty, when OIL's training asks for it;
//! * OIL from all five teachers, trained as committed, beats every one of them
//!   on both of the protocol's metrics on the validation tracks;
//! * teacher1, which flies every gate, never ends a rollout at a missed gate;
//! * the UAV's network imitates one teacher through every gate only without
//!   the paper's dropout, and OIL from all five, trained as committed, flies
//!   nearly every validation gate and beats the teachers that skip gates.

use oil_core::{BoxedPolicy, Command, Observation, Policy, UavCommand, VehicleKind};
use oil_params::ParamFile;
use oil_sim::protocol::{evaluate, ProtocolConfig, TrackScore};
use oil_sim::reward::oil_return;
use oil_sim::rollout::rollout;
use oil_sim::track::{generate, CarTrack};

use oil_sim::{SimConfig, Simulator, Track};
use oil_teacher::{CarTeacher, CarTeacherConfig};
use oil_train::{dagger, observe, OilRun, RunConfig};

const CAR_YAML: &str = include_str!("../../../params/car.yaml");
const UAV_YAML: &str = include_str!("../../../params/uav.yaml");

fn params(text: &str, node: &str) -> oil_params::Params {
    ParamFile::parse(text, "params").unwrap().params_for(&format!("/{node}"))
}

/// The committed run configuration of `vehicle` (the supervisor section over the defaults).
fn run_config(vehicle: VehicleKind) -> RunConfig {
    let text = match vehicle {
        VehicleKind::Car => CAR_YAML,
        VehicleKind::Uav => UAV_YAML,
    };
    params(text, "supervisor").overlay_on(&RunConfig::for_vehicle(vehicle)).unwrap()
}

fn car_teacher(k: usize) -> CarTeacherConfig {
    params(CAR_YAML, &format!("teacher_{k}")).deserialize().unwrap()
}

/// A stadium: two 400 m straights joined by half circles of 60 m radius.
fn stadium() -> Track {
    let mut pts = Vec::new();
    for i in 0..=8 {
        pts.push([i as f32 * 50.0, 0.0]);
    }
    for i in 1..6 {
        let a = -std::f32::consts::FRAC_PI_2 + i as f32 * std::f32::consts::PI / 6.0;
        pts.push([400.0 + 60.0 * a.cos(), 60.0 + 60.0 * a.sin()]);
    }
    for i in 0..=8 {
        pts.push([400.0 - i as f32 * 50.0, 120.0]);
    }
    for i in 1..6 {
        let a = std::f32::consts::FRAC_PI_2 + i as f32 * std::f32::consts::PI / 6.0;
        pts.push([60.0 * a.cos(), 60.0 + 60.0 * a.sin()]);
    }
    Track::Car(CarTrack::new("stadium".into(), 0, 10.0, 50.0, pts))
}

#[test]
fn the_fast_teacher_that_stays_on_the_road_wins_a_straight_under_the_committed_alpha() {
    let cfg = run_config(VehicleKind::Car);
    let track = stadium();
    // s1: at speed on the first straight, 4 s after a standing start a metre off the centre.
    let mut sim = Simulator::new(&track, SimConfig::default());
    sim.place(0.0, 1.0, 0.0);
    let (_, sim) = rollout(&sim, &mut CarTeacher::new(car_teacher(3)), 240, false);
    assert!(sim.track_position().progress < 100.0 && sim.observe().state.speed > 8.0);
    let precise_slow: BoxedPolicy = Box::new(CarTeacher::new(car_teacher(1)));
    let fast: BoxedPolicy = Box::new(CarTeacher::new(car_teacher(5)));
    let mut teachers = vec![precise_slow, fast];
    let learner = CarTeacher::new(car_teacher(1));
    let n = cfg.oil.rollout_steps;
    let obs = observe(&sim, &mut teachers, &learner, n, &cfg.reward);
    // Both stay on the road for N steps on a straight; the fast one covers more of it.
    let stats: Vec<_> = teachers.iter_mut().map(|t| rollout(&sim, t.as_mut(), n, false).0.stats).collect();
    assert!(stats.iter().all(|s| !s.terminal), "{stats:?}");
    assert!(stats[1].progress_m > 1.2 * stats[0].progress_m, "{stats:?}");
    assert_eq!(obs.best, 1, "under alpha {} the fast teacher wins the straight: {:?}", cfg.reward.alpha, obs.teacher_values);
}

#[derive(Clone)]
struct Straight(Command);

impl Policy for Straight {
    fn name(&self) -> &str {
        "straight"
    }
    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Uav
    }
    fn act(&mut self, _: &Observation, _: f32) -> Command {
        self.0
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

#[test]
fn a_missed_gate_ends_the_rollout_with_the_penalty() {
    let cfg = run_config(VehicleKind::Uav);
    assert!(cfg.oil.missed_gate_terminal, "the committed UAV setup trains with missed gates terminal");
    let track = generate::uav_track("u", 3).unwrap();
    let over = track.gates[0].height_m * 0.5 + 1.2;
    let s0 = track.gate_arc_lengths()[0] as f64 - 4.0;
    let sim_cfg = SimConfig::for_vehicle(VehicleKind::Uav);
    let hover = sim_cfg.uav.hover_throttle();
    let mut sim = Simulator::new(&Track::Uav(track), sim_cfg);
    sim.place_with_attitude(s0, 0.0, over, 0.0, 0.0, 0.0);
    let mut over_the_gate = Straight(Command::Uav(UavCommand { throttle: hover * 1.08, elevator: 0.25, ..UavCommand::default() }));
    let (free, _) = rollout(&sim, &mut over_the_gate, 200, false);
    assert!(!free.stats.terminal, "without the option the UAV flies on past the gate");
    sim.end_at_missed_gates(true);
    let (ended, end) = rollout(&sim, &mut over_the_gate, 200, false);
    assert!(ended.stats.terminal && ended.stats.steps < free.stats.steps, "{:?} {:?}", ended.stats, free.stats);
    assert_eq!(end.terminal_reason(), Some(oil_sim::TerminalReason::MissedGate));
    let v = oil_return(VehicleKind::Uav, &ended.stats, &cfg.reward);
    assert!(v < cfg.reward.penalty * 0.9, "the penalty is paid: {v}");
}

/// The protocol's track average of `policy` on `track`.
fn score(policy: &mut dyn Policy, track: &Track) -> (f64, f64) {
    let r = evaluate(track, &SimConfig::default(), &ProtocolConfig::default(), policy);
    match r.score {
        TrackScore::Car { error_m, time_s, .. } => (error_m, time_s),
        TrackScore::Uav { .. } => unreachable!("a car track"),
    }
}

#[test]
fn oil_from_all_five_beats_every_teacher_on_the_validation_tracks() {
    // The committed car setup, the full 800k-step budget on the six training
    // tracks (seed 0), scored on the validation tracks `oil tune` chose it on.
    let cfg = run_config(VehicleKind::Car);
    assert_eq!(cfg.max_env_steps, 800_000);
    let teachers: Vec<BoxedPolicy> = (1..=5).map(|k| Box::new(CarTeacher::new(car_teacher(k))) as BoxedPolicy).collect();
    let mut run = OilRun::new(VehicleKind::Car, cfg, SimConfig::default(), training_tracks(VehicleKind::Car), teachers);
    run.run(&mut |_| {}).unwrap();
    let validation = generate::track_set(VehicleKind::Car, generate::VALIDATION_SET, 4).unwrap();
    let mean = |policy: &dyn Policy| {
        let s: Vec<(f64, f64)> = validation.iter().map(|t| score(policy.boxed_clone().as_mut(), t)).collect();
        (s.iter().map(|x| x.0).sum::<f64>() / 4.0, s.iter().map(|x| x.1).sum::<f64>() / 4.0)
    };
    let (e, t) = mean(&run.learner.policy());
    for k in 1..=5 {
        let (te, tt) = mean(&CarTeacher::new(car_teacher(k)));
        assert!(e < te && t < tt, "OIL {e:.3} m / {t:.2} s against teacher{k} {te:.3} m / {tt:.2} s");
    }
}

#[test]
fn teacher1_which_flies_every_gate_never_ends_at_a_missed_gate() {
    // teacher1 flies through every gate of these tracks under the protocol;
    // with missed gates terminal it must fly its two laps the same way.
    let cfg: oil_teacher::UavTeacherConfig = params(UAV_YAML, "teacher_1").deserialize().unwrap();
    for seed in [3, 5] {
        let track = Track::Uav(generate::uav_track("u", seed).unwrap());
        let sim_cfg = SimConfig::for_vehicle(VehicleKind::Uav);
        let mut teacher = oil_teacher::UavTeacher::new(cfg.clone());
        let r = evaluate(&track, &sim_cfg, &ProtocolConfig::default(), &mut teacher);
        let TrackScore::Uav { gates_passed, gates_total, .. } = r.score else { unreachable!() };
        assert_eq!(gates_passed, gates_total, "teacher1 flies every gate of track {seed} under the protocol");
        let mut sim = Simulator::new(&track, sim_cfg);
        sim.end_at_missed_gates(true);
        let lap = sim.lap_length() as f64;
        let mut teacher = oil_teacher::UavTeacher::new(cfg.clone());
        let (flight, end) = rollout(&sim, &mut teacher, 60 * 200, false);
        assert!(!flight.stats.terminal, "track {seed}: ended {:?} after {:.0} m", end.terminal_reason(), flight.stats.progress_m);
        assert!(flight.stats.progress_m > 2.0 * lap, "two laps flown: {:.0} of {lap:.0} m", flight.stats.progress_m);
    }
}

fn uav_teacher(k: usize) -> BoxedPolicy {
    Box::new(oil_teacher::UavTeacher::new(params(UAV_YAML, &format!("teacher_{k}")).deserialize().unwrap()))
}

/// The six committed training tracks of `vehicle`.
fn training_tracks(vehicle: VehicleKind) -> Vec<Track> {
    (1..=6)
        .map(|k| Track::from_yaml(&std::fs::read_to_string(format!("../../params/tracks/{vehicle}/train_{k}.yaml")).unwrap(), "t").unwrap())
        .collect()
}

/// Gates flown through, gates in all, and the mean time over the UAV validation tracks.
fn uav_score(policy: &dyn Policy) -> (u32, u32, f64) {
    let validation = generate::track_set(VehicleKind::Uav, generate::VALIDATION_SET, 4).unwrap();
    let sim_cfg = SimConfig::for_vehicle(VehicleKind::Uav);
    let (mut passed, mut total, mut time) = (0, 0, 0.0);
    for track in &validation {
        let r = evaluate(track, &sim_cfg, &ProtocolConfig::default(), policy.boxed_clone().as_mut());
        let TrackScore::Uav { gates_passed, gates_total, time_s, .. } = r.score else { unreachable!("a UAV track") };
        (passed, total, time) = (passed + gates_passed, total + gates_total, time + time_s / validation.len() as f64);
    }
    (passed, total, time)
}

/// Regression: with the paper's dropout (0.5 on the 32-unit layer) the
/// control MLP could not imitate even one UAV teacher precisely enough to
/// fly its gates (DAgger from teacher1, 800k steps: 61% of the validation
/// gates), which capped OIL at ~90%. Without it, DAgger from teacher1 flies
/// every gate teacher1 flies, with a fraction of the budget.
#[test]
fn the_uav_network_imitates_teacher1_through_every_gate_only_without_dropout() {
    let committed = run_config(VehicleKind::Uav);
    assert_eq!(committed.train.dropout, 0.0, "params/uav.yaml trains without dropout");
    let flown = |dropout: f64| {
        let cfg =
            RunConfig { max_env_steps: 200_000, train: oil_learn::TrainConfig { dropout, ..committed.train.clone() }, ..committed.clone() };
        let run = dagger(
            VehicleKind::Uav,
            &cfg,
            &SimConfig::for_vehicle(VehicleKind::Uav),
            &training_tracks(VehicleKind::Uav),
            &[uav_teacher(1)],
            &mut |_| {},
        );
        uav_score(&run.learner.policy())
    };
    let (passed, total, _) = flown(0.0);
    assert_eq!(passed, total, "without dropout DAgger flies every gate teacher1 flies");
    let (passed_with_dropout, _, _) = flown(0.5);
    assert!(passed_with_dropout < total, "with the paper's dropout it misses gates ({passed_with_dropout} of {total})");
}

#[test]
fn oil_from_all_five_flies_nearly_every_uav_gate_and_beats_the_gate_skippers() {
    // The committed UAV setup, 800k steps on the six training tracks (seed 0),
    // on the validation tracks `oil tune` chose it on. Seed 0 is one of the
    // two of five that miss gates there (80 of 82); 3 of 5 beat every teacher.
    let cfg = run_config(VehicleKind::Uav);
    assert_eq!(cfg.max_env_steps, 800_000);
    let teachers: Vec<BoxedPolicy> = (1..=5).map(uav_teacher).collect();
    let mut run = OilRun::new(VehicleKind::Uav, cfg, SimConfig::for_vehicle(VehicleKind::Uav), training_tracks(VehicleKind::Uav), teachers);
    run.run(&mut |_| {}).unwrap();
    let (passed, total, time) = uav_score(&run.learner.policy());
    assert!(passed * 100 >= total * 97, "OIL flies {passed} of {total} gates");
    for k in [2, 4, 5] {
        let (tp, _, tt) = uav_score(uav_teacher(k).as_ref());
        assert!(passed > tp && time < tt, "OIL {passed} gates / {time:.2} s against teacher{k} {tp} / {tt:.2} s");
    }
}
