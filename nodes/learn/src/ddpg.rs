//! DDPG (Lillicrap et al. 2016), the reinforcement-learning baseline of the
//! paper: a deterministic actor of the same {64, 32, 16} shape as the control
//! network and a critic of the same hidden sizes with one output, Q(s, a),
//! trained from a replay buffer with slowly tracking target networks.
//!
//! The online networks train on burn; the target networks are plain
//! [`MlpWeights`] updated by Polyak averaging, which keeps the bootstrap
//! target out of the autodiff graph. The actor's output is clamped to the
//! vehicle's command ranges inside the graph (the gradient vanishes outside,
//! as with a saturated tanh), so the exported linear network followed by
//! [`oil_core::Command::sanitized`] executes exactly the action the critic
//! was trained on. Commands held fixed (the car's gas, paper: E = 0.5) are
//! baked into the exported actor's last layer.

use crate::mlp::MlpWeights;
use crate::replay::Batch;
use crate::trainer::ControlNet;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use oil_core::VehicleKind;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// DDPG hyperparameters (Lillicrap et al.'s, and the paper's fixed car gas).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdpgConfig {
    /// Adam's step size for the actor.
    pub actor_learning_rate: f64,
    /// Adam's step size for the critic.
    pub critic_learning_rate: f64,
    /// Discount gamma of the bootstrapped target.
    pub discount: f64,
    /// Polyak factor tau of the target networks.
    pub target_mix: f64,
    /// Transitions per update.
    pub batch_size: usize,
    /// Transitions the replay buffer holds (oldest overwritten).
    pub replay_capacity: usize,
    /// Environment steps before the first update.
    pub warmup_steps: usize,
    /// Environment steps per gradient update of both networks.
    pub steps_per_update: usize,
    /// Ornstein-Uhlenbeck exploration noise: mean reversion and scale per step.
    pub noise_theta: f64,
    /// Standard deviation of the exploration noise, in action units.
    pub noise_sigma: f64,
    /// Longest episode before the vehicle is put back at a random place.
    pub episode_steps: usize,
    /// Car: gas held at this value, steering learned (paper: 0.5).
    pub car_fixed_throttle: Option<f32>,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        DdpgConfig {
            actor_learning_rate: 1e-4,
            critic_learning_rate: 1e-3,
            discount: 0.99,
            target_mix: 1e-3,
            batch_size: 64,
            replay_capacity: 200_000,
            warmup_steps: 2_000,
            steps_per_update: 1,
            noise_theta: 0.15,
            noise_sigma: 0.2,
            episode_steps: 1_000,
            car_fixed_throttle: Some(0.5),
        }
    }
}

/// The vehicle's command ranges and the commands held fixed.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpace {
    /// Lowest value of each action component.
    pub low: Vec<f32>,
    /// Highest value of each action component.
    pub high: Vec<f32>,
    /// Some(value) for a command that is not learned.
    pub fixed: Vec<Option<f32>>,
}

impl ActionSpace {
    /// The ranges of [`oil_core::Command`] for `vehicle`, with the car's gas fixed as `cfg` says.
    pub fn for_vehicle(vehicle: VehicleKind, cfg: &DdpgConfig) -> ActionSpace {
        match vehicle {
            VehicleKind::Car => ActionSpace {
                low: vec![-1.0, -1.0],
                high: vec![1.0, 1.0],
                fixed: vec![cfg.car_fixed_throttle.map(|t| t.clamp(-1.0, 1.0)), None],
            },
            VehicleKind::Uav => ActionSpace { low: vec![0.0, -1.0, -1.0, -1.0], high: vec![1.0; 4], fixed: vec![None; 4] },
        }
    }

    /// Number of commands.
    pub fn len(&self) -> usize {
        self.low.len()
    }

    /// True for a vehicle without commands.
    pub fn is_empty(&self) -> bool {
        self.low.is_empty()
    }

    /// `raw` clamped to the ranges, fixed commands set.
    pub fn apply(&self, raw: &[f32]) -> Vec<f32> {
        raw.iter()
            .enumerate()
            .map(|(j, v)| match self.fixed[j] {
                Some(f) => f,
                None => v.clamp(self.low[j], self.high[j]),
            })
            .collect()
    }

    /// Per-column scale and offset mapping [low, high] onto [-1, 1], the
    /// free-column mask and the fixed values, each repeated for `rows` rows.
    fn tensors(&self, rows: usize, device: &Device) -> [Tensor<2>; 4] {
        let n = self.len();
        let rep = |f: &dyn Fn(usize) -> f32| -> Tensor<2> {
            let v: Vec<f32> = (0..rows * n).map(|i| f(i % n)).collect();
            Tensor::from_data(TensorData::new(v, [rows, n]), device)
        };
        [
            rep(&|j| 2.0 / (self.high[j] - self.low[j])),
            rep(&|j| -(self.high[j] + self.low[j]) / (self.high[j] - self.low[j])),
            rep(&|j| if self.fixed[j].is_some() { 0.0 } else { 1.0 }),
            rep(&|j| self.fixed[j].unwrap_or(0.0)),
        ]
    }

    /// [`ActionSpace::apply`] inside the autodiff graph, and the mean squared
    /// excess of the raw output beyond its range (in units of half the range).
    /// The clamp passes no gradient once an output leaves its range, so the
    /// excess is penalised to bring it back, or it would stay stuck there.
    fn apply_tensor(&self, raw: Tensor<2>, device: &Device) -> (Tensor<2>, Tensor<1>) {
        let [rows, _] = raw.dims();
        let [scale, offset, free, fixed] = self.tensors(rows, device);
        let unit = raw * scale.clone() + offset.clone();
        let excess = (unit.clone().abs() - 1.0).clamp_min(0.0) * free.clone();
        let action = (unit.clamp(-1.0, 1.0) - offset) / scale * free + fixed;
        (action, (excess.clone() * excess).mean())
    }
}

/// Moves every parameter of `target` a fraction `tau` towards `online`.
pub fn polyak(target: &mut MlpWeights, online: &MlpWeights, tau: f32) {
    for (t, o) in target.layers.iter_mut().zip(&online.layers) {
        for (tv, ov) in t.weight.iter_mut().chain(t.bias.iter_mut()).zip(o.weight.iter().chain(&o.bias)) {
            *tv += tau * (ov - *tv);
        }
    }
}

/// What one DDPG update measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateStats {
    /// Mean squared TD error of the critic before its step.
    pub critic_loss: f32,
    /// Mean Q(s, mu(s)) over the batch before the actor's step.
    pub q_mean: f32,
}

/// Actor and critic in training, their optimisers and target networks.
pub struct DdpgTrainer {
    actor: Option<ControlNet>,
    critic: Option<ControlNet>,
    actor_optim: ModuleOptimizer,
    critic_optim: ModuleOptimizer,
    actor_target: MlpWeights,
    critic_target: MlpWeights,
    actor_now: MlpWeights,
    space: ActionSpace,
    state_len: usize,
    cfg: DdpgConfig,
    device: Device,
    updates: u64,
}

impl DdpgTrainer {
    /// Fresh networks for `state_len` features and the commands of `space`, seeded by `seed`.
    pub fn new(state_len: usize, space: ActionSpace, cfg: DdpgConfig, seed: u64) -> DdpgTrainer {
        let device = Device::flex().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xDD96_A11C);
        let actor = ControlNet::new(state_len, space.len(), &mut rng, &device);
        let critic = ControlNet::new(state_len + space.len(), 1, &mut rng, &device);
        let actor_now = actor.weights();
        let critic_target = critic.weights();
        DdpgTrainer {
            actor_target: actor_now.clone(),
            actor_now,
            critic_target,
            actor: Some(actor),
            critic: Some(critic),
            actor_optim: AdamConfig::new().init(),
            critic_optim: AdamConfig::new().init(),
            space,
            state_len,
            cfg,
            device,
            updates: 0,
        }
    }

    /// Gradient updates (of both networks) made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The action space.
    pub fn space(&self) -> &ActionSpace {
        &self.space
    }

    /// The actor's action for one feature vector, clamped, without noise.
    pub fn act(&self, state: &[f32]) -> Vec<f32> {
        self.space.apply(&self.actor_now.forward(state))
    }

    fn tensor(&self, data: Vec<f32>, rows: usize, cols: usize) -> Tensor<2> {
        Tensor::from_data(TensorData::new(data, [rows, cols]), &self.device)
    }

    /// One critic step on the TD target and one actor step up the critic's gradient,
    /// then both targets move by tau.
    pub fn update(&mut self, batch: &Batch) -> UpdateStats {
        let rows = batch.len();
        let (n_s, n_a) = (self.state_len, self.space.len());
        if rows == 0 {
            return UpdateStats { critic_loss: 0.0, q_mean: 0.0 };
        }
        // TD target y = r + gamma (1 - done) Q'(s', mu'(s')), outside the graph.
        let gamma = self.cfg.discount as f32;
        let mut y = Vec::with_capacity(rows);
        let mut x2 = Vec::with_capacity(n_s + n_a);
        for i in 0..rows {
            let s2 = &batch.next_states[i * n_s..(i + 1) * n_s];
            x2.clear();
            x2.extend_from_slice(s2);
            x2.extend(self.space.apply(&self.actor_target.forward(s2)));
            let q2 = self.critic_target.forward(&x2)[0];
            y.push(batch.rewards[i] + gamma * (1.0 - batch.dones[i]) * q2);
        }
        let mut sa = Vec::with_capacity(rows * (n_s + n_a));
        for i in 0..rows {
            sa.extend_from_slice(&batch.states[i * n_s..(i + 1) * n_s]);
            sa.extend_from_slice(&batch.actions[i * n_a..(i + 1) * n_a]);
        }
        let (Some(critic), Some(actor)) = (self.critic.take(), self.actor.take()) else {
            return UpdateStats { critic_loss: f32::NAN, q_mean: f32::NAN };
        };
        let q = critic.forward(self.tensor(sa, rows, n_s + n_a), None);
        let diff = q - self.tensor(y, rows, 1);
        let critic_loss = (diff.clone() * diff).mean();
        let critic_loss_value = critic_loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(critic_loss.backward(), &critic);
        let critic = self.critic_optim.step(self.cfg.critic_learning_rate, critic, grads);

        // Actor: maximise Q(s, mu(s)); only the actor's gradients are applied.
        let s = self.tensor(batch.states.clone(), rows, n_s);
        let (a, excess) = self.space.apply_tensor(actor.forward(s.clone(), None), &self.device);
        let q = critic.forward(Tensor::cat(vec![s, a], 1), None);
        let q_mean = q.mean();
        let q_mean_value = q_mean.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads((excess - q_mean).backward(), &actor);
        let actor = self.actor_optim.step(self.cfg.actor_learning_rate, actor, grads);

        self.actor_now = actor.weights();
        let tau = self.cfg.target_mix as f32;
        polyak(&mut self.actor_target, &self.actor_now, tau);
        polyak(&mut self.critic_target, &critic.weights(), tau);
        self.actor = Some(actor);
        self.critic = Some(critic);
        self.updates += 1;
        UpdateStats { critic_loss: critic_loss_value, q_mean: q_mean_value }
    }

    /// The actor as a plain MLP whose output, clamped by `Command::sanitized`,
    /// is the executed action: fixed commands become a constant output.
    pub fn actor_weights(&self) -> MlpWeights {
        let mut w = self.actor_now.clone();
        if let Some(last) = w.layers.last_mut() {
            for (j, fixed) in self.space.fixed.iter().enumerate() {
                if let Some(v) = fixed {
                    for i in 0..last.inputs {
                        last.weight[i * last.outputs + j] = 0.0;
                    }
                    last.bias[j] = *v;
                }
            }
        }
        w
    }

    /// The online critic as a plain MLP (inputs: features then action).
    pub fn critic_weights(&self) -> MlpWeights {
        self.critic.as_ref().map(|c| c.weights()).unwrap_or(MlpWeights { layers: Vec::new() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::ReplayBuffer;
    use rand::Rng;

    #[test]
    fn action_space_clamps_and_fixes() {
        let car = ActionSpace::for_vehicle(VehicleKind::Car, &DdpgConfig::default());
        assert_eq!(car.apply(&[-3.0, 2.0]), vec![0.5, 1.0]);
        let uav = ActionSpace::for_vehicle(VehicleKind::Uav, &DdpgConfig::default());
        assert_eq!(uav.apply(&[-0.5, 0.3, -2.0, 0.9]), vec![0.0, 0.3, -1.0, 0.9]);
        // The same inside the graph.
        let device = Device::flex();
        let raw = Tensor::<2>::from_data(TensorData::new(vec![-0.5f32, 0.3, -2.0, 0.9, 1.7, -0.2, 0.1, 5.0], [2, 4]), &device);
        let got = uav.apply_tensor(raw, &device).0.into_data().try_to_vec::<f32>().unwrap();
        let want = [uav.apply(&[-0.5, 0.3, -2.0, 0.9]), uav.apply(&[1.7, -0.2, 0.1, 5.0])].concat();
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-6, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn polyak_moves_a_fraction() {
        let mut t = MlpWeights { layers: vec![crate::mlp::Dense { inputs: 1, outputs: 1, weight: vec![0.0], bias: vec![1.0] }] };
        let o = MlpWeights { layers: vec![crate::mlp::Dense { inputs: 1, outputs: 1, weight: vec![10.0], bias: vec![-1.0] }] };
        polyak(&mut t, &o, 0.1);
        assert!((t.layers[0].weight[0] - 1.0).abs() < 1e-6 && (t.layers[0].bias[0] - 0.8).abs() < 1e-6);
    }

    /// A one-step bandit: reward = -(a - 0.6)^2 whatever the state; the actor
    /// must learn a ≈ 0.6 through the critic alone.
    #[test]
    fn learns_a_bandit_through_the_critic() {
        let cfg = DdpgConfig { actor_learning_rate: 1e-3, critic_learning_rate: 3e-3, target_mix: 0.05, ..DdpgConfig::default() };
        let space = ActionSpace { low: vec![-1.0], high: vec![1.0], fixed: vec![None] };
        let mut trainer = DdpgTrainer::new(2, space, cfg, 7);
        let mut buffer = ReplayBuffer::new(2, 1, 10_000);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..4000 {
            let s = [rng.random_range(-1.0..1.0f32), rng.random_range(-1.0..1.0f32)];
            let a = rng.random_range(-1.0..1.0f32);
            buffer.push(&s, &[a], -(a - 0.6) * (a - 0.6), &s, true);
        }
        for _ in 0..1500 {
            let b = buffer.sample(64, &mut rng);
            trainer.update(&b);
        }
        let a = trainer.act(&[0.2, -0.3])[0];
        assert!((a - 0.6).abs() < 0.15, "actor gives {a}, the best action is 0.6");
        assert_eq!(trainer.updates(), 1500);
    }

    #[test]
    fn exported_actor_bakes_the_fixed_gas() {
        let trainer = DdpgTrainer::new(13, ActionSpace::for_vehicle(VehicleKind::Car, &DdpgConfig::default()), DdpgConfig::default(), 3);
        let w = trainer.actor_weights();
        w.validate().unwrap();
        let x: Vec<f32> = (0..13).map(|i| i as f32 * 0.1 - 0.5).collect();
        let out = w.forward(&x);
        assert_eq!(out[0], 0.5);
        assert_eq!(trainer.act(&x)[1], out[1].clamp(-1.0, 1.0));
    }
}
