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
//! The algorithm is written once against [`OilWorld`]: it runs on in-process
//! simulator copies ([`InProcessWorld`]) and over a ROS 2 graph alike.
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
use crate::in_process::InProcessWorld;
use crate::learner::Learner;
use crate::progress::{Metrics, MetricsRow};
use crate::world::{Driver, OilWorld, WorldError};
use oil_core::{BoxedPolicy, Observation as Obs, Policy, VehicleKind};
use oil_sim::reward::{oil_return, RewardConfig, TrajectoryStats};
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

/// The phase an [`OilRun`] just finished, for a progress display or a status topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Teachers and learner rolled out from s1; t* chosen.
    Observe,
    /// The learner trained on t*'s labels.
    Rehearse,
    /// The learner drove the next stretch.
    Act,
}

impl Phase {
    /// "observe", "rehearse" or "act".
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Observe => "observe",
            Phase::Rehearse => "rehearse",
            Phase::Act => "act",
        }
    }
}

/// What a run reports after each phase.
#[derive(Debug, Clone, Copy)]
pub struct PhaseReport<'a> {
    /// Which phase.
    pub phase: Phase,
    /// Environment steps used so far.
    pub env_steps: u64,
    /// Observation round, from 1.
    pub round: u64,
    /// V of each teacher from this round's s1.
    pub teacher_values: &'a [f64],
    /// Index of t*.
    pub selected: usize,
    /// V of the learner's latest rollout from s1.
    pub learner_value: f64,
    /// Version of the learner's network (1 = the initial one).
    pub model_version: u32,
}

impl PhaseReport<'_> {
    /// A = V(learner) - V(t*).
    pub fn advantage(&self) -> f64 {
        self.learner_value - self.teacher_values[self.selected]
    }
}

/// A running OIL training, on any [`OilWorld`].
pub struct OilRun {
    /// The configuration it runs with.
    pub cfg: RunConfig,
    /// The network being trained and its dataset.
    pub learner: Learner,
    /// Environment steps used so far.
    pub env_steps: u64,
    /// One row per phase, for learning curves.
    pub metrics: Metrics,
    /// Times each teacher was chosen as t*.
    pub chosen: Vec<u64>,
    /// Observation rounds run so far.
    pub rounds: u64,
    /// V of each teacher in the latest observe phase.
    pub last_teacher_values: Vec<f64>,
    /// Networks handed to the world so far (the initial one is 1).
    pub model_version: u32,
    /// Where the rollouts happen (the checkpoint keeps and restores its state).
    pub(crate) world: Box<dyn OilWorld>,
}

impl OilRun {
    /// A run learning from `teachers` on in-process copies of the simulator, lap after lap over `tracks`.
    pub fn new(vehicle: VehicleKind, cfg: RunConfig, sim_cfg: SimConfig, tracks: Vec<Track>, teachers: Vec<BoxedPolicy>) -> OilRun {
        OilRun::around_local_world(vehicle, cfg, sim_cfg, tracks, teachers, |world| Box::new(world))
    }

    /// A run whose s1 and laps live in process as in [`OilRun::new`], in the
    /// world `wrap` makes around that one (rollout workers: `workers::WorkerWorld`).
    pub fn around_local_world(
        vehicle: VehicleKind,
        cfg: RunConfig,
        sim_cfg: SimConfig,
        tracks: Vec<Track>,
        teachers: Vec<BoxedPolicy>,
        wrap: impl FnOnce(InProcessWorld) -> Box<dyn OilWorld>,
    ) -> OilRun {
        let learner = Learner::new(vehicle, cfg.train.clone());
        let world =
            InProcessWorld::new(sim_cfg, tracks, teachers, learner.policy()).with_missed_gates_terminal(cfg.oil.missed_gate_terminal);
        OilRun::on(learner, cfg, wrap(world))
    }

    /// A run in `world` (whose teachers it learns from).
    pub fn with_world(vehicle: VehicleKind, cfg: RunConfig, world: Box<dyn OilWorld>) -> OilRun {
        OilRun::on(Learner::new(vehicle, cfg.train.clone()), cfg, world)
    }

    fn on(learner: Learner, cfg: RunConfig, world: Box<dyn OilWorld>) -> OilRun {
        let chosen = vec![0; world.teachers()];
        OilRun {
            cfg,
            learner,
            env_steps: 0,
            metrics: Metrics::default(),
            chosen,
            rounds: 0,
            last_teacher_values: Vec::new(),
            model_version: 0,
            world,
        }
    }

    /// Runs until the step budget is spent; `progress` hears of every phase.
    pub fn run(&mut self, progress: &mut dyn FnMut(&PhaseReport)) -> Result<(), WorldError> {
        self.run_until(self.cfg.max_env_steps, progress)
    }

    /// Runs observation rounds until `limit` environment steps (at most the
    /// budget) are used; a later call continues where this one stopped, so
    /// running in pieces gives the same training as running at once.
    pub fn run_until(&mut self, limit: u64, progress: &mut dyn FnMut(&PhaseReport)) -> Result<(), WorldError> {
        let limit = limit.min(self.cfg.max_env_steps);
        if self.model_version == 0 && self.env_steps < limit {
            self.model_version = 1;
            self.world.set_learner(&self.learner.policy(), 1)?;
        }
        while self.env_steps < limit {
            self.round(progress)?;
        }
        Ok(())
    }

    /// One observation round from s1: observe, rehearse while needed, act J
    /// steps (which moves s1 on).
    fn round(&mut self, progress: &mut dyn FnMut(&PhaseReport)) -> Result<(), WorldError> {
        let c = self.cfg.oil.clone();
        let vehicle = self.learner.vehicle;
        let reward = self.cfg.reward.clone();
        self.world.begin_round()?;
        // The learner's rollout measures A and, labelled by t*, is what a rehearsal trains on.
        let choose = |stats: &[TrajectoryStats]| best_index(&stats.iter().map(|s| oil_return(vehicle, s, &reward)).collect::<Vec<_>>());
        let (teacher_stats, best, mut drive) = self.world.observe(c.rollout_steps, &choose)?;
        let teacher_values: Vec<f64> = teacher_stats.iter().map(|s| oil_return(vehicle, s, &reward)).collect();
        self.env_steps += teacher_stats.iter().map(|s| s.steps as u64).sum::<u64>() + drive.stats.steps as u64;
        let mut learner_value = oil_return(vehicle, &drive.stats, &reward);
        self.rounds += 1;
        self.last_teacher_values = teacher_values.clone();
        self.chosen[best] += 1;
        let teacher_values = &teacher_values;
        let report = |run: &OilRun, phase: Phase, learner_value: f64| PhaseReport {
            phase,
            env_steps: run.env_steps,
            round: run.rounds,
            teacher_values,
            selected: best,
            learner_value,
            model_version: run.model_version,
        };
        progress(&report(self, Phase::Observe, learner_value));
        let v_star = teacher_values[best];
        let eps = epsilon(v_star, teacher_values.len(), c.eps_fraction);
        let mut rehearsals = 0;
        while learner_value - v_star < eps && rehearsals < c.max_rehearsals && self.env_steps < self.cfg.max_env_steps {
            for (o, a) in &drive.labels {
                self.learner.label(o, a);
            }
            let loss = self.learner.train(c.updates_per_rehearsal);
            self.model_version += 1;
            self.world.set_learner(&self.learner.policy(), self.model_version)?;
            drive = self.world.rollout(Driver::Learner, c.rollout_steps, Some(best))?;
            self.env_steps += drive.stats.steps as u64;
            learner_value = oil_return(vehicle, &drive.stats, &reward);
            rehearsals += 1;
            self.record(v_star, learner_value, best, loss);
            progress(&report(self, Phase::Rehearse, learner_value));
        }
        if rehearsals == 0 {
            self.record(v_star, learner_value, best, f32::NAN);
        }
        // Act: the learner drives J steps to the next s1.
        self.env_steps += self.world.act(c.act_steps)?;
        progress(&report(self, Phase::Act, learner_value));
        Ok(())
    }

    fn record(&mut self, teacher_value: f64, learner_value: f64, best: usize, loss: f32) {
        self.metrics.rows.push(MetricsRow {
            env_steps: self.env_steps,
            updates: self.learner.trainer.updates(),
            samples: self.learner.data.len(),
            loss,
            teacher_value,
            learner_value,
            advantage: learner_value - teacher_value,
            teacher: best as i32,
        });
    }
}
