//! One rollout as a self-contained job: the snapshot s1 it starts from, who
//! drives, how far, and which teachers label the visited states
//! ([`RolloutJob`]); what comes back ([`RolloutOutcome`]); and the
//! [`RolloutRunner`] that carries a job out on its own simulator, teachers
//! and copy of the learner — in a rollout worker, or in a test. A job holds
//! everything its result depends on, so any runner with the same
//! configuration gives the same outcome, bit for bit.

use oil_core::{BoxedPolicy, Command, Observation, Policy};
use oil_learn::MlpPolicy;
use oil_sim::reward::TrajectoryStats;
use oil_sim::rollout::rollout;
use oil_sim::{SimConfig, SimState, Simulator, Track};
use std::collections::BTreeMap;

/// Who drives a job's rollout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobDriver {
    /// The teacher of this number (1-5, as the parameter file numbers them).
    Teacher(usize),
    /// The learner network of this version (the runner must hold it).
    Learner(u32),
}

/// One rollout to carry out.
#[derive(Clone)]
pub struct RolloutJob {
    /// The job's number; its result carries it back, a job sent again keeps it.
    pub id: u64,
    /// The track s1 is on (a committed track's name).
    pub track: String,
    /// s1 (with whether a missed gate ends the rollout, which the UAV's state holds).
    pub s1: SimState,
    /// Who drives.
    pub driver: JobDriver,
    /// At most this many steps (fewer at a terminal state).
    pub steps: usize,
    /// Teacher numbers whose commands label every visited state, each teacher
    /// restarted at s1 and fed the states in order (empty: no labels, and the
    /// visited states are not sent back).
    pub label_with: Vec<usize>,
}

impl std::fmt::Debug for RolloutJob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // s1 is the simulator's whole state: its track and driver say enough.
        f.debug_struct("RolloutJob")
            .field("id", &self.id)
            .field("track", &self.track)
            .field("driver", &self.driver)
            .field("steps", &self.steps)
            .field("label_with", &self.label_with)
            .finish_non_exhaustive()
    }
}

/// What a rollout gave.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RolloutOutcome {
    /// What the trajectory accumulated.
    pub stats: TrajectoryStats,
    /// The visited states, in order (empty without labellers).
    pub observations: Vec<Observation>,
    /// Per entry of [`RolloutJob::label_with`], that teacher's command for each visited state.
    pub labels: Vec<Vec<Command>>,
}

/// Why a runner did not carry out a job.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The job wants a learner version this runner has not received (yet).
    #[error("learner v{wanted} not received (holding {})", .held.map_or("none".to_string(), |v| format!("v{v}")))]
    ModelNotHeld {
        /// The version the job names.
        wanted: u32,
        /// The version held.
        held: Option<u32>,
    },
    /// A job this runner cannot carry out (unknown track or teacher, a snapshot of another vehicle ...).
    #[error("{0}")]
    Refused(String),
}

/// The commands `teacher` gives on `observations`, restarted first and fed them in order.
pub fn shadow(teacher: &mut dyn Policy, observations: &[Observation], dt: f32) -> Vec<Command> {
    teacher.reset();
    observations.iter().map(|o| teacher.act(o, dt)).collect()
}

/// Carries out jobs: a simulator per track, the teachers by number and the
/// latest learner network.
pub struct RolloutRunner {
    sim_cfg: SimConfig,
    tracks: Vec<Track>,
    teachers: BTreeMap<usize, BoxedPolicy>,
    learner: Option<(u32, MlpPolicy)>,
    /// One simulator per track, made at the first job on it.
    sims: BTreeMap<String, Simulator>,
}

impl RolloutRunner {
    /// A runner on `tracks` with `teachers` (number, teacher).
    pub fn new(sim_cfg: SimConfig, tracks: Vec<Track>, teachers: Vec<(usize, BoxedPolicy)>) -> RolloutRunner {
        RolloutRunner { sim_cfg, tracks, teachers: teachers.into_iter().collect(), learner: None, sims: BTreeMap::new() }
    }

    /// Learner jobs of `version` drive with `policy` from now on.
    pub fn set_learner(&mut self, version: u32, policy: MlpPolicy) {
        self.learner = Some((version, policy));
    }

    /// The learner version held.
    pub fn learner_version(&self) -> Option<u32> {
        self.learner.as_ref().map(|(v, _)| *v)
    }

    /// Carries out `job`.
    pub fn run(&mut self, job: &RolloutJob) -> Result<RolloutOutcome, JobError> {
        let mut driver: BoxedPolicy = match job.driver {
            JobDriver::Teacher(k) => self.teacher(k)?.boxed_clone(),
            JobDriver::Learner(wanted) => match &self.learner {
                Some((v, p)) if *v == wanted => Box::new(p.clone()),
                other => return Err(JobError::ModelNotHeld { wanted, held: other.as_ref().map(|(v, _)| *v) }),
            },
        };
        let mut labellers: Vec<BoxedPolicy> =
            job.label_with.iter().map(|k| self.teacher(*k).map(|t| t.boxed_clone())).collect::<Result<_, _>>()?;
        if !self.sims.contains_key(&job.track) {
            let track = self.tracks.iter().find(|t| t.name() == job.track);
            let track = track.ok_or_else(|| JobError::Refused(format!("no track `{}` here", job.track)))?;
            self.sims.insert(job.track.clone(), Simulator::new(track, self.sim_cfg.clone()));
        }
        let sim = self.sims.get_mut(&job.track).ok_or_else(|| JobError::Refused("no simulator".into()))?;
        sim.restore(job.s1.clone()).map_err(|e| JobError::Refused(format!("s1 on `{}`: {e}", job.track)))?;
        // s1 came from outside: a state the simulator cannot step is this job's error, not the worker's end.
        let ran = oil_core::guard::catch_panic("the rollout", || {
            let (r, _) = rollout(sim, driver.as_mut(), job.steps, !labellers.is_empty());
            let dt = sim.dt();
            let labels = labellers.iter_mut().map(|t| shadow(t.as_mut(), &r.observations, dt)).collect();
            RolloutOutcome { stats: r.stats, observations: r.observations, labels }
        });
        let outcome = ran.map_err(|e| {
            self.sims.remove(&job.track);
            JobError::Refused(e)
        })?;
        // A damaged s1 can also roll out to NaN (oil-fuzz's rollout target, seed 3, input 126570): that is no result.
        if !outcome.stats.is_finite() {
            return Err(JobError::Refused(format!("s1 on `{}` rolls out to non-finite statistics: not a state to go on from", job.track)));
        }
        Ok(outcome)
    }

    fn teacher(&self, k: usize) -> Result<&BoxedPolicy, JobError> {
        self.teachers.get(&k).ok_or_else(|| JobError::Refused(format!("no teacher {k} here")))
    }
}
