//! Where OIL's rollouts happen. [`OilWorld`] is everything Algorithm 1 asks
//! of its environment — keep a state s1, let a teacher or the learner drive
//! N steps from it, label what the learner saw with a teacher's commands,
//! act — so that one implementation of the algorithm ([`crate::OilRun`])
//! runs on in-process simulator copies ([`crate::InProcessWorld`], fast
//! training) and over a ROS 2 graph (the supervisor node's world, where the
//! simulator, the teachers and the control node are other processes).

use oil_core::{Command, Observation};
use oil_learn::MlpPolicy;
use oil_sim::reward::TrajectoryStats;

/// Who drives a rollout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driver {
    /// Teacher number `k` (0-based, in the run's teacher order).
    Teacher(usize),
    /// The network being trained.
    Learner,
}

/// One rollout's outcome.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drive {
    /// What the trajectory accumulated (its return is computed from this).
    pub stats: TrajectoryStats,
    /// With a labelling teacher: every state the driver visited, in order,
    /// with that teacher's command for it (the teacher restarted at s1 and
    /// saw exactly these states).
    pub labels: Vec<(Observation, Command)>,
}

/// Why a world could not go on.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A shutdown was requested.
    #[error("stopped")]
    Stopped,
    /// The world failed (a node did not answer, a request was refused ...).
    #[error("{0}")]
    Failed(String),
}

/// OIL's environment: one state s1 at a time, and rollouts from it.
pub trait OilWorld {
    /// Number of teachers.
    fn teachers(&self) -> usize;

    /// Starts an observation round: keeps s1 when its lap is not over, else
    /// puts s1 at the start of the next training track.
    fn begin_round(&mut self) -> Result<(), WorldError>;

    /// The learner's network changed: rollouts by [`Driver::Learner`] use
    /// `policy` (the `version`-th network) from now on.
    fn set_learner(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError>;

    /// `driver` drives up to `steps` steps from s1, stopping at a terminal
    /// state; s1 itself stays. With `label_with`, that teacher's commands on
    /// the visited states come back in [`Drive::labels`].
    fn rollout(&mut self, driver: Driver, steps: usize, label_with: Option<usize>) -> Result<Drive, WorldError>;

    /// Every teacher's rollout from s1 (the observe phase), in teacher order.
    /// The default runs them one after another; a world may run them at once.
    fn teacher_rollouts(&mut self, steps: usize) -> Result<Vec<TrajectoryStats>, WorldError> {
        (0..self.teachers()).map(|k| self.rollout(Driver::Teacher(k), steps, None).map(|d| d.stats)).collect()
    }

    /// The observe phase: every teacher's rollout from s1 (in teacher order),
    /// t* = `choose` of their trajectories, and the learner's rollout from s1
    /// labelled by t*. The default runs the teachers, then the learner; a
    /// world may run all of them at once.
    fn observe(
        &mut self,
        steps: usize,
        choose: &dyn Fn(&[TrajectoryStats]) -> usize,
    ) -> Result<(Vec<TrajectoryStats>, usize, Drive), WorldError> {
        let teachers = self.teacher_rollouts(steps)?;
        let best = choose(&teachers);
        let learner = self.rollout(Driver::Learner, steps, Some(best))?;
        Ok((teachers, best, learner))
    }

    /// The learner drives up to `steps` steps from s1 and the state reached
    /// is the new s1; a terminal state puts the vehicle back on the track
    /// where it left and ends the phase. Returns the steps driven.
    fn act(&mut self, steps: usize) -> Result<u64, WorldError>;

    /// The world's own state between rounds (s1 and where the laps stand),
    /// for a checkpoint. The default refuses: a world whose state lives
    /// elsewhere (another process's simulator) cannot keep it.
    fn checkpoint(&self) -> Result<Vec<u8>, WorldError> {
        Err(WorldError::Failed("this world's state lives outside this process: it cannot be checkpointed".into()))
    }

    /// Takes back what [`OilWorld::checkpoint`] gave.
    fn restore(&mut self, _bytes: &[u8]) -> Result<(), WorldError> {
        Err(WorldError::Failed("this world cannot be restored from a checkpoint".into()))
    }
}
