//! OIL on rollout workers through an in-memory transport (no DDS): workers
//! that answer twice, one that leaves holding jobs and one that joins late
//! train exactly as in process; a worker of another configuration is never
//! used; no worker at all is a clear error.

use oil_core::{BoxedPolicy, VehicleKind};
use oil_learn::MlpPolicy;
use oil_params::ParamFile;
use oil_sim::{SimConfig, Track};
use oil_train::workers::{
    Announcement, DispatchConfig, JobError, RolloutJob, RolloutRunner, WorkerMessage, WorkerPlan, WorkerTransport, WorkerWorld,
};
use oil_train::{OilRun, RunConfig, WorldError};
use std::cell::RefCell;
use std::collections::{BTreeSet, VecDeque};
use std::rc::Rc;
use std::time::{Duration, Instant};

const CAR_YAML: &str = include_str!("../../../params/car.yaml");
const DIGEST: u64 = 0x0123_4567;

fn params(node: &str) -> oil_params::Params {
    ParamFile::parse(CAR_YAML, "params").unwrap().params_for(&format!("/{node}"))
}

fn teacher(k: usize) -> BoxedPolicy {
    Box::new(oil_teacher::CarTeacher::new(params(&format!("teacher_{k}")).deserialize().unwrap()))
}

fn tracks() -> Vec<Track> {
    (1..=2)
        .map(|k| {
            let text = std::fs::read_to_string(format!("../../params/tracks/car/train_{k}.yaml")).unwrap();
            Track::from_yaml(&text, &format!("car_train_{k}")).unwrap()
        })
        .collect()
}

fn sim_config() -> SimConfig {
    SimConfig::for_vehicle(VehicleKind::Car)
}

/// How a fake worker misbehaves.
#[derive(Clone, Copy, PartialEq)]
enum Behaviour {
    Good,
    /// Every answer arrives twice.
    AnswersTwice,
    /// After this many jobs it says nothing more, holding what it was sent.
    LeavesAfter(u64),
    /// Silent until the supervisor has made this many `receive` calls.
    JoinsAt(u64),
}

struct FakeWorker {
    name: String,
    digest: u64,
    runner: RolloutRunner,
    inbox: VecDeque<RolloutJob>,
    behaviour: Behaviour,
    done: u64,
}

impl FakeWorker {
    fn new(name: &str, behaviour: Behaviour, teachers: &[usize]) -> FakeWorker {
        let teachers = teachers.iter().map(|k| (*k, teacher(*k))).collect();
        FakeWorker {
            name: name.into(),
            digest: DIGEST,
            runner: RolloutRunner::new(sim_config(), tracks(), teachers),
            inbox: VecDeque::new(),
            behaviour,
            done: 0,
        }
    }

    fn present(&self, calls: u64) -> bool {
        match self.behaviour {
            Behaviour::LeavesAfter(n) => self.done < n,
            Behaviour::JoinsAt(n) => calls >= n,
            _ => true,
        }
    }
}

/// Workers in this process; a job runs when the supervisor next receives.
struct FakeTransport {
    workers: Vec<FakeWorker>,
    model: Option<(u32, MlpPolicy)>,
    calls: u64,
    /// (worker, job) for every send.
    sends: Rc<RefCell<Vec<(String, u64)>>>,
}

impl WorkerTransport for FakeTransport {
    fn publish_model(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError> {
        self.model = Some((version, policy.clone()));
        Ok(())
    }

    fn send(&mut self, worker: &str, job: &RolloutJob) -> Result<(), WorldError> {
        self.sends.borrow_mut().push((worker.to_string(), job.id));
        // A message to a worker that is not (or no longer) there is lost.
        if let Some(w) = self.workers.iter_mut().find(|w| w.name == worker) {
            w.inbox.push_back(job.clone());
        }
        Ok(())
    }

    fn receive(&mut self, until: Instant) -> Result<Vec<WorkerMessage>, WorldError> {
        self.calls += 1;
        let mut out = Vec::new();
        for w in &mut self.workers {
            if !w.present(self.calls) {
                continue;
            }
            out.push(WorkerMessage::Announce(Announcement { worker: w.name.clone(), vehicle: VehicleKind::Car, config_digest: w.digest }));
            if let Some((v, p)) = &self.model {
                // Weights bit for bit, as from_onnx reads them back from /control_model.
                let weights = oil_learn::onnx::from_onnx(&oil_learn::onnx::to_onnx(p.weights(), "fake").unwrap()).unwrap();
                w.runner.set_learner(*v, MlpPolicy::new("worker", VehicleKind::Car, weights));
            }
            while w.present(self.calls) {
                let Some(job) = w.inbox.pop_front() else { break };
                let outcome: Result<_, JobError> = w.runner.run(&job);
                w.done += 1;
                let answer = WorkerMessage::Result { worker: w.name.clone(), job: job.id, outcome };
                if w.behaviour == Behaviour::AnswersTwice {
                    out.push(answer.clone());
                }
                out.push(answer);
            }
        }
        if out.iter().all(|m| matches!(m, WorkerMessage::Announce(_))) {
            std::thread::sleep(until.saturating_duration_since(Instant::now()).min(Duration::from_millis(20)));
        }
        Ok(out)
    }
}

fn run_config() -> RunConfig {
    let mut cfg = params("supervisor").overlay_on(&RunConfig::for_vehicle(VehicleKind::Car)).unwrap();
    cfg.max_env_steps = 9_000;
    cfg.train.seed = 7;
    cfg
}

fn plan(teachers: &[usize]) -> WorkerPlan {
    WorkerPlan {
        vehicle: VehicleKind::Car,
        teacher_ids: teachers.to_vec(),
        config_digest: DIGEST,
        dispatch: DispatchConfig {
            job_timeout: Duration::from_secs(2),
            worker_lost_after: Duration::from_millis(600),
            in_flight: 2,
            max_attempts: 5,
        },
        alone_timeout: Duration::from_millis(800),
    }
}

type Sends = Rc<RefCell<Vec<(String, u64)>>>;

fn worker_run(teachers: &[usize], workers: Vec<FakeWorker>) -> (OilRun, Result<(), WorldError>, Sends) {
    let cfg = run_config();
    let sends = Sends::default();
    let transport = FakeTransport { workers, model: None, calls: 0, sends: Rc::clone(&sends) };
    let plan = plan(teachers);
    let teachers = teachers.iter().map(|k| teacher(*k)).collect();
    let mut run = OilRun::around_local_world(VehicleKind::Car, cfg, sim_config(), tracks(), teachers, |local| {
        Box::new(WorkerWorld::new(local, plan, transport, Rc::default()))
    });
    let result = run.run(&mut |_| {});
    (run, result, sends)
}

#[test]
fn workers_that_answer_twice_leave_and_join_train_exactly_as_in_process() {
    let teachers = [1, 3, 4];
    let mut in_process =
        OilRun::new(VehicleKind::Car, run_config(), sim_config(), tracks(), teachers.iter().map(|k| teacher(*k)).collect());
    in_process.run(&mut |_| {}).unwrap();
    let workers = vec![
        FakeWorker::new("twice", Behaviour::AnswersTwice, &teachers),
        FakeWorker::new("leaver", Behaviour::LeavesAfter(5), &teachers),
        FakeWorker::new("late", Behaviour::JoinsAt(40), &teachers),
    ];
    let (run, result, sends) = worker_run(&teachers, workers);
    result.unwrap();
    // Debug text: the rows without a rehearsal have a NaN loss.
    assert_eq!(format!("{:?}", run.metrics.rows), format!("{:?}", in_process.metrics.rows));
    assert_eq!((run.env_steps, run.rounds, &run.chosen), (in_process.env_steps, in_process.rounds, &in_process.chosen));
    assert_eq!(run.learner.trainer.weights(), in_process.learner.trainer.weights());
    assert!(run.rounds >= 3, "{} rounds", run.rounds);
    let sends = sends.borrow();
    let to = |w: &str| sends.iter().filter(|(s, _)| s == w).count();
    assert!(to("twice") > 0 && to("late") > 0 && to("leaver") > 5, "{sends:?}");
    // What the leaver held when it left went to another worker, once each.
    let jobs: BTreeSet<u64> = sends.iter().map(|(_, j)| *j).collect();
    assert!(sends.len() > jobs.len(), "some jobs were sent again: {sends:?}");
    assert!(sends.len() <= jobs.len() + 2, "only the two jobs the leaver held: {sends:?}");
}

#[test]
fn a_worker_of_another_configuration_is_never_sent_a_job_and_no_worker_is_a_clear_error() {
    let teachers = [1, 2];
    let mut other = FakeWorker::new("other", Behaviour::Good, &teachers);
    other.digest = DIGEST + 1;
    let started = Instant::now();
    let (run, result, sends) = worker_run(&teachers, vec![other]);
    assert!(sends.borrow().is_empty());
    let err = result.unwrap_err().to_string();
    assert!(err.contains("no rollout worker for 0.8 s"), "{err}");
    assert!(started.elapsed() < Duration::from_secs(10));
    assert_eq!(run.env_steps, 0);
}
