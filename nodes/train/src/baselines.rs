//! The imitation baselines of the paper, on the same network and budget as
//! OIL: behaviour cloning (fit the teachers' own laps) and DAgger (roll out a
//! mixture of expert and learner, label every visited state with the
//! expert's action, aggregate, retrain). "All teachers" variants label each
//! state with every teacher's action, so the network regresses their mean —
//! the reason the paper finds them worse than learning from the best one.

use crate::config::RunConfig;
use crate::learner::Learner;
use crate::progress::{Metrics, MetricsRow};
use oil_core::{BoxedPolicy, Policy, VehicleKind};
use oil_sim::reward::oil_return;
use oil_sim::rollout::rollout;
use oil_sim::{SimConfig, Simulator, Track};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Scores each teacher by its mean OIL return over N-step rollouts from eight
/// points around every track (standing starts); the best teacher is the argmax.
pub fn rank_teachers(tracks: &[Track], sim_cfg: &SimConfig, teachers: &[BoxedPolicy], cfg: &RunConfig) -> Vec<f64> {
    let copies: Vec<BoxedPolicy> = teachers.iter().map(|t| t.boxed_clone()).collect();
    copies
        .into_par_iter()
        .map(|mut t| {
            let mut total = 0.0;
            let mut n = 0;
            for track in tracks {
                let base = Simulator::new(track, sim_cfg.clone());
                let l = base.lap_length() as f64;
                for k in 0..8 {
                    let mut s = base.clone();
                    s.place_at(l * k as f64 / 8.0);
                    let (r, _) = rollout(&s, t.as_mut(), cfg.oil.rollout_steps, false);
                    total += oil_return(s.vehicle(), &r.stats, &cfg.reward);
                    n += 1;
                }
            }
            total / n.max(1) as f64
        })
        .collect()
}

/// Index of the largest value.
pub fn best_index(values: &[f64]) -> usize {
    values.iter().enumerate().fold((0, f64::NEG_INFINITY), |(bi, bv), (i, v)| if *v > bv { (i, *v) } else { (bi, bv) }).0
}

/// What a baseline run produced.
pub struct BaselineRun {
    /// The trained network and its dataset.
    pub learner: Learner,
    /// One row per round, for learning curves.
    pub metrics: Metrics,
    /// Environment steps used.
    pub env_steps: u64,
}

fn record(m: &mut Metrics, learner: &Learner, env_steps: u64, loss: f32) {
    m.rows.push(MetricsRow {
        env_steps,
        updates: learner.trainer.updates(),
        samples: learner.data.len(),
        loss,
        teacher_value: 0.0,
        learner_value: 0.0,
        advantage: 0.0,
        teacher: -1,
    });
}

fn train_on_new(learner: &mut Learner, new_samples: usize, cfg: &RunConfig) -> f32 {
    let updates = (new_samples * cfg.updates_per_1k_samples).div_ceil(1000).max(1);
    learner.train(updates)
}

/// Behaviour cloning: each teacher in `teachers` drives `bc_laps` laps of every
/// track (put back on the centre where it leaves the road); the learner fits
/// all their (observation, command) pairs.
pub fn behaviour_cloning(
    vehicle: VehicleKind,
    cfg: &RunConfig,
    sim_cfg: &SimConfig,
    tracks: &[Track],
    teachers: &[BoxedPolicy],
    progress: &mut dyn FnMut(u64),
) -> BaselineRun {
    let mut learner = Learner::new(vehicle, cfg.train.clone());
    let mut metrics = Metrics::default();
    let mut env_steps = 0u64;
    'demos: for _ in 0..cfg.bc_laps.max(1) {
        for track in tracks {
            for t in teachers {
                let mut teacher = t.boxed_clone();
                let mut sim = Simulator::new(track, sim_cfg.clone());
                let lap = sim.lap_length() as f64;
                let before = learner.data.len();
                while sim.track_position().progress < lap {
                    if env_steps >= cfg.max_env_steps {
                        break 'demos;
                    }
                    let o = sim.observe();
                    let a = teacher.act(&o, sim.dt());
                    learner.label(&o, &a);
                    env_steps += 1;
                    if sim.step(a).terminal {
                        sim.place_at(sim.track_position().progress);
                        teacher.reset();
                    }
                }
                let new = learner.data.len() - before;
                let loss = train_on_new(&mut learner, new, cfg);
                record(&mut metrics, &learner, env_steps, loss);
                progress(env_steps);
            }
        }
    }
    BaselineRun { learner, metrics, env_steps }
}

/// DAgger with beta_i = 0.5^i: iteration i drives `dagger_steps_per_iter`
/// steps, each executing the expert's action with probability beta_i (the
/// expert: the first of `teachers`) and the learner's otherwise; every
/// visited state is labelled by every teacher in `teachers` (each shadowing the
/// trajectory), aggregated into D, and the learner retrained.
pub fn dagger(
    vehicle: VehicleKind,
    cfg: &RunConfig,
    sim_cfg: &SimConfig,
    tracks: &[Track],
    teachers: &[BoxedPolicy],
    progress: &mut dyn FnMut(u64),
) -> BaselineRun {
    let mut learner = Learner::new(vehicle, cfg.train.clone());
    let mut metrics = Metrics::default();
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.train.seed ^ 0xDA66E5);
    let mut env_steps = 0u64;
    let mut iteration = 0i32;
    let mut track_index = 0usize;
    while env_steps < cfg.max_env_steps && !tracks.is_empty() && !teachers.is_empty() {
        let beta = 0.5f64.powi(iteration);
        let mut shadows: Vec<BoxedPolicy> = teachers.iter().map(|t| t.boxed_clone()).collect();
        let mut policy = learner.policy();
        let mut sim = Simulator::new(&tracks[track_index % tracks.len()], sim_cfg.clone());
        let before = learner.data.len();
        for _ in 0..cfg.dagger_steps_per_iter {
            if env_steps >= cfg.max_env_steps {
                break;
            }
            let o = sim.observe();
            let labels: Vec<_> = shadows.iter_mut().map(|t| t.act(&o, sim.dt())).collect();
            for a in &labels {
                learner.label(&o, a);
            }
            let own = policy.act(&o, sim.dt());
            let a = if rng.random_bool(beta) { labels[0] } else { own };
            env_steps += 1;
            if sim.step(a).terminal {
                sim.place_at(sim.track_position().progress);
                shadows.iter_mut().for_each(|t| t.reset());
            }
            if sim.track_position().progress >= sim.lap_length() as f64 {
                track_index += 1;
                sim = Simulator::new(&tracks[track_index % tracks.len()], sim_cfg.clone());
                shadows.iter_mut().for_each(|t| t.reset());
            }
        }
        let new = learner.data.len() - before;
        let loss = train_on_new(&mut learner, new, cfg);
        record(&mut metrics, &learner, env_steps, loss);
        progress(env_steps);
        iteration += 1;
        track_index += 1;
    }
    BaselineRun { learner, metrics, env_steps }
}
