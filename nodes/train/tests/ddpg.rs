//! The DDPG baseline: seeded runs are reproducible, the car's gas stays at
//! the paper's fixed E = 0.5, and a short run learns to keep the car on the
//! road longer (its episodes' dense returns grow).

use oil_core::VehicleKind;
use oil_learn::features::features;
use oil_sim::track::generate;
use oil_sim::{SimConfig, Simulator, Track};
use oil_train::{ddpg, RunConfig};

fn tracks() -> Vec<Track> {
    vec![Track::Car(generate::car_track("a", 41).unwrap()), Track::Car(generate::car_track("b", 42).unwrap())]
}

fn config(steps: u64, seed: u64) -> RunConfig {
    let mut cfg = RunConfig { max_env_steps: steps, ..RunConfig::default() };
    cfg.train.seed = seed;
    cfg.ddpg.warmup_steps = 500;
    cfg
}

#[test]
fn seeded_runs_are_reproducible_and_the_gas_is_fixed() {
    let t = tracks();
    let a = ddpg(VehicleKind::Car, &config(3000, 3), &SimConfig::default(), &t, &mut |_| {});
    let b = ddpg(VehicleKind::Car, &config(3000, 3), &SimConfig::default(), &t, &mut |_| {});
    let c = ddpg(VehicleKind::Car, &config(3000, 4), &SimConfig::default(), &t, &mut |_| {});
    assert_eq!(a.actor, b.actor);
    assert_eq!(a.metrics, b.metrics);
    assert_ne!(a.actor, c.actor);
    assert_eq!(a.env_steps, 3000);
    assert_eq!(a.samples, 3000);
    assert_eq!(a.updates, 3000 - 500 + 1);
    // Gas is not learned: the exported actor gives 0.5 whatever it sees.
    let mut sim = Simulator::new(&t[0], SimConfig::default());
    for k in 0..5 {
        sim.place(k as f64 * 20.0, k as f32 * 0.3 - 0.6, 0.1 * k as f32);
        assert_eq!(a.actor.forward(&features(VehicleKind::Car, &sim.observe()))[0], 0.5);
    }
}

#[test]
fn a_short_run_learns_to_stay_on_the_road() {
    let run = ddpg(VehicleKind::Car, &config(20_000, 0), &SimConfig::default(), &tracks(), &mut |_| {});
    let returns: Vec<f64> = run.metrics.rows.iter().map(|r| r.learner_value).collect();
    assert_eq!(returns.len(), 4);
    let (first, last) = (returns[0], returns[returns.len() - 1]);
    assert!(last > 2.0 * first, "mean episode return went from {first:.1} to {last:.1}: {returns:?}");
}
