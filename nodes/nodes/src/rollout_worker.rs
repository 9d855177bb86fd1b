//! `rollout_worker`: carries out OIL's rollouts for a supervisor run with
//! `-p rollouts:=workers`, on this machine or another. It holds a simulator
//! per training track, the five teachers of its parameter file and the
//! learner network the supervisor publishes on `/control_model` (read back
//! bit for bit, so its rollouts are the supervisor's own); it announces
//! itself on `/oil/rollout/workers` twice a second (name, vehicle, a digest
//! of its configuration, the network it holds), carries out the
//! oil_msgs/RolloutRequest addressed to it on `/oil/rollout/requests`, one
//! at a time in the order they came, and answers each on
//! `/oil/rollout/results`. A learner rollout waits up to `hold_model_s` for
//! its network; a request it cannot carry out is answered with the reason,
//! and the supervisor sends it elsewhere. Start as many as there are cores,
//! each with its own name (`-r __node:=rollout_worker_2`).
//!
//! Own parameters: `max_idle_s` (exit after that long without a request,
//! 0 = never), `hold_model_s` (default 10).

use crate::config::{NodeConfig, NUM_TEACHERS};
use crate::params::NodeParams;
use crate::rollout_messages;
use crate::tracks::{load_tracks, Split};
use crate::NodeError;
use oil_core::{BoxedPolicy, VehicleKind};
use oil_learn::MlpPolicy;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::{ControlModel, RolloutRequest, RolloutResult, RolloutWorker};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::{Executor, ParameterServices, RosNode, Throttle, Wake};
use oil_train::workers::{JobDriver, JobError, RolloutJob, RolloutRunner};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How often a worker announces itself.
pub const ANNOUNCE_PERIOD: Duration = Duration::from_millis(500);

/// The node's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RolloutWorkerParams {
    /// Exit after this long without a request, seconds; 0 = never.
    pub max_idle_s: f64,
    /// How long a learner rollout waits for its network, seconds.
    pub hold_model_s: f64,
}

impl Default for RolloutWorkerParams {
    fn default() -> Self {
        RolloutWorkerParams { max_idle_s: 0.0, hold_model_s: 10.0 }
    }
}

impl NodeParams for RolloutWorkerParams {}

/// The worker's logic, without DDS.
pub struct WorkerNode {
    name: String,
    vehicle: VehicleKind,
    digest: u64,
    runner: RolloutRunner,
    hold_model: Duration,
    /// Jobs in the order they came, with when.
    queue: VecDeque<(RolloutJob, Instant)>,
    done: u64,
    steps: u64,
    refused: u64,
    busy: Duration,
    models: u64,
    warnings: Throttle,
}

impl WorkerNode {
    /// Worker `name` with `runner`; `digest` is its configuration's (see `NodeConfig::rollout_digest`).
    pub fn new(name: String, vehicle: VehicleKind, digest: u64, runner: RolloutRunner, hold_model: Duration) -> WorkerNode {
        WorkerNode {
            name,
            vehicle,
            digest,
            runner,
            hold_model,
            queue: VecDeque::new(),
            done: 0,
            steps: 0,
            refused: 0,
            busy: Duration::ZERO,
            models: 0,
            warnings: Throttle::per_second(),
        }
    }

    /// Its name on `/oil/rollout/workers`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A request: queued when it is for this worker (once: a repeat of a
    /// queued job is ignored); a damaged one is answered at once with why.
    pub fn on_request(&mut self, r: &RolloutRequest, now: Instant, stamp: Time) -> Option<RolloutResult> {
        if r.worker != self.name {
            return None;
        }
        match rollout_messages::job(r) {
            Ok(job) => {
                if !self.queue.iter().any(|(j, _)| j.id == job.id) {
                    self.queue.push_back((job, now));
                }
                None
            }
            Err(e) => {
                self.refused += 1;
                Some(rollout_messages::result(&self.name, r.job_id, &Err(JobError::Refused(e)), Header::new(stamp, "")))
            }
        }
    }

    /// A network from `/control_model`: learner jobs of its version drive with it.
    pub fn on_model(&mut self, m: &ControlModel) -> Result<(), String> {
        crate::control::check_model(m, self.vehicle)?;
        let weights = oil_learn::onnx::from_onnx(&m.data).map_err(|e| e.to_string())?;
        if weights.inputs() != oil_learn::feature_len(self.vehicle) || weights.outputs() != self.vehicle.command_len() {
            return Err(format!("a {}-in {}-out network for a {}", weights.inputs(), weights.outputs(), self.vehicle));
        }
        self.runner.set_learner(m.version, MlpPolicy::new(format!("learner v{}", m.version), self.vehicle, weights));
        self.models += 1;
        Ok(())
    }

    /// Whether a job can run now.
    pub fn runnable(&self) -> bool {
        self.queue.iter().any(|(j, _)| self.ready(j))
    }

    fn ready(&self, job: &RolloutJob) -> bool {
        match job.driver {
            JobDriver::Learner(v) => self.runner.learner_version() == Some(v),
            JobDriver::Teacher(_) => true,
        }
    }

    /// When a job waiting for its network gives up.
    pub fn next_expiry(&self) -> Option<Instant> {
        self.queue.iter().filter(|(j, _)| !self.ready(j)).map(|(_, t)| *t + self.hold_model).min()
    }

    /// Carries out the first job that can run (or answers the first that
    /// waited too long for its network); none when nothing is due.
    pub fn next_result(&mut self, now: Instant, stamp: Time) -> Option<RolloutResult> {
        let expired = self.queue.iter().position(|(j, t)| !self.ready(j) && now.duration_since(*t) >= self.hold_model);
        let i = expired.or_else(|| self.queue.iter().position(|(j, _)| self.ready(j)))?;
        let (job, _) = self.queue.remove(i)?;
        let started = Instant::now();
        let outcome = self.runner.run(&job);
        self.busy += started.elapsed();
        match &outcome {
            Ok(o) => {
                self.done += 1;
                self.steps += o.stats.steps as u64;
            }
            Err(e) => {
                self.refused += 1;
                if self.warnings.ready() {
                    tracing::warn!(job = job.id, error = %e, "rollout refused");
                }
            }
        }
        Some(rollout_messages::result(&self.name, job.id, &outcome, Header::new(stamp, "")))
    }

    /// Its announcement, stamped `stamp`.
    pub fn announcement(&self, stamp: Time) -> RolloutWorker {
        RolloutWorker {
            header: Header::new(stamp, ""),
            worker: self.name.clone(),
            vehicle: self.vehicle.as_str().into(),
            config_digest: self.digest,
            model_version: self.runner.learner_version().unwrap_or(0),
            queued: self.queue.len() as u32,
            done: self.done,
        }
    }

    /// What the node prints on exit.
    pub fn summary(&self, node: &str) -> serde_json::Value {
        serde_json::json!({
            "node": node, "worker": self.name, "rollouts": self.done, "steps": self.steps, "refused": self.refused,
            "models": self.models, "busy_s": self.busy.as_secs_f64(),
        })
    }
}

/// The runner of a worker with `config`: its simulator, all five teachers, the committed training tracks.
pub fn runner(config: &NodeConfig) -> Result<RolloutRunner, NodeError> {
    let teachers: Vec<(usize, BoxedPolicy)> = (1..=NUM_TEACHERS).map(|k| config.teacher(k).map(|t| (k, t))).collect::<Result<_, _>>()?;
    Ok(RolloutRunner::new(config.sim.clone(), load_tracks(config.vehicle, &[], Split::Train)?, teachers))
}

/// A name no other worker has: the node's, the host's and the process's.
pub fn worker_name(node: &str) -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_string()).unwrap_or_else(|_| "host".into());
    format!("{node}@{host}:{}", std::process::id())
}

/// Runs `logic` on the graph until stopped (or idle for `max_idle_s`).
pub fn spin(
    mut logic: WorkerNode,
    mut node: RosNode,
    params: &RolloutWorkerParams,
    config: &NodeConfig,
) -> Result<serde_json::Value, NodeError> {
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut requests = node.subscribe_to::<RolloutRequest>(&topics::ROLLOUT_REQUESTS)?;
    let mut models = node.subscribe_to::<ControlModel>(&topics::CONTROL_MODEL)?;
    let results = node.publish_on::<RolloutResult>(&topics::ROLLOUT_RESULTS)?;
    let announce = node.publish_on::<RolloutWorker>(&topics::ROLLOUT_WORKERS)?;
    exec.watch(&mut requests)?;
    exec.watch(&mut models)?;
    exec.report_health(&mut node, logic.vehicle.as_str())?;
    exec.health().set("worker", logic.name());
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    let mut table = config.parameter_table("rollout_worker", params, &|_| false)?;
    let mut next_announce = Instant::now();
    let mut bad = 0u64;
    tracing::info!(worker = logic.name(), digest = logic.digest, "rollout worker ready");
    loop {
        let now = Instant::now();
        if now >= next_announce {
            if let Err(e) = announce.publish(logic.announcement(crate::wall_clock())) {
                tracing::warn!(error = %e, "announcement not sent");
            }
            next_announce = now + ANNOUNCE_PERIOD;
        }
        let deadline = if logic.runnable() { now } else { logic.next_expiry().map_or(next_announce, |t| t.min(next_announce)) };
        match exec.wait(Some(deadline))? {
            Wake::Stop => break,
            Wake::Idle => {
                tracing::info!(max_idle_s = params.max_idle_s, "no request; exiting");
                break;
            }
            Wake::Ready | Wake::Deadline => {}
        }
        services.serve(&mut table, &mut |_| Err("a rollout worker's parameters take effect when it starts".into()));
        drain(
            || models.take(),
            |(m, _)| match logic.on_model(&m) {
                Ok(()) => tracing::debug!(version = m.version, "learner network taken"),
                Err(e) => tracing::warn!(version = m.version, error = %e, "learner network refused"),
            },
            &mut bad,
        );
        let mut answers = Vec::new();
        drain(|| requests.take(), |(r, _)| answers.extend(logic.on_request(&r, Instant::now(), crate::wall_clock())), &mut bad);
        if let Some(r) = logic.next_result(Instant::now(), crate::wall_clock()) {
            answers.push(r);
        }
        for r in answers {
            if let Err(e) = results.publish(r) {
                tracing::warn!(error = %e, "result not sent");
            }
        }
        exec.health().total("rollouts", logic.done);
        exec.health().total("unreadable", bad);
    }
    let summary = logic.summary(node.name());
    exec.finish(&summary);
    Ok(summary)
}

/// `rollout_worker` from its command line: `vehicle`, [`RolloutWorkerParams`],
/// the simulator and the five teachers of the parameter file, the committed
/// training tracks.
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<RolloutWorkerParams>(args)?;
    let params: RolloutWorkerParams = config.params("rollout_worker")?;
    let vehicle = config.vehicle;
    let runner = runner(&config)?;
    let node = RosNode::new("rollout_worker", config.ros_for("rollout_worker")?)?;
    let logic = WorkerNode::new(
        worker_name(&node.fully_qualified_name()),
        vehicle,
        config.rollout_digest()?,
        runner,
        Duration::from_secs_f64(params.hold_model_s.max(0.0)),
    );
    spin(logic, node, &params, &config)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_sim::Simulator;

    fn worker() -> (WorkerNode, RolloutJob) {
        let args: Vec<String> = vec![];
        let config = NodeConfig::for_node::<RolloutWorkerParams>(&args).unwrap();
        let tracks = load_tracks(VehicleKind::Car, &[], Split::Train).unwrap();
        let sim = Simulator::new(&tracks[0], config.sim.clone());
        let job = RolloutJob {
            id: 1,
            track: tracks[0].name().into(),
            s1: sim.state(),
            driver: JobDriver::Teacher(2),
            steps: 30,
            label_with: vec![],
        };
        (WorkerNode::new("w@h:1".into(), VehicleKind::Car, 42, runner(&config).unwrap(), Duration::from_millis(50)), job)
    }

    fn request(job: &RolloutJob, worker: &str) -> RolloutRequest {
        rollout_messages::request(job, worker, Header::default()).unwrap()
    }

    fn model(version: u32) -> ControlModel {
        let learner = oil_train::Learner::new(VehicleKind::Car, oil_learn::TrainConfig::default()).policy();
        ControlModel {
            format: "onnx".into(),
            version,
            vehicle: "car".into(),
            feature_version: oil_learn::FEATURE_VERSION,
            data: oil_learn::onnx::to_onnx(learner.weights(), "test").unwrap(),
            ..ControlModel::default()
        }
    }

    #[test]
    fn a_worker_runs_its_own_requests_once_in_order_and_ignores_the_others() {
        let (mut w, job) = worker();
        let t = Instant::now();
        assert!(w.on_request(&request(&job, "someone else"), t, Time::default()).is_none());
        assert!(!w.runnable());
        let second = RolloutJob { id: 2, ..job.clone() };
        for r in [request(&job, "w@h:1"), request(&job, "w@h:1"), request(&second, "w@h:1")] {
            assert!(w.on_request(&r, t, Time::default()).is_none());
        }
        assert_eq!(w.announcement(Time::default()).queued, 2, "the repeat of job 1 is not queued twice");
        let first = w.next_result(t, Time::default()).unwrap();
        assert_eq!((first.job_id, first.ok, first.steps), (1, true, 30));
        assert_eq!(w.next_result(t, Time::default()).unwrap().job_id, 2);
        assert!(w.next_result(t, Time::default()).is_none());
        let a = w.announcement(Time::default());
        assert_eq!((a.worker.as_str(), a.vehicle.as_str(), a.config_digest, a.done, a.queued), ("w@h:1", "car", 42, 2, 0));
    }

    #[test]
    fn a_learner_rollout_waits_for_its_network_and_gives_up_after_hold_model_s() {
        let (mut w, job) = worker();
        let t = Instant::now();
        let learner = RolloutJob { driver: JobDriver::Learner(3), label_with: vec![1, 4], ..job.clone() };
        w.on_request(&request(&learner, "w@h:1"), t, Time::default());
        assert!(!w.runnable() && w.next_result(t, Time::default()).is_none());
        assert_eq!(w.next_expiry(), Some(t + Duration::from_millis(50)));
        w.on_model(&model(3)).unwrap();
        let r = w.next_result(t, Time::default()).unwrap();
        let o = rollout_messages::outcome(&r, VehicleKind::Car).unwrap();
        assert_eq!((o.observations.len(), o.labels.len()), (o.stats.steps, 2));
        // Version 4 never comes.
        let later = RolloutJob { id: 5, driver: JobDriver::Learner(4), ..job };
        w.on_request(&request(&later, "w@h:1"), t, Time::default());
        assert!(w.next_result(t + Duration::from_millis(10), Time::default()).is_none());
        let r = w.next_result(t + Duration::from_millis(60), Time::default()).unwrap();
        assert!(!r.ok && r.message.contains("learner v4 not received (holding v3)"), "{}", r.message);
    }

    #[test]
    fn damaged_requests_and_wrong_models_are_refused_and_the_worker_goes_on() {
        let (mut w, job) = worker();
        let mut r = request(&job, "w@h:1");
        r.snapshot = vec![1, 2, 3];
        let answer = w.on_request(&r, Instant::now(), Time::default()).unwrap();
        assert!(!answer.ok && answer.message.contains("not a simulator state"), "{}", answer.message);
        let uav = ControlModel { vehicle: "uav".into(), ..model(1) };
        assert!(w.on_model(&uav).unwrap_err().contains("uav model"));
        let broken = ControlModel { data: vec![7; 10], ..model(1) };
        assert!(w.on_model(&broken).is_err());
        let unknown_track = RolloutJob { track: "nowhere".into(), ..job.clone() };
        w.on_request(&request(&unknown_track, "w@h:1"), Instant::now(), Time::default());
        let answer = w.next_result(Instant::now(), Time::default()).unwrap();
        assert!(!answer.ok && answer.message.contains("no track `nowhere`"), "{}", answer.message);
        w.on_request(&request(&job, "w@h:1"), Instant::now(), Time::default());
        assert!(w.next_result(Instant::now(), Time::default()).unwrap().ok);
    }

    #[test]
    fn a_state_that_rolls_out_to_non_finite_statistics_is_refused_by_the_worker() {
        // oil-fuzz's rollout target, seed 3, input 126570: a damaged s1 that the simulator rolled out to NaN
        // statistics. The worker answered it as a result, which the supervisor refused (and would have sent
        // again, to the same end); now the worker refuses it with the reason.
        let mut r: RolloutRequest = oil_msgs::decode(include_bytes!("../tests/fixtures/rollout_request_nan_state.cdr")).unwrap();
        r.worker = "w@h:1".into();
        let (mut w, _) = worker();
        let t = Instant::now();
        assert!(w.on_request(&r, t, Time::default()).is_none(), "the request decodes and is queued");
        let answer = w.next_result(t, Time::default()).unwrap();
        assert!(!answer.ok && answer.message.contains("rolls out to non-finite statistics"), "{answer:?}");
    }
}
