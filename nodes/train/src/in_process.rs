//! OIL's world on in-process simulator copies: s1 is a [`Simulator`] value,
//! a rollout runs on a clone of it (the observe phase's teacher rollouts in
//! parallel, one rayon task each), and a teacher labels the learner's states
//! by shadowing them: reset at s1, fed the learner's observations in order.
//! Laps run over the training tracks in turn.

use crate::workers::shadow;
use crate::world::{Drive, Driver, OilWorld, WorldError};
use oil_core::{BoxedPolicy, Policy};
use oil_learn::MlpPolicy;
use oil_sim::reward::TrajectoryStats;
use oil_sim::rollout::{parallel_rollouts, rollout};
use oil_sim::{SimConfig, SimState, Simulator, Track};

/// Simulator copies in this process.
pub struct InProcessWorld {
    sim_cfg: SimConfig,
    tracks: Vec<Track>,
    teachers: Vec<BoxedPolicy>,
    learner: MlpPolicy,
    /// The state s1 of the current round.
    s1: Option<Simulator>,
    /// Laps started so far (the next lap is on track `laps % tracks`).
    laps: usize,
    /// UAV: a missed gate ends a rollout (see [`Simulator::end_at_missed_gates`]).
    missed_gate_terminal: bool,
}

impl InProcessWorld {
    /// A world of laps over `tracks` with these `teachers`; `learner` drives
    /// until [`OilWorld::set_learner`] gives another network.
    pub fn new(sim_cfg: SimConfig, tracks: Vec<Track>, teachers: Vec<BoxedPolicy>, learner: MlpPolicy) -> InProcessWorld {
        InProcessWorld { sim_cfg, tracks, teachers, learner, s1: None, laps: 0, missed_gate_terminal: false }
    }

    /// The same world where, for the UAV, a gate flown past outside its
    /// opening is terminal in every rollout and in the act phase.
    pub fn with_missed_gates_terminal(mut self, on: bool) -> InProcessWorld {
        self.missed_gate_terminal = on;
        self
    }

    /// The state s1 of the current round (an error before the first round).
    pub fn s1(&self) -> Result<&Simulator, WorldError> {
        self.s1.as_ref().ok_or_else(|| WorldError::Failed("no round begun".into()))
    }
}

impl OilWorld for InProcessWorld {
    fn teachers(&self) -> usize {
        self.teachers.len()
    }

    fn begin_round(&mut self) -> Result<(), WorldError> {
        if self.tracks.is_empty() {
            return Err(WorldError::Failed("no training tracks".into()));
        }
        let lap_over = self.s1.as_ref().is_none_or(|s| s.track_position().progress >= s.lap_length() as f64);
        if lap_over {
            let track = &self.tracks[self.laps % self.tracks.len()];
            self.laps += 1;
            let mut s1 = Simulator::new(track, self.sim_cfg.clone());
            s1.end_at_missed_gates(self.missed_gate_terminal);
            self.s1 = Some(s1);
        }
        Ok(())
    }

    fn set_learner(&mut self, policy: &MlpPolicy, _version: u32) -> Result<(), WorldError> {
        self.learner = policy.clone();
        Ok(())
    }

    fn rollout(&mut self, driver: Driver, steps: usize, label_with: Option<usize>) -> Result<Drive, WorldError> {
        let s1 = self.s1()?;
        let mut policy: BoxedPolicy = match driver {
            Driver::Teacher(k) => self.teachers.get(k).ok_or_else(|| WorldError::Failed(format!("no teacher {k}")))?.boxed_clone(),
            Driver::Learner => Box::new(self.learner.clone()),
        };
        let (r, _) = rollout(s1, policy.as_mut(), steps, label_with.is_some());
        let mut labels = Vec::new();
        if let Some(k) = label_with {
            let mut teacher = self.teachers.get(k).ok_or_else(|| WorldError::Failed(format!("no teacher {k}")))?.boxed_clone();
            let commands = shadow(teacher.as_mut(), &r.observations, s1.dt());
            labels = r.observations.into_iter().zip(commands).collect();
        }
        Ok(Drive { stats: r.stats, labels })
    }

    fn teacher_rollouts(&mut self, steps: usize) -> Result<Vec<TrajectoryStats>, WorldError> {
        let s1 = self.s1()?;
        let mut all: Vec<BoxedPolicy> = self.teachers.iter().map(|t| t.boxed_clone()).collect();
        Ok(parallel_rollouts(s1, &mut all, steps, false).into_iter().map(|r| r.stats).collect())
    }

    fn checkpoint(&self) -> Result<Vec<u8>, WorldError> {
        let kept = (self.laps, self.s1.as_ref().map(|s| s.state()));
        rmp_serde::to_vec(&kept).map_err(|e| WorldError::Failed(format!("keeping s1: {e}")))
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), WorldError> {
        let (laps, state): (usize, Option<SimState>) =
            rmp_serde::from_slice(bytes).map_err(|e| WorldError::Failed(format!("the checkpoint's s1: {e}")))?;
        self.s1 = match state {
            None => None,
            Some(state) => {
                // s1 is on the track of the lap begun last.
                let track = laps.checked_sub(1).and_then(|l| self.tracks.get(l % self.tracks.len().max(1)));
                let track = track.ok_or_else(|| WorldError::Failed(format!("the checkpoint's lap {laps} is on none of the tracks")))?;
                let mut s1 = Simulator::new(track, self.sim_cfg.clone());
                s1.restore(state).map_err(|e| WorldError::Failed(format!("the checkpoint's s1: {e}")))?;
                Some(s1)
            }
        };
        self.laps = laps;
        Ok(())
    }

    fn act(&mut self, steps: usize) -> Result<u64, WorldError> {
        let s1 = self.s1.as_mut().ok_or_else(|| WorldError::Failed("no round begun".into()))?;
        let dt = s1.dt();
        let mut policy = self.learner.clone();
        policy.reset();
        let mut driven = 0;
        for _ in 0..steps {
            let o = s1.observe();
            let a = policy.act(&o, dt);
            let info = s1.step(a);
            driven += 1;
            if info.terminal {
                s1.place_at(s1.track_position().progress);
                break;
            }
        }
        Ok(driven)
    }
}
