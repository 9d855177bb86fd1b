//! Which worker carries out which rollout, as a state machine without I/O or
//! clock (the caller passes the time): [`Dispatcher`]. Jobs are sent to the
//! least busy worker, up to [`DispatchConfig::in_flight`] each; a job
//! unanswered for [`DispatchConfig::job_timeout`] goes to another worker,
//! and every job of a worker not heard from for
//! [`DispatchConfig::worker_lost_after`] goes elsewhere at once. The first
//! answer to a job is its result; any later one (a slow worker's, a resent
//! job's second answer, a message delivered twice) is counted and ignored,
//! so nothing is counted twice. Results are kept by job number, so who ran
//! a job never changes what the caller gets.

use super::job::{JobError, RolloutJob, RolloutOutcome};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

/// How jobs are spread and when they are given up on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DispatchConfig {
    /// A job unanswered this long after it was sent goes to another worker.
    pub job_timeout: Duration,
    /// A worker not heard from for this long has left: its jobs go elsewhere at once.
    pub worker_lost_after: Duration,
    /// Jobs a worker holds at once (more than one: the next starts without a round trip).
    pub in_flight: usize,
    /// A job sent this many times without a result fails the run.
    pub max_attempts: u32,
}

impl Default for DispatchConfig {
    fn default() -> Self {
        DispatchConfig { job_timeout: Duration::from_secs(10), worker_lost_after: Duration::from_secs(3), in_flight: 2, max_attempts: 5 }
    }
}

/// What became of an answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// The job's result.
    Accepted,
    /// The job had its result already (or is no longer wanted): ignored.
    Duplicate,
    /// The worker could not carry it out: it goes to another worker.
    Refused(String),
}

/// A job that cannot be carried out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("rollout job {job} sent {attempts} times without a result; last: {last}")]
pub struct DispatchError {
    /// The job.
    pub job: u64,
    /// How often it was sent.
    pub attempts: u32,
    /// What happened the last time.
    pub last: String,
}

/// What the dispatcher did, for a node's summary.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct DispatchCounts {
    /// Jobs submitted.
    pub jobs: u64,
    /// Messages sent (a job sent again counts again).
    pub sent: u64,
    /// Jobs sent again after a timeout, a refusal or a lost worker.
    pub resent: u64,
    /// Answers ignored because the job had its result.
    pub duplicates: u64,
    /// Refusals.
    pub refused: u64,
    /// Workers that left with jobs (or without).
    pub workers_lost: u64,
}

#[derive(Debug)]
enum State {
    Queued,
    Sent { worker: String, at: Instant },
    Done(RolloutOutcome),
}

#[derive(Debug)]
struct Entry {
    job: RolloutJob,
    state: State,
    attempts: u32,
    /// Workers that timed out on or refused this job (tried last).
    avoid: BTreeSet<String>,
    last_failure: String,
}

/// See the module doc.
#[derive(Debug)]
pub struct Dispatcher {
    cfg: DispatchConfig,
    /// Each worker and when it was last heard from.
    workers: BTreeMap<String, Instant>,
    entries: BTreeMap<u64, Entry>,
    /// Jobs whose result was taken: a late answer to one is a duplicate, not news.
    taken: BTreeSet<u64>,
    counts: DispatchCounts,
}

impl Dispatcher {
    /// A dispatcher with no workers and no jobs.
    pub fn new(cfg: DispatchConfig) -> Dispatcher {
        let cfg = DispatchConfig { in_flight: cfg.in_flight.max(1), max_attempts: cfg.max_attempts.max(1), ..cfg };
        Dispatcher { cfg, workers: BTreeMap::new(), entries: BTreeMap::new(), taken: BTreeSet::new(), counts: DispatchCounts::default() }
    }

    /// Worker `name` was heard from at `now` (an announcement or an answer).
    pub fn seen(&mut self, name: &str, now: Instant) {
        match self.workers.get_mut(name) {
            Some(t) => *t = (*t).max(now),
            None => {
                tracing::info!(worker = name, "rollout worker joined");
                self.workers.insert(name.to_string(), now);
            }
        }
    }

    /// The workers present.
    pub fn workers(&self) -> impl Iterator<Item = &str> {
        self.workers.keys().map(|k| k.as_str())
    }

    /// Queues `job` (its number must be new).
    pub fn submit(&mut self, job: RolloutJob) {
        self.counts.jobs += 1;
        let entry = Entry { job, state: State::Queued, attempts: 0, avoid: BTreeSet::new(), last_failure: String::new() };
        self.entries.insert(entry.job.id, entry);
    }

    /// `worker`'s answer to job `job`.
    pub fn answer(
        &mut self,
        worker: &str,
        job: u64,
        outcome: Result<RolloutOutcome, JobError>,
        now: Instant,
    ) -> Result<Answer, DispatchError> {
        self.seen(worker, now);
        let Some(entry) = self.entries.get_mut(&job) else {
            if self.taken.contains(&job) {
                self.counts.duplicates += 1;
            } else {
                tracing::debug!(worker, job, "an answer to a job never submitted: ignored");
            }
            return Ok(Answer::Duplicate);
        };
        if matches!(entry.state, State::Done(_)) {
            self.counts.duplicates += 1;
            return Ok(Answer::Duplicate);
        }
        match outcome {
            Ok(outcome) => {
                entry.state = State::Done(outcome);
                Ok(Answer::Accepted)
            }
            Err(e) => {
                self.counts.refused += 1;
                let why = format!("{worker}: {e}");
                tracing::warn!(worker, job, error = %e, "rollout refused; sending it elsewhere");
                entry.avoid.insert(worker.to_string());
                // Only the refusal of the copy in flight sends it again: another worker may hold it already.
                if matches!(&entry.state, State::Sent { worker: w, .. } if w == worker) {
                    requeue(entry, why.clone(), &mut self.counts, self.cfg.max_attempts)?;
                }
                Ok(Answer::Refused(why))
            }
        }
    }

    /// Whether job `job` has its result.
    pub fn is_done(&self, job: u64) -> bool {
        self.entries.get(&job).is_some_and(|e| matches!(e.state, State::Done(_)))
    }

    /// The result of job `job`, once, if it has one.
    pub fn take(&mut self, job: u64) -> Option<RolloutOutcome> {
        if !self.is_done(job) {
            return None;
        }
        let entry = self.entries.remove(&job)?;
        self.taken.insert(job);
        match entry.state {
            State::Done(outcome) => Some(outcome),
            _ => None,
        }
    }

    /// What to send at `now`: first the jobs of lost workers and the timed-out
    /// ones are queued again, then queued jobs go, in number order, to the
    /// least busy worker with room (one that failed the job only when no
    /// other has room).
    pub fn sends(&mut self, now: Instant) -> Result<Vec<(String, RolloutJob)>, DispatchError> {
        let lost: Vec<String> = self
            .workers
            .iter()
            .filter(|(_, heard)| now.duration_since(**heard) > self.cfg.worker_lost_after)
            .map(|(w, _)| w.clone())
            .collect();
        for w in &lost {
            tracing::warn!(worker = %w, lost_after_s = self.cfg.worker_lost_after.as_secs_f64(), "rollout worker lost: its jobs go elsewhere");
            self.workers.remove(w);
            self.counts.workers_lost += 1;
        }
        for entry in self.entries.values_mut() {
            let why = match &entry.state {
                State::Sent { worker, .. } if lost.contains(worker) => format!("{worker} left"),
                State::Sent { worker, at } if now.duration_since(*at) > self.cfg.job_timeout => {
                    format!("{worker} did not answer within {:.1} s", self.cfg.job_timeout.as_secs_f64())
                }
                _ => continue,
            };
            if let State::Sent { worker, .. } = &entry.state {
                tracing::warn!(job = entry.job.id, reason = %why, "rollout sent again");
                entry.avoid.insert(worker.clone());
            }
            requeue(entry, why, &mut self.counts, self.cfg.max_attempts)?;
        }
        let mut load: BTreeMap<String, usize> = self.workers.keys().map(|w| (w.clone(), 0)).collect();
        for entry in self.entries.values() {
            if let State::Sent { worker, .. } = &entry.state {
                if let Some(n) = load.get_mut(worker) {
                    *n += 1;
                }
            }
        }
        let mut out = Vec::new();
        for entry in self.entries.values_mut().filter(|e| matches!(e.state, State::Queued)) {
            let room = load.iter().filter(|(_, n)| **n < self.cfg.in_flight);
            // Least busy first, a worker that failed this job last, then by name.
            let Some((worker, _)) = room.min_by_key(|(w, n)| (entry.avoid.contains(*w), **n, (*w).clone())) else {
                break;
            };
            let worker = worker.clone();
            *load.entry(worker.clone()).or_default() += 1;
            entry.attempts += 1;
            self.counts.sent += 1;
            entry.state = State::Sent { worker: worker.clone(), at: now };
            out.push((worker, entry.job.clone()));
        }
        Ok(out)
    }

    /// When [`Dispatcher::sends`] may next have something to do without an
    /// answer arriving: a job's timeout or a worker's loss.
    pub fn wake_at(&self) -> Option<Instant> {
        let timeouts = self.entries.values().filter_map(|e| match &e.state {
            State::Sent { at, .. } => Some(*at + self.cfg.job_timeout),
            _ => None,
        });
        let losses = self.workers.values().map(|t| *t + self.cfg.worker_lost_after);
        timeouts.chain(losses).min()
    }

    /// What it did so far.
    pub fn counts(&self) -> &DispatchCounts {
        &self.counts
    }
}

/// Puts a job back in the queue, or fails once it was sent `max_attempts` times.
fn requeue(entry: &mut Entry, why: String, counts: &mut DispatchCounts, max_attempts: u32) -> Result<(), DispatchError> {
    entry.last_failure = why;
    entry.state = State::Queued;
    counts.resent += 1;
    if entry.attempts >= max_attempts {
        return Err(DispatchError { job: entry.job.id, attempts: entry.attempts, last: entry.last_failure.clone() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workers::job::JobDriver;
    use oil_core::VehicleKind;
    use oil_sim::track::generate;
    use oil_sim::{SimConfig, Simulator, Track};

    fn job(id: u64) -> RolloutJob {
        let sim = Simulator::new(&Track::Car(generate::car_track("t", 3).unwrap()), SimConfig::for_vehicle(VehicleKind::Car));
        RolloutJob { id, track: "t".into(), s1: sim.state(), driver: JobDriver::Teacher(1), steps: 10, label_with: vec![] }
    }

    fn outcome(steps: usize) -> Result<RolloutOutcome, JobError> {
        let mut o = RolloutOutcome::default();
        o.stats.steps = steps;
        Ok(o)
    }

    fn cfg() -> DispatchConfig {
        DispatchConfig { job_timeout: Duration::from_secs(2), worker_lost_after: Duration::from_secs(5), in_flight: 2, max_attempts: 3 }
    }

    fn sent(d: &mut Dispatcher, now: Instant) -> Vec<(String, u64)> {
        d.sends(now).unwrap().into_iter().map(|(w, j)| (w, j.id)).collect()
    }

    #[test]
    fn jobs_go_to_the_least_busy_worker_up_to_its_room_and_the_rest_wait() {
        let t0 = Instant::now();
        let mut d = Dispatcher::new(cfg());
        assert!(sent(&mut d, t0).is_empty());
        (1..=6).for_each(|i| d.submit(job(i)));
        assert!(sent(&mut d, t0).is_empty(), "no worker yet");
        d.seen("a", t0);
        d.seen("b", t0);
        let s = sent(&mut d, t0);
        assert_eq!(s, [("a".into(), 1), ("b".into(), 2), ("a".into(), 3), ("b".into(), 4)]);
        assert_eq!(d.answer("b", 2, outcome(10), t0).unwrap(), Answer::Accepted);
        assert_eq!(sent(&mut d, t0), [("b".to_string(), 5)]);
        assert!(d.is_done(2) && !d.is_done(1));
        assert_eq!(d.take(2).unwrap().stats.steps, 10);
        assert_eq!(d.take(2), None, "a result is taken once");
        assert_eq!(d.counts().sent, 5);
    }

    #[test]
    fn an_unanswered_job_goes_to_another_worker_and_the_second_answer_is_ignored() {
        let t0 = Instant::now();
        let mut d = Dispatcher::new(cfg());
        d.seen("a", t0);
        d.seen("b", t0);
        d.submit(job(1));
        assert_eq!(sent(&mut d, t0), [("a".to_string(), 1)]);
        let t1 = t0 + Duration::from_secs(3);
        d.seen("a", t1);
        d.seen("b", t1);
        assert_eq!(sent(&mut d, t1), [("b".to_string(), 1)], "timed out on a: b gets it");
        // a was slow, not gone: its answer is the result, b's later one is a duplicate.
        assert_eq!(d.answer("a", 1, outcome(7), t1).unwrap(), Answer::Accepted);
        assert_eq!(d.answer("b", 1, outcome(7), t1).unwrap(), Answer::Duplicate);
        assert_eq!(d.take(1).unwrap().stats.steps, 7);
        assert_eq!(d.answer("b", 1, outcome(7), t1).unwrap(), Answer::Duplicate, "also after the result was taken");
        let c = d.counts();
        assert_eq!((c.sent, c.resent, c.duplicates), (2, 1, 2));
        assert!(sent(&mut d, t1 + Duration::from_secs(10)).is_empty());
    }

    #[test]
    fn a_lost_workers_jobs_go_elsewhere_at_once_and_a_job_failing_everywhere_fails_the_run() {
        let t0 = Instant::now();
        let mut d = Dispatcher::new(cfg());
        d.seen("a", t0);
        d.submit(job(1));
        d.submit(job(2));
        assert_eq!(sent(&mut d, t0).len(), 2);
        assert_eq!(d.wake_at(), Some(t0 + Duration::from_secs(2)));
        // b joins; a is not heard of again and is lost after 5 s (the jobs' timeouts came first).
        let t1 = t0 + Duration::from_millis(1500);
        d.seen("b", t1);
        assert!(sent(&mut d, t1).is_empty(), "nothing timed out yet");
        let t2 = t0 + Duration::from_millis(5500);
        d.seen("b", t2);
        assert_eq!(sent(&mut d, t2), [("b".to_string(), 1), ("b".to_string(), 2)]);
        assert_eq!(d.workers().collect::<Vec<_>>(), ["b"]);
        assert_eq!(d.counts().workers_lost, 1);
        // b refuses job 1: with nobody else to take it, b gets it again (the refusal counts as an attempt).
        assert!(matches!(d.answer("b", 1, Err(JobError::Refused("no track".into())), t2).unwrap(), Answer::Refused(_)));
        assert_eq!(sent(&mut d, t2), [("b".to_string(), 1)]);
        let err = d.answer("b", 1, Err(JobError::Refused("no track".into())), t2).unwrap_err();
        assert_eq!((err.job, err.attempts), (1, 3));
        assert!(err.last.contains("b: no track"), "{err}");
    }
}
