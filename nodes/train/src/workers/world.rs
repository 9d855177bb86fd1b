//! OIL's world on rollout workers: [`WorkerWorld`] keeps s1, the laps and the
//! act phase on the supervisor's own simulator (an [`InProcessWorld`], so a
//! run checkpoints as in process) and sends every rollout to the workers as
//! a [`RolloutJob`] through a [`WorkerTransport`] (DDS in the supervisor
//! node, an in-memory one in tests). An observe phase is six jobs at once —
//! the learner's, labelled by every teacher since t* is known only when the
//! teachers' returns are, and every teacher's — spread over the workers by the
//! [`Dispatcher`]. Rollouts are deterministic from their snapshot, so the
//! run trains exactly as in process, whichever worker ran what.

use super::dispatch::{Answer, DispatchConfig, DispatchCounts, Dispatcher};
use super::job::{JobDriver, JobError, RolloutJob, RolloutOutcome};
use crate::in_process::InProcessWorld;
use crate::world::{Drive, Driver, OilWorld, WorldError};
use oil_core::VehicleKind;
use oil_learn::MlpPolicy;
use oil_sim::reward::TrajectoryStats;
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// A worker's announcement (also its heartbeat).
#[derive(Debug, Clone, PartialEq)]
pub struct Announcement {
    /// Its name, unique in the graph.
    pub worker: String,
    /// The vehicle it simulates.
    pub vehicle: VehicleKind,
    /// A digest of its simulator and teacher configuration: a worker whose
    /// digest differs from the supervisor's would roll out another world.
    pub config_digest: u64,
}

/// What reaches the supervisor from the workers.
#[derive(Debug, Clone, PartialEq)]
pub enum WorkerMessage {
    /// A worker is there.
    Announce(Announcement),
    /// A job's result.
    Result {
        /// Who ran it.
        worker: String,
        /// The job's number.
        job: u64,
        /// The outcome, or why there is none.
        outcome: Result<RolloutOutcome, JobError>,
    },
}

/// How the supervisor reaches its workers.
pub trait WorkerTransport {
    /// Hands learner network `version` to every worker, present and future.
    fn publish_model(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError>;
    /// Sends `job` to `worker`.
    fn send(&mut self, worker: &str, job: &RolloutJob) -> Result<(), WorldError>;
    /// What arrived; waits until something does or `until`.
    fn receive(&mut self, until: Instant) -> Result<Vec<WorkerMessage>, WorldError>;
}

/// Who takes part.
#[derive(Debug, Clone)]
pub struct WorkerPlan {
    /// The vehicle.
    pub vehicle: VehicleKind,
    /// The run's teachers by number (1-5), in the run's order.
    pub teacher_ids: Vec<usize>,
    /// The supervisor's own configuration digest (see [`Announcement::config_digest`]).
    pub config_digest: u64,
    /// Timeouts and jobs per worker.
    pub dispatch: DispatchConfig,
    /// How long to go on without any worker before the run fails.
    pub alone_timeout: Duration,
}

/// What the world did, for the supervisor's summary.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct WorkerCounts {
    /// The dispatcher's counts.
    pub dispatch: DispatchCounts,
    /// Environment steps the workers simulated (accepted results only).
    pub worker_steps: u64,
    /// Every worker that took part.
    pub workers: BTreeSet<String>,
    /// Workers ignored for another vehicle or configuration.
    pub ignored: BTreeSet<String>,
    /// Seconds spent waiting for results.
    pub wait_s: f64,
}

/// See the module doc.
pub struct WorkerWorld<T: WorkerTransport> {
    local: InProcessWorld,
    plan: WorkerPlan,
    transport: T,
    dispatcher: Dispatcher,
    next_job: u64,
    version: u32,
    counts: Rc<RefCell<WorkerCounts>>,
    /// A job that failed every time it was sent: the run stops with it.
    failure: Option<String>,
}

impl<T: WorkerTransport> WorkerWorld<T> {
    /// Rollouts on the workers `transport` reaches, s1 kept in `local`
    /// (whose teachers are the plan's, in order); what it does is counted in `counts`.
    pub fn new(local: InProcessWorld, plan: WorkerPlan, transport: T, counts: Rc<RefCell<WorkerCounts>>) -> WorkerWorld<T> {
        let dispatcher = Dispatcher::new(plan.dispatch);
        WorkerWorld { local, plan, transport, dispatcher, next_job: 1, version: 0, counts, failure: None }
    }

    /// Listens until `n` workers of this run's configuration are there (or fails after `timeout`).
    pub fn wait_for_workers(&mut self, n: usize, timeout: Duration) -> Result<(), WorldError> {
        let start = Instant::now();
        while self.dispatcher.workers().count() < n {
            if start.elapsed() > timeout {
                let seen = self.dispatcher.workers().count();
                return Err(WorldError::Failed(format!("{seen} of {n} rollout workers within {:.1} s", timeout.as_secs_f64())));
            }
            for message in self.transport.receive(Instant::now() + Duration::from_millis(100))? {
                self.handle(message);
            }
        }
        Ok(())
    }

    fn job(&mut self, driver: Driver, steps: usize, label_with: Vec<usize>) -> Result<RolloutJob, WorldError> {
        let s1 = self.local.s1()?;
        let driver = match driver {
            Driver::Teacher(k) => JobDriver::Teacher(self.teacher_number(k)?),
            Driver::Learner => JobDriver::Learner(self.version),
        };
        let id = self.next_job;
        self.next_job += 1;
        Ok(RolloutJob { id, track: s1.track_name().to_string(), s1: s1.state(), driver, steps, label_with })
    }

    /// One job per teacher, in the run's order.
    fn teacher_jobs(&mut self, steps: usize) -> Result<Vec<RolloutJob>, WorldError> {
        (0..self.teachers()).map(|k| self.job(Driver::Teacher(k), steps, Vec::new())).collect()
    }

    fn teacher_number(&self, k: usize) -> Result<usize, WorldError> {
        self.plan.teacher_ids.get(k).copied().ok_or_else(|| WorldError::Failed(format!("no teacher {k}")))
    }

    /// Carries out `jobs` on the workers; their outcomes in the same order.
    fn run_jobs(&mut self, jobs: Vec<RolloutJob>) -> Result<Vec<RolloutOutcome>, WorldError> {
        let ids: Vec<u64> = jobs.iter().map(|j| j.id).collect();
        for job in jobs {
            self.dispatcher.submit(job);
        }
        let started = Instant::now();
        let mut alone_since = None;
        loop {
            if let Some(failure) = self.failure.take() {
                return Err(WorldError::Failed(failure));
            }
            let now = Instant::now();
            for (worker, job) in self.dispatcher.sends(now).map_err(|e| WorldError::Failed(e.to_string()))? {
                self.transport.send(&worker, &job)?;
            }
            if ids.iter().all(|id| self.dispatcher.is_done(*id)) {
                break;
            }
            if self.dispatcher.workers().next().is_none() {
                let since = *alone_since.get_or_insert(now);
                if now.duration_since(since) > self.plan.alone_timeout {
                    return Err(WorldError::Failed(format!(
                        "no rollout worker for {:.1} s (start `oil node rollout_worker`; a {} worker with the supervisor's parameter file)",
                        self.plan.alone_timeout.as_secs_f64(),
                        self.plan.vehicle
                    )));
                }
            } else {
                alone_since = None;
            }
            // Wake for the next timeout, and at least every 100 ms (workers without work come and go).
            let poll = now + Duration::from_millis(100);
            let until = self.dispatcher.wake_at().map_or(poll, |t| t.clamp(now, poll));
            for message in self.transport.receive(until)? {
                self.handle(message);
            }
        }
        let mut counts = self.counts.borrow_mut();
        counts.wait_s += started.elapsed().as_secs_f64();
        counts.dispatch = self.dispatcher.counts().clone();
        drop(counts);
        ids.iter()
            .map(|id| self.dispatcher.take(*id).ok_or_else(|| WorldError::Failed(format!("rollout job {id} has no result"))))
            .collect()
    }

    fn handle(&mut self, message: WorkerMessage) {
        let now = Instant::now();
        match message {
            WorkerMessage::Announce(a) => {
                if a.vehicle != self.plan.vehicle || a.config_digest != self.plan.config_digest {
                    if self.counts.borrow_mut().ignored.insert(a.worker.clone()) {
                        tracing::warn!(worker = %a.worker, vehicle = %a.vehicle, digest = a.config_digest, ours = self.plan.config_digest,
                            "rollout worker ignored: another vehicle or another simulator/teacher configuration than the supervisor's");
                    }
                    return;
                }
                self.counts.borrow_mut().workers.insert(a.worker.clone());
                self.dispatcher.seen(&a.worker, now);
            }
            WorkerMessage::Result { worker, job, outcome } => {
                if self.counts.borrow().ignored.contains(&worker) {
                    return;
                }
                let steps = outcome.as_ref().map(|o| o.stats.steps as u64).unwrap_or(0);
                match self.dispatcher.answer(&worker, job, outcome, now) {
                    Ok(Answer::Accepted) => self.counts.borrow_mut().worker_steps += steps,
                    Ok(Answer::Duplicate | Answer::Refused(_)) => {}
                    // The job has failed every time it was sent: the run stops with it.
                    Err(e) => self.failure = Some(e.to_string()),
                }
            }
        }
    }
}

/// A learner outcome as a [`Drive`] labelled by its `k`-th labeller.
fn drive(outcome: RolloutOutcome, k: Option<usize>) -> Result<Drive, WorldError> {
    let labels = match k {
        // A rollout of no steps has no states to label.
        None => Vec::new(),
        Some(_) if outcome.observations.is_empty() && outcome.stats.steps == 0 => Vec::new(),
        Some(k) => {
            let commands =
                outcome.labels.into_iter().nth(k).ok_or_else(|| WorldError::Failed(format!("a result without label set {k}")))?;
            if commands.len() != outcome.observations.len() {
                return Err(WorldError::Failed(format!("{} labels for {} states", commands.len(), outcome.observations.len())));
            }
            outcome.observations.into_iter().zip(commands).collect()
        }
    };
    Ok(Drive { stats: outcome.stats, labels })
}

impl<T: WorkerTransport> OilWorld for WorkerWorld<T> {
    fn teachers(&self) -> usize {
        self.plan.teacher_ids.len()
    }

    fn begin_round(&mut self) -> Result<(), WorldError> {
        self.local.begin_round()
    }

    fn set_learner(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError> {
        self.local.set_learner(policy, version)?;
        self.transport.publish_model(policy, version)?;
        self.version = version;
        Ok(())
    }

    fn rollout(&mut self, driver: Driver, steps: usize, label_with: Option<usize>) -> Result<Drive, WorldError> {
        let labellers = label_with.map(|k| self.teacher_number(k)).transpose()?.into_iter().collect();
        let job = self.job(driver, steps, labellers)?;
        let outcome = self.run_jobs(vec![job])?.pop().ok_or_else(|| WorldError::Failed("no result".into()))?;
        drive(outcome, label_with.map(|_| 0))
    }

    fn teacher_rollouts(&mut self, steps: usize) -> Result<Vec<TrajectoryStats>, WorldError> {
        let jobs = self.teacher_jobs(steps)?;
        Ok(self.run_jobs(jobs)?.into_iter().map(|o| o.stats).collect())
    }

    fn observe(
        &mut self,
        steps: usize,
        choose: &dyn Fn(&[TrajectoryStats]) -> usize,
    ) -> Result<(Vec<TrajectoryStats>, usize, Drive), WorldError> {
        // The learner's job first: its result is the large one, and it travels while the teachers' run.
        let mut jobs = vec![self.job(Driver::Learner, steps, self.plan.teacher_ids.clone())?];
        jobs.extend(self.teacher_jobs(steps)?);
        let mut outcomes = self.run_jobs(jobs)?.into_iter();
        let learner = outcomes.next().ok_or_else(|| WorldError::Failed("no learner result".into()))?;
        let stats: Vec<TrajectoryStats> = outcomes.map(|o| o.stats).collect();
        let best = choose(&stats);
        Ok((stats, best, drive(learner, Some(best))?))
    }

    fn act(&mut self, steps: usize) -> Result<u64, WorldError> {
        self.local.act(steps)
    }

    fn checkpoint(&self) -> Result<Vec<u8>, WorldError> {
        self.local.checkpoint()
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), WorldError> {
        self.local.restore(bytes)
    }
}
