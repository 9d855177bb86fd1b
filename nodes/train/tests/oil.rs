//! OIL's pieces on constructed cases: value estimates against a hand-computed
//! return, the choice of t* and the advantage when one teacher crashes, one is
//! slow and one is good, and convergence to a single perfect teacher.

use oil_core::{BoxedPolicy, CarCommand, Command, Observation, Policy, VehicleKind};
use oil_learn::TrainConfig;
use oil_sim::reward::{oil_return, RewardConfig, TrajectoryStats};
use oil_sim::track::generate;
use oil_sim::{SimConfig, Simulator, Track};
use oil_teacher::{CarTeacher, CarTeacherConfig};
use oil_train::{epsilon, observe, OilConfig, OilRun, RunConfig};

#[derive(Clone)]
struct Constant(Command, &'static str);

impl Policy for Constant {
    fn name(&self) -> &str {
        self.1
    }
    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Car
    }
    fn act(&mut self, _: &Observation, _: f32) -> Command {
        self.0
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

/// A good, memoryless teacher (no integral terms): its command is a function
/// of the observation, so a network can imitate it exactly.
fn good_teacher() -> CarTeacher {
    CarTeacher::new(CarTeacherConfig {
        name: "good".into(),
        character: String::new(),
        lookahead: 0,
        steer_kp: 2.4,
        steer_ki: 0.0,
        steer_kd: 0.1,
        cruise_speed: 12.0,
        corner_accel: 3.0,
        min_speed: 6.0,
        speed_kp: 0.5,
        speed_ki: 0.0,
    })
}

fn track() -> Track {
    Track::Car(generate::car_track("t", 41).unwrap())
}

#[test]
fn value_equals_the_hand_computed_return() {
    let sim = Simulator::new(&track(), SimConfig::default());
    let mut policy = Constant(Command::Car(CarCommand { throttle: 0.5, steering: 0.0 }), "straight");
    // By hand: step 40 times, sum progress and centre error.
    let mut s = sim.clone();
    let (mut zeta, mut err) = (0.0f64, 0.0f64);
    for _ in 0..40 {
        let info = s.step(policy.act(&s.observe(), s.dt()));
        zeta += info.progress_m as f64;
        err += info.error_m as f64;
    }
    let paper = RewardConfig { alpha: 0.5, ..RewardConfig::default() };
    let by_hand = zeta / (0.5 * err + 1.0);
    let mut teachers: Vec<BoxedPolicy> = vec![Box::new(policy.clone())];
    let obs = observe(&sim, &mut teachers, &policy, 40, &paper);
    assert!((obs.teacher_values[0] - by_hand).abs() < 1e-9, "{} vs {by_hand}", obs.teacher_values[0]);
    assert!((obs.learner_value - by_hand).abs() < 1e-9);
    assert_eq!(obs.steps, 80);
    let stats = TrajectoryStats { steps: 40, progress_m: zeta, error_sum_m: err, forward_speed_sum: 0.0, terminal: false };
    assert!((oil_return(VehicleKind::Car, &stats, &paper) - by_hand).abs() < 1e-12);
}

#[test]
fn the_good_teacher_is_chosen_over_a_crasher_and_a_crawler() {
    let sim = Simulator::new(&track(), SimConfig::default());
    let crasher = Constant(Command::Car(CarCommand { throttle: 1.0, steering: 1.0 }), "crasher");
    let crawler = Constant(Command::Car(CarCommand { throttle: 0.02, steering: 0.0 }), "crawler");
    let mut teachers: Vec<BoxedPolicy> = vec![Box::new(crasher), Box::new(crawler), Box::new(good_teacher())];
    let learner = Constant(Command::Car(CarCommand { throttle: 0.3, steering: 0.0 }), "learner");
    let obs = observe(&sim, &mut teachers, &learner, 300, &RewardConfig::default());
    assert!(obs.teacher_values[0] < -14000.0, "the crasher pays the penalty: {:?}", obs.teacher_values);
    assert!(obs.teacher_values[1] < obs.teacher_values[2], "{:?}", obs.teacher_values);
    assert_eq!(obs.best, 2);
    assert!((obs.advantage() - (obs.learner_value - obs.teacher_values[2])).abs() < 1e-12);
    assert_eq!(epsilon(100.0, 3, 0.1), -10.0);
    assert_eq!(epsilon(-100.0, 3, 0.1), -10.0);
    assert_eq!(epsilon(100.0, 1, 0.1), 0.0);
}

#[test]
fn oil_with_one_good_teacher_converges_to_it() {
    let cfg = RunConfig {
        max_env_steps: 80_000,
        oil: OilConfig {
            rollout_steps: 120,
            act_steps: 60,
            max_rehearsals: 5,
            eps_fraction: 0.1,
            updates_per_rehearsal: 100,
            ..OilConfig::default()
        },
        train: TrainConfig { learning_rate: 3e-3, batch_size: 64, dropout: 0.0, seed: 5 },
        ..RunConfig::default()
    };
    let teachers: Vec<BoxedPolicy> = vec![Box::new(good_teacher())];
    let mut run = OilRun::new(VehicleKind::Car, cfg, SimConfig::default(), vec![track()], teachers);
    run.run(&mut |_| {}).unwrap();
    assert!(run.env_steps >= 80_000);
    assert!(run.learner.data.len() > 1000);
    // On states the teacher visits, the learner now acts like it.
    let sim = Simulator::new(&track(), SimConfig::default());
    let mut teacher = good_teacher();
    let mut learner = run.learner.policy();
    let mut s = sim.clone();
    let mut diff = [0.0f32; 2];
    for _ in 0..600 {
        let o = s.observe();
        let a = teacher.act(&o, s.dt()).to_vec();
        let b = learner.act(&o, s.dt()).to_vec();
        for k in 0..2 {
            diff[k] += (a[k] - b[k]).abs() / 600.0;
        }
        s.step(Command::from_slice(VehicleKind::Car, &a).unwrap());
    }
    assert!(diff[0] < 0.2 && diff[1] < 0.05, "mean |teacher - learner| of throttle, steering: {diff:?}");
    // And its own value from the start is close to the teacher's.
    let mut ts: Vec<BoxedPolicy> = vec![Box::new(good_teacher())];
    let obs = observe(&sim, &mut ts, &learner, 300, &RewardConfig::default());
    assert!(obs.advantage() > -0.2 * obs.teacher_values[0].abs(), "{obs:?}");
}

/// A 12,000-step run with small rollouts, seeded `seed`.
fn short_run(seed: u64) -> RunConfig {
    RunConfig {
        max_env_steps: 12_000,
        oil: OilConfig {
            rollout_steps: 100,
            act_steps: 60,
            max_rehearsals: 3,
            eps_fraction: 0.1,
            updates_per_rehearsal: 20,
            ..OilConfig::default()
        },
        train: TrainConfig { seed, ..TrainConfig::default() },
        ..RunConfig::default()
    }
}

#[test]
fn running_in_pieces_trains_exactly_like_running_at_once() {
    let cfg = short_run(2);
    let make = || {
        let crawler = Constant(Command::Car(CarCommand { throttle: 0.05, steering: 0.0 }), "crawler");
        let teachers: Vec<BoxedPolicy> = vec![Box::new(good_teacher()), Box::new(crawler)];
        OilRun::new(VehicleKind::Car, cfg.clone(), SimConfig::default(), vec![track()], teachers)
    };
    let mut whole = make();
    whole.run(&mut |_| {}).unwrap();
    let mut pieces = make();
    for limit in [2_000, 5_000, 9_000, 1_000_000] {
        pieces.run_until(limit, &mut |_| {}).unwrap();
        assert!(pieces.env_steps >= limit.min(12_000) || pieces.env_steps >= 12_000);
    }
    assert_eq!(whole.env_steps, pieces.env_steps);
    // (CSV: rows without a rehearsal carry a NaN loss, which == would call unequal.)
    assert_eq!(whole.metrics.to_csv(), pieces.metrics.to_csv());
    assert_eq!(whole.learner.trainer.weights(), pieces.learner.trainer.weights());
}

#[test]
fn a_run_resumed_from_a_checkpoint_ends_exactly_like_the_uninterrupted_run() {
    let cfg = short_run(5);
    // Two tracks, so that the checkpoint falls on the second lap's track.
    let tracks = vec![track(), generate::track_set(VehicleKind::Car, generate::UNSEEN_SET, 2).unwrap().remove(1)];
    let make = || {
        let crawler = Constant(Command::Car(CarCommand { throttle: 0.05, steering: 0.0 }), "crawler");
        let teachers: Vec<BoxedPolicy> = vec![Box::new(good_teacher()), Box::new(crawler)];
        OilRun::new(VehicleKind::Car, cfg.clone(), SimConfig::default(), tracks.clone(), teachers)
    };
    let mut whole = make();
    whole.run(&mut |_| {}).unwrap();
    // Killed after 5,000 steps: what was left is the checkpoint's bytes.
    let mut first = make();
    first.run_until(5_000, &mut |_| {}).unwrap();
    let bytes = first.checkpoint("car, seed 5").unwrap();
    drop(first);
    let mut resumed = make();
    resumed.resume_from(&bytes, "car, seed 5").unwrap();
    resumed.run(&mut |_| {}).unwrap();
    assert_eq!(whole.env_steps, resumed.env_steps);
    assert_eq!(whole.metrics.to_csv(), resumed.metrics.to_csv());
    assert_eq!(whole.learner.trainer.weights(), resumed.learner.trainer.weights());
    assert_eq!(whole.learner.data, resumed.learner.data);
    assert_eq!((whole.chosen.clone(), whole.rounds, whole.model_version), (resumed.chosen.clone(), resumed.rounds, resumed.model_version));
    // Another run's checkpoint, or a damaged one, is refused with the reason.
    let err = make().resume_from(&bytes, "uav, seed 1").unwrap_err().to_string();
    assert!(err.contains("made with car, seed 5, this run is uav, seed 1"), "{err}");
    let err = make().resume_from(&bytes[..bytes.len() / 2], "car, seed 5").unwrap_err().to_string();
    assert!(err.contains("not a readable OIL checkpoint"), "{err}");
}
