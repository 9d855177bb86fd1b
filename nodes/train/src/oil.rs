//! OIL, Algorithm 1 of the paper: observe, rehearse, act.
//!
//! * **Observe**: from the current state s1 every teacher and the learner drive
//!   N steps (in parallel, each from its own copy of the snapshot); each
//!   trajectory's return R(tau) is its value V.
//! * **Choose** t* = argmax V over the teachers; the advantage is
//!   A = V(learner) - V(t*).
//! * **Rehearse** while A < eps and fewer than I episodes: label every state
//!   the learner visited from s1 with t*'s action, aggregate into D, train,
//!   and roll the updated learner out from s1 again to re-estimate A.
//! * **Act**: the learner drives J steps; the state reached is the next s1.
//!
//! Choices where the pseudo-code leaves room, made here:
//! * The outer loop runs lap after lap over the training tracks in turn until
//!   the environment-step budget is spent; a lap ends at the finish line.
//! * The learner rollout that measures A is also the one whose states get
//!   labelled, so each rehearse episode costs one rollout, not two.
//! * t* labels the learner's states by "shadowing" them: reset at s1, it is
//!   fed the learner's observations in order, so its PID state follows them.
//! * eps = -eps_fraction * |V(t*)| with several teachers, 0 with one: the
//!   learner may stay within 10% of the best teacher whichever sign V has.
//! * If the learner leaves the road while acting it is put back on the
//!   centre line where it left, like the protocol's reset.
//! * Environment steps count every simulated step: all rollouts and acting.

use crate::baselines::best_index;
use crate::config::RunConfig;
use crate::learner::Learner;
use crate::progress::{Metrics, MetricsRow};
use oil_core::{BoxedPolicy, Observation as Obs, Policy, VehicleKind};
use oil_sim::reward::{oil_return, RewardConfig};
use oil_sim::rollout::{parallel_rollouts, rollout, Rollout};
use oil_sim::{SimConfig, Simulator, Track};

/// The result of one observe phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// V of each teacher from s1.
    pub teacher_values: Vec<f64>,
    /// V of the learner from s1.
    pub learner_value: f64,
    /// Index of t*.
    pub best: usize,
    /// The learner's rollout, observations recorded (to be labelled).
    pub learner_rollout: Rollout,
    /// Environment steps this phase used.
    pub steps: u64,
}

impl Observation {
    /// A = V(learner) - V(t*).
    pub fn advantage(&self) -> f64 {
        self.learner_value - self.teacher_values[self.best]
    }
}

/// The threshold eps of the rehearse loop.
pub fn epsilon(teacher_value: f64, teachers: usize, eps_fraction: f64) -> f64 {
    if teachers > 1 {
        -eps_fraction * teacher_value.abs()
    } else {
        0.0
    }
}

/// The observe phase: N-step rollouts of every teacher and of `learner` from `s1`.
pub fn observe(s1: &Simulator, teachers: &mut [BoxedPolicy], learner: &dyn Policy, n: usize, reward: &RewardConfig) -> Observation {
    let vehicle = s1.vehicle();
    let mut all: Vec<BoxedPolicy> = teachers.iter().map(|t| t.boxed_clone()).collect();
    all.push(learner.boxed_clone());
    let k = teachers.len();
    let mut rollouts = parallel_rollouts(s1, &mut all[..k], n, false);
    let (learner_rollout, _) = rollout(s1, all[k].as_mut(), n, true);
    let steps = rollouts.iter().map(|r| r.stats.steps as u64).sum::<u64>() + learner_rollout.stats.steps as u64;
    let teacher_values: Vec<f64> = rollouts.drain(..).map(|r| oil_return(vehicle, &r.stats, reward)).collect();
    let best = best_index(&teacher_values);
    let learner_value = oil_return(vehicle, &learner_rollout.stats, reward);
    Observation { teacher_values, learner_value, best, learner_rollout, steps }
}

/// Labels the learner's observations with `teacher`'s actions, shadowing them in order.
pub fn shadow_labels(teacher: &mut dyn Policy, observations: &[Obs], dt: f32, learner: &mut Learner) {
    teacher.reset();
    for o in observations {
        let a = teacher.act(o, dt);
        learner.label(o, &a);
    }
}

/// A running OIL training.
pub struct OilRun {
    pub cfg: RunConfig,
    pub sim_cfg: SimConfig,
    pub tracks: Vec<Track>,
    pub teachers: Vec<BoxedPolicy>,
    pub learner: Learner,
    pub env_steps: u64,
    pub metrics: Metrics,
    /// Times each teacher was chosen as t*.
    pub chosen: Vec<u64>,
    /// Observation rounds run so far.
    pub rounds: u64,
    /// V of each teacher in the latest observe phase.
    pub last_teacher_values: Vec<f64>,
    /// The state s1 of the next observation round, on the current lap.
    s1: Option<Simulator>,
    /// Laps started so far (the next lap is on track `laps % tracks`).
    laps: usize,
}

impl OilRun {
    /// A run learning from `teachers` on `tracks`.
    pub fn new(vehicle: VehicleKind, cfg: RunConfig, sim_cfg: SimConfig, tracks: Vec<Track>, teachers: Vec<BoxedPolicy>) -> OilRun {
        let learner = Learner::new(vehicle, cfg.train.clone());
        let chosen = vec![0; teachers.len()];
        OilRun {
            cfg,
            sim_cfg,
            tracks,
            teachers,
            learner,
            env_steps: 0,
            metrics: Metrics::default(),
            chosen,
            rounds: 0,
            last_teacher_values: Vec::new(),
            s1: None,
            laps: 0,
        }
    }

    /// Runs until the step budget is spent; `progress` is told the steps used after every phase.
    pub fn run(&mut self, progress: &mut dyn FnMut(u64)) {
        self.run_until(self.cfg.max_env_steps, progress);
    }

    /// Runs observation rounds until `limit` environment steps (at most the
    /// budget) are used; a later call continues where this one stopped, so
    /// running in pieces gives the same training as running at once.
    pub fn run_until(&mut self, limit: u64, progress: &mut dyn FnMut(u64)) {
        let limit = limit.min(self.cfg.max_env_steps);
        while self.env_steps < limit && !self.tracks.is_empty() {
            let mut s1 = match self.s1.take() {
                Some(s) if s.track_position().progress < s.lap_length() as f64 => s,
                _ => {
                    let track = &self.tracks[self.laps % self.tracks.len()];
                    self.laps += 1;
                    Simulator::new(track, self.sim_cfg.clone())
                }
            };
            self.round(&mut s1, progress);
            self.s1 = Some(s1);
        }
    }

    /// One observation round from `s1`: observe, rehearse while needed, act J
    /// steps (which moves `s1` on).
    fn round(&mut self, s1: &mut Simulator, progress: &mut dyn FnMut(u64)) {
        let dt = s1.dt();
        let c = self.cfg.oil.clone();
        let learner_policy = self.learner.policy();
        let mut obs = observe(s1, &mut self.teachers, &learner_policy, c.rollout_steps, &self.cfg.reward);
        self.env_steps += obs.steps;
        self.rounds += 1;
        self.last_teacher_values = obs.teacher_values.clone();
        let best = obs.best;
        self.chosen[best] += 1;
        let v_star = obs.teacher_values[best];
        let eps = epsilon(v_star, self.teachers.len(), c.eps_fraction);
        let mut rehearsals = 0;
        while obs.advantage() < eps && rehearsals < c.max_rehearsals && self.env_steps < self.cfg.max_env_steps {
            let mut teacher = self.teachers[best].boxed_clone();
            shadow_labels(teacher.as_mut(), &obs.learner_rollout.observations, dt, &mut self.learner);
            let loss = self.learner.train(c.updates_per_rehearsal);
            let mut policy = self.learner.policy();
            let (r, _) = rollout(s1, &mut policy, c.rollout_steps, true);
            self.env_steps += r.stats.steps as u64;
            obs.learner_value = oil_return(s1.vehicle(), &r.stats, &self.cfg.reward);
            obs.learner_rollout = r;
            rehearsals += 1;
            self.record(&obs, loss);
            progress(self.env_steps);
        }
        if rehearsals == 0 {
            self.record(&obs, f32::NAN);
        }
        // Act: the learner drives J steps to the next s1.
        let mut policy = self.learner.policy();
        policy.reset();
        for _ in 0..c.act_steps {
            let o = s1.observe();
            let a = policy.act(&o, dt);
            let info = s1.step(a);
            self.env_steps += 1;
            if info.terminal {
                s1.place_at(s1.track_position().progress);
                break;
            }
        }
        progress(self.env_steps);
    }

    fn record(&mut self, obs: &Observation, loss: f32) {
        self.metrics.rows.push(MetricsRow {
            env_steps: self.env_steps,
            updates: self.learner.trainer.updates(),
            samples: self.learner.data.len(),
            loss,
            teacher_value: obs.teacher_values[obs.best],
            learner_value: obs.learner_value,
            advantage: obs.advantage(),
            teacher: obs.best as i32,
        });
    }
}
