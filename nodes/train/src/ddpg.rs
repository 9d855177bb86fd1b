//! The DDPG baseline's environment loop: episodes from random places on the
//! training tracks, Ornstein-Uhlenbeck exploration on the learned commands,
//! the paper's dense reward ("Reward function of DDPG": error decrease,
//! 1 / (e + 1), beta * v_f / v_norm, penalty on a terminal state), one update
//! of actor and critic every `steps_per_update` environment steps.
//!
//! Choices the paper leaves open, made here:
//! * An episode starts standing on the centre line at a uniformly drawn
//!   place on the next training track and ends at a terminal state (no
//!   bootstrap past it) or after `episode_steps` (a time limit: bootstrapped).
//! * The car's gas is held at `car_fixed_throttle` (paper: E = 0.5) and only
//!   steering is learned, as in the paper; the UAV learns all four sticks.
//! * Environment steps count every simulated step, warm-up included.

use crate::config::RunConfig;
use crate::progress::{Metrics, MetricsRow};
use oil_core::{Command, VehicleKind};
use oil_learn::features::features;
use oil_learn::{ActionSpace, DdpgTrainer, MlpWeights, ReplayBuffer};
use oil_sim::reward::ddpg_reward;
use oil_sim::{SimConfig, Simulator, Track};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Ornstein-Uhlenbeck noise, one process per command.
#[derive(Debug, Clone)]
struct OuNoise {
    state: Vec<f64>,
    theta: f64,
    sigma: f64,
}

impl OuNoise {
    fn reset(&mut self) {
        self.state.iter_mut().for_each(|x| *x = 0.0);
    }

    fn sample(&mut self, rng: &mut ChaCha8Rng) -> Vec<f32> {
        for x in &mut self.state {
            *x += -self.theta * *x + self.sigma * standard_normal(rng);
        }
        self.state.iter().map(|x| *x as f32).collect()
    }
}

/// A standard normal draw (Box-Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// What a DDPG run produced.
pub struct DdpgRun {
    /// The actor, ready to run as a policy (fixed commands baked in).
    pub actor: MlpWeights,
    /// One row per episode, for learning curves.
    pub metrics: Metrics,
    /// Environment steps used.
    pub env_steps: u64,
    /// Actor-critic updates made.
    pub updates: u64,
    /// Transitions in the replay buffer at the end.
    pub samples: usize,
    /// Episodes driven.
    pub episodes: u64,
}

/// Trains DDPG for `cfg.max_env_steps` environment steps on `tracks`.
pub fn ddpg(vehicle: VehicleKind, cfg: &RunConfig, sim_cfg: &SimConfig, tracks: &[Track], progress: &mut dyn FnMut(u64)) -> DdpgRun {
    let d = &cfg.ddpg;
    let state_len = oil_learn::feature_len(vehicle);
    let space = ActionSpace::for_vehicle(vehicle, d);
    let mut trainer = DdpgTrainer::new(state_len, space.clone(), d.clone(), cfg.train.seed);
    let mut buffer = ReplayBuffer::new(state_len, space.len(), d.replay_capacity);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.train.seed ^ 0x0DD9_6E2F);
    let mut noise = OuNoise { state: vec![0.0; space.len()], theta: d.noise_theta, sigma: d.noise_sigma };
    let mut metrics = Metrics::default();
    let sims: Vec<Simulator> = tracks.iter().map(|t| Simulator::new(t, sim_cfg.clone())).collect();
    let (mut env_steps, mut episodes) = (0u64, 0u64);
    let (mut window_loss, mut window_updates, mut window_returns, mut window_episodes) = (0.0f64, 0u64, 0.0f64, 0u64);
    let mut mean_return = 0.0f64;
    let report_every = 5_000u64;
    while env_steps < cfg.max_env_steps && !sims.is_empty() {
        let mut sim = sims[episodes as usize % sims.len()].clone();
        let lap = sim.lap_length() as f64;
        sim.place_at(rng.random_range(0.0..lap.max(1e-3)));
        noise.reset();
        let mut obs = sim.observe();
        let mut state = features(vehicle, &obs);
        let mut error = sim.track_position().lateral.abs().hypot(sim.track_position().vertical);
        let mut episode_return = 0.0f64;
        for _ in 0..d.episode_steps.max(1) {
            if env_steps >= cfg.max_env_steps {
                break;
            }
            let raw = trainer.act(&state);
            let eps = noise.sample(&mut rng);
            let action = space.apply(&raw.iter().zip(&eps).map(|(a, n)| a + n).collect::<Vec<_>>());
            let command = Command::from_slice(vehicle, &action).unwrap_or_else(|_| Command::safe(vehicle));
            let info = sim.step(command);
            env_steps += 1;
            let reward = ddpg_reward(vehicle, error, &info, &cfg.reward);
            episode_return += reward;
            error = info.error_m;
            obs = sim.observe();
            let next = features(vehicle, &obs);
            if !buffer.push(&state, &action, reward as f32, &next, info.terminal) {
                tracing::debug!("transition with non-finite values not stored");
            }
            state = next;
            if buffer.len() >= d.warmup_steps.max(d.batch_size) && env_steps % d.steps_per_update.max(1) as u64 == 0 {
                let stats = trainer.update(&buffer.sample(d.batch_size, &mut rng));
                window_loss += stats.critic_loss as f64;
                window_updates += 1;
            }
            if env_steps % report_every == 0 {
                if window_episodes > 0 {
                    mean_return = window_returns / window_episodes as f64;
                }
                metrics.rows.push(MetricsRow {
                    env_steps,
                    updates: trainer.updates(),
                    samples: buffer.len(),
                    loss: (window_loss / window_updates.max(1) as f64) as f32,
                    teacher_value: 0.0,
                    learner_value: mean_return,
                    advantage: 0.0,
                    teacher: -1,
                });
                (window_loss, window_updates, window_returns, window_episodes) = (0.0, 0, 0.0, 0);
                progress(env_steps);
            }
            if info.terminal {
                break;
            }
        }
        episodes += 1;
        window_returns += episode_return;
        window_episodes += 1;
    }
    progress(env_steps);
    DdpgRun { actor: trainer.actor_weights(), metrics, env_steps, updates: trainer.updates(), samples: buffer.len(), episodes }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_draws_have_unit_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let xs: Vec<f64> = (0..20_000).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean} var {var}");
    }
}
