//! `supervisor`: online OIL (`oil node supervisor`; this module is
//! built with the crate's `supervisor` feature, which brings the training
//! stack). Trains the controller with OIL
//! (Algorithm 1, `oil-train`) from the PID teachers on the training tracks,
//! publishes its networks as oil_msgs/ControlModel on `/control_model`
//! (latched; the control node swaps them in while it drives) and its
//! progress as oil_msgs/OilStatus on `/oil/status`. Two ways to roll out:
//!
//! * `-p rollouts:=graph`: OIL over the graph. The simulator node keeps s1
//!   (`/sim/control`), the teacher nodes and the control node answer every
//!   frame, and the supervisor decides whose command reaches `/cmd` (see
//!   `graph_world`); a status per phase (observe, rehearse, act), a model
//!   after every rehearsal. `oil launch --driver oil` starts this graph.
//! * `-p rollouts:=workers`: every rollout is a job for the
//!   `rollout_worker` nodes it discovers on `/oil/rollout/workers` (on this
//!   host or others); s1 and the act phase stay here, so a run trains
//!   exactly as in process (see `oil_train::workers`); a network after every
//!   rehearsal, a status per phase.
//! * `-p rollouts:=in_process` (default): the rollouts run on the
//!   supervisor's own in-process simulator copies (fast); every
//!   `publish_every` environment steps the network and the latest round's
//!   status go out.
//!
//! Own parameters: `vehicle`, `teachers` (all, best or a list like 1,3,4),
//! `max_env_steps` (default: the `supervisor` section), `rollouts`,
//! `publish_every` (default 50000, in_process), `hold_s` (in_process: how
//! long to wait at the end for a control node to answer the last model on
//! `/control/model_status`, default 5), `timeout_s` (graph: how long
//! to wait for a node's answer, default 30; workers: how long to go on
//! without any worker), `worker_timeout_s` (workers: a rollout unanswered
//! this long goes elsewhere, default 10), `worker_lost_s` (a worker not
//! heard from this long has left, default 3), `in_flight` (rollouts a
//! worker holds at once, default 2), `seed`, `bag` (a ROS 2 MCAP file
//! that gets every model and status it publishes, flushed as it goes,
//! finished on exit: the training's history, which `oil bag play` can push to
//! a controller again).

use crate::config::{node_params, NodeConfig, NUM_TEACHERS};
use crate::graph_world::{GraphCounts, GraphPlan, GraphWorld};
use crate::params::NodeParams;
use crate::publish_model::ModelRelease;
use crate::tracks::{load_tracks, Split};
use crate::worker_transport::{DdsWorkers, TransportCounts};
use crate::NodeError;
use oil_bag::{BagOptions, BagWriter, QosDescription};
use oil_core::{BoxedPolicy, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::{ControlModel, ModelStatus, OilStatus};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_params::ParamFile;
use oil_ros::executor::print_summary;
use oil_ros::Executor;
use oil_ros::{NodeClock, ParameterServices, ParameterTable, RosNode};
use oil_ros::{Publisher, Subscription};
use oil_sim::{SimConfig, Track};
use oil_train::workers::{DispatchConfig, WorkerCounts, WorkerPlan, WorkerWorld};
use oil_train::{OilRun, Phase, PhaseReport, RunConfig, WorldError};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::fs::File;
use std::io::BufWriter;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Where the supervisor's rollouts run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rollouts {
    /// On the supervisor's own in-process simulator copies (fast).
    #[default]
    InProcess,
    /// Over the graph: the simulator, teacher and control nodes.
    Graph,
    /// On the rollout worker nodes it discovers, here or on other hosts.
    Workers,
}

/// The supervisor's own parameters (the rest of its section is OIL's `RunConfig`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SupervisorParams {
    /// all, best or a list like 1,3,4.
    #[serde(deserialize_with = "text_or_number")]
    pub teachers: String,
    /// The training budget; default the section's `max_env_steps`.
    pub max_env_steps: Option<u64>,
    /// Where the rollouts run.
    pub rollouts: Rollouts,
    /// in_process: environment steps between two published models.
    pub publish_every: u64,
    /// in_process: how long to wait at the end for a control node to answer the last model, seconds.
    pub hold_s: f64,
    /// graph: how long to wait for a node's answer, seconds; workers: how long to go on without any worker.
    pub timeout_s: f64,
    /// workers: a rollout unanswered this long goes to another worker, seconds.
    pub worker_timeout_s: f64,
    /// workers: a worker not heard from this long has left (its rollouts go elsewhere at once), seconds.
    pub worker_lost_s: f64,
    /// workers: rollouts a worker holds at once.
    pub in_flight: usize,
    /// The training's seed.
    pub seed: u64,
    /// A ROS 2 MCAP file that gets every model and status published.
    pub bag: Option<String>,
}

impl Default for SupervisorParams {
    fn default() -> Self {
        SupervisorParams {
            teachers: "all".into(),
            max_env_steps: None,
            rollouts: Rollouts::InProcess,
            publish_every: 50_000,
            hold_s: 5.0,
            timeout_s: 30.0,
            worker_timeout_s: 10.0,
            worker_lost_s: 3.0,
            in_flight: 2,
            seed: 0,
            bag: None,
        }
    }
}

impl NodeParams for SupervisorParams {}

/// `teachers:=3` is read as a number, `teachers:=1,3` as text: both are a teacher list.
fn text_or_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    match serde_json::Value::deserialize(d)? {
        serde_json::Value::String(s) => Ok(s),
        serde_json::Value::Number(n) => Ok(n.to_string()),
        other => Err(serde::de::Error::custom(format!("`{other}`: all, best or a list like 1,3,4"))),
    }
}

/// OIL's configuration for `vehicle`: the `supervisor` section of `file`
/// with `overrides`, on `RunConfig::for_vehicle`. The section also holds, as
/// ROS 2 reads it, the supervisor node's own parameters ([`SupervisorParams`]),
/// which are not OIL's; `max_env_steps` is both (the node's overrides the budget).
pub fn run_config(file: &ParamFile, overrides: &[String], vehicle: VehicleKind) -> Result<RunConfig, NodeError> {
    let node_own = SupervisorParams::names();
    let params = node_params(file, overrides, "supervisor")?.retain(|n| n == "max_env_steps" || !node_own.iter().any(|o| o == n));
    Ok(params.overlay_on(&RunConfig::for_vehicle(vehicle))?)
}

/// The 1-based teacher numbers `spec` names: `all`, `best` (the teacher of
/// `all_teachers` that scores best on `tracks`) or a list like `1,3,4`.
pub fn resolve_teachers(
    spec: &str,
    all_teachers: &dyn Fn() -> Result<Vec<BoxedPolicy>, NodeError>,
    sim: &SimConfig,
    cfg: &RunConfig,
    tracks: &[Track],
) -> Result<Vec<usize>, NodeError> {
    match spec.trim() {
        "all" => Ok((1..=NUM_TEACHERS).collect()),
        "best" => {
            let scores = oil_train::rank_teachers(tracks, sim, &all_teachers()?, cfg);
            tracing::info!(?scores, "teacher ranking on the training tracks");
            Ok(vec![oil_train::best_index(&scores) + 1])
        }
        list => list
            .split(',')
            .map(|k| {
                let k: usize = k.trim().parse().map_err(|_| NodeError::Config(format!("`{k}` in the teachers is not a teacher number")))?;
                if !(1..=NUM_TEACHERS).contains(&k) {
                    return Err(NodeError::Config(format!("teacher {k} does not exist: teachers are 1 to {NUM_TEACHERS}")));
                }
                Ok(k)
            })
            .collect(),
    }
}

/// OIL on in-process simulator copies as a node's logic, without DDS:
/// trains `every` environment steps at a time and hands out, each time, the
/// network to publish and the latest round's status.
pub struct InProcessSupervisor {
    run: OilRun,
    vehicle: VehicleKind,
    every: u64,
    names: Vec<String>,
    version: u32,
    advantages: Vec<f64>,
}

/// What one training stretch publishes.
pub struct Publication {
    /// The network, on `/control_model`.
    pub model: ControlModel,
    /// The latest round's status, on `/oil/status` (none before the first round ends).
    pub status: Option<OilStatus>,
}

impl InProcessSupervisor {
    /// Trains `run` (its teachers named `names`), publishing every `every` steps.
    pub fn new(run: OilRun, vehicle: VehicleKind, every: u64, names: Vec<String>) -> InProcessSupervisor {
        InProcessSupervisor { run, vehicle, every: every.max(1), names, version: 0, advantages: Vec::new() }
    }

    /// True once the budget is spent.
    pub fn done(&self) -> bool {
        self.run.env_steps >= self.run.cfg.max_env_steps
    }

    /// The version of the last network handed out (0: none yet).
    pub fn version(&self) -> u32 {
        self.version
    }

    /// Trains the next `every` environment steps.
    pub fn train(&mut self) -> Result<(), NodeError> {
        let until = self.run.env_steps + self.every;
        self.run.run_until(until, &mut |_| {}).map_err(|e| NodeError::Training(e.to_string()))
    }

    /// The network as it stands and the latest round's status, stamped `stamp`.
    pub fn publication(&mut self, stamp: Time) -> Result<Publication, NodeError> {
        let weights = self.run.learner.trainer.weights();
        self.version += 1;
        let model = ModelRelease::trained(&weights, self.vehicle, self.version)?.message(self.version, stamp);
        let status = self.run.metrics.rows.last().map(|row| {
            self.advantages.push(row.advantage);
            OilStatus {
                header: Header::new(stamp, ""),
                round: self.run.rounds as u32,
                phase: "act".into(),
                teacher_names: self.names.clone(),
                teacher_values: self.run.last_teacher_values.clone(),
                selected_teacher: row.teacher,
                learner_value: row.learner_value,
                advantage: row.advantage,
                env_steps: self.run.env_steps,
            }
        });
        tracing::info!(version = self.version, env_steps = self.run.env_steps, rounds = self.run.rounds, "model ready");
        Ok(Publication { model, status })
    }

    /// What the node prints on exit.
    pub fn summary(&self, name: &str, last_model_taken: bool) -> serde_json::Value {
        let r = &self.run;
        serde_json::json!({ "node": name, "rollouts": "in_process", "models_published": self.version, "env_steps": r.env_steps, "rounds": r.rounds, "advantages": self.advantages, "chosen": r.chosen, "last_model_taken": last_model_taken })
    }
}

/// The supervisor's own bag: its two topics.
struct History {
    writer: BagWriter<BufWriter<File>>,
    models: u16,
    status: u16,
}

impl History {
    fn create(path: &std::path::Path) -> Result<History, NodeError> {
        crate::out_path::create_parent(path)?;
        let mut writer = BagWriter::create(path, &BagOptions::default())?;
        let models = writer.add_topic::<ControlModel>(topics::CONTROL_MODEL.name, &QosDescription::of(topics::CONTROL_MODEL.qos))?;
        let status = writer.add_topic::<OilStatus>(topics::OIL_STATUS.name, &QosDescription::of(topics::OIL_STATUS.qos))?;
        Ok(History { writer, models, status })
    }
}

/// Writes into the supervisor's bag, when it keeps one.
fn record(history: &Rc<RefCell<Option<History>>>, write: &mut dyn FnMut(&mut History) -> Result<(), NodeError>) -> Result<(), NodeError> {
    match history.borrow_mut().as_mut() {
        Some(h) => write(h),
        None => Ok(()),
    }
}

/// What both ways of rolling out share.
struct Shell {
    node: RosNode,
    status: Publisher<OilStatus>,
    clock: NodeClock,
    history: Rc<RefCell<Option<History>>>,
    stop: Arc<AtomicBool>,
    /// The teachers' names, in the run's order.
    names: Vec<String>,
}

impl Shell {
    /// Publishes `msg` on `/oil/status` and records it.
    fn publish_status(&self, msg: OilStatus) {
        if let Err(e) = record(&self.history, &mut |h| {
            let t = crate::wall_clock_ns();
            h.writer.write(h.status, &msg, t, t)?;
            Ok(h.writer.flush()?)
        }) {
            tracing::warn!(error = %e, "status not recorded");
        }
        if let Err(e) = self.status.publish(msg) {
            tracing::warn!(error = %e, "status not published");
        }
    }
}

/// `supervisor` from its command line: `vehicle` and [`SupervisorParams`],
/// OIL's configuration from the file's `supervisor` section, trained on the
/// committed training tracks; prints its summary.
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<SupervisorParams>(args)?;
    let params: SupervisorParams = config.params("supervisor")?;
    let vehicle = config.vehicle;
    let mut cfg = run_config(&config.file, &config.overrides, vehicle)?;
    cfg.train.seed = params.seed;
    cfg.max_env_steps = params.max_env_steps.unwrap_or(cfg.max_env_steps);
    let tracks = load_tracks(vehicle, &[], Split::Train)?;
    let all = || (1..=NUM_TEACHERS).map(|k| config.teacher(k)).collect();
    let numbers = resolve_teachers(&params.teachers, &all, &config.sim, &cfg, &tracks)?;
    let teachers: Vec<BoxedPolicy> = numbers.iter().map(|k| config.teacher(*k)).collect::<Result<_, _>>()?;
    let names: Vec<String> = teachers.iter().map(|t| t.name().to_string()).collect();
    let mut exec = Executor::new(None)?;
    let stop = exec.stop_flag();
    let mut node = RosNode::new("supervisor", config.ros_for("supervisor")?)?;
    // Over the graph it reports while it waits for the other nodes; in process, between rounds.
    exec.report_health(&mut node, vehicle.as_str())?;
    let status = node.publish_on::<OilStatus>(&topics::OIL_STATUS)?;
    let clock = NodeClock::new(&mut node, config.get("use_sim_time", false)?)?;
    let history = Rc::new(RefCell::new(match &params.bag {
        Some(p) => Some(History::create(std::path::Path::new(p))?),
        None => None,
    }));
    let parameters = (ParameterServices::new(&mut node, &mut exec)?, config.parameter_table("supervisor", &params, &|_| false)?);
    let mut shell = Shell { node, status, clock, history, stop, names };
    let summary = match params.rollouts {
        Rollouts::Graph => {
            if vehicle == VehicleKind::Uav && cfg.oil.missed_gate_terminal {
                // The simulator node's rollouts end only where its own state says so.
                tracing::warn!("rollouts:=graph: a missed gate does not end a rollout over the graph (supervisor.oil.missed_gate_terminal applies to in_process and workers rollouts)");
            }
            let timeout = Duration::from_secs_f64(params.timeout_s.max(0.1));
            let plan = GraphPlan { teacher_ids: numbers, tracks: tracks.iter().map(|t| t.name().to_string()).collect(), timeout };
            over_graph(&mut shell, exec, vehicle, cfg, plan, parameters)
        }
        Rollouts::Workers => {
            let plan = WorkerPlan {
                vehicle,
                teacher_ids: numbers,
                config_digest: config.rollout_digest()?,
                dispatch: DispatchConfig {
                    job_timeout: Duration::from_secs_f64(params.worker_timeout_s.max(0.01)),
                    worker_lost_after: Duration::from_secs_f64(params.worker_lost_s.max(0.01)),
                    in_flight: params.in_flight.max(1),
                    max_attempts: 5,
                },
                alone_timeout: Duration::from_secs_f64(params.timeout_s.max(0.1)),
            };
            on_workers(&mut shell, exec, vehicle, (cfg, config.sim.clone(), tracks, teachers), plan, parameters)
        }
        Rollouts::InProcess => {
            let run = OilRun::new(vehicle, cfg, config.sim.clone(), tracks, teachers);
            let logic = InProcessSupervisor::new(run, vehicle, params.publish_every, shell.names.clone());
            in_process(&mut shell, exec, parameters, logic, Duration::from_secs_f64(params.hold_s.max(0.0)))
        }
    };
    // The bag is finished whether the run succeeded or not: what it holds stays readable.
    if let Some(h) = shell.history.borrow_mut().take() {
        h.writer.finish()?;
    }
    let summary = summary?;
    if params.rollouts != Rollouts::InProcess {
        // Give late subscribers of the latched model a moment before leaving.
        std::thread::sleep(Duration::from_millis(500));
    }
    print_summary(&summary);
    Ok(())
}

/// A network's callback that records it in the supervisor's bag.
fn recording_models(shell: &Shell) -> Box<dyn FnMut(&ControlModel)> {
    let h = Rc::clone(&shell.history);
    Box::new(move |m: &ControlModel| {
        let t = crate::wall_clock_ns();
        if let Err(e) = record(&h, &mut |h| Ok(h.writer.write(h.models, m, t, t)?)) {
            tracing::warn!(error = %e, "model not recorded");
        }
    })
}

/// What a run in another world reports.
struct Trained {
    run: OilRun,
    /// A per observe phase.
    advantages: Vec<f64>,
    seconds: f64,
}

/// Trains `run`, publishing a status per phase; `how` names its world in errors.
fn train_in(shell: &mut Shell, mut run: OilRun, how: &str) -> Result<Trained, NodeError> {
    let started = Instant::now();
    let mut advantages = Vec::new();
    let mut on_phase = |r: &PhaseReport| {
        if r.phase == Phase::Observe {
            advantages.push(r.advantage());
        }
        match shell.clock.wait_now(Duration::from_secs(10)) {
            Ok(stamp) => shell.publish_status(status_message(r, &shell.names, stamp)),
            Err(e) => tracing::warn!(error = %e, "no clock: status not published"),
        }
        if r.phase == Phase::Act {
            tracing::info!(round = r.round, env_steps = r.env_steps, advantage = r.advantage(), model = r.model_version, "round done");
        }
    };
    match run.run(&mut on_phase) {
        Ok(()) | Err(WorldError::Stopped) => {}
        Err(WorldError::Failed(e)) => return Err(NodeError::Training(format!("OIL {how}: {e}"))),
    }
    Ok(Trained { run, advantages, seconds: started.elapsed().as_secs_f64() })
}

/// OIL over the graph: the simulator, the teachers and the control node are other nodes.
fn over_graph(
    shell: &mut Shell,
    exec: Executor,
    vehicle: VehicleKind,
    cfg: RunConfig,
    plan: GraphPlan,
    (services, table): (ParameterServices, ParameterTable),
) -> Result<serde_json::Value, NodeError> {
    let counts = Rc::new(RefCell::new(GraphCounts::default()));
    let on_model = recording_models(shell);
    let world = GraphWorld::new(&mut shell.node, vehicle, plan, exec, on_model, Rc::clone(&counts))?.serving(services, table);
    let Trained { run, advantages, seconds } = train_in(shell, OilRun::with_world(vehicle, cfg, Box::new(world)), "over the graph")?;
    let counts = counts.borrow().clone();
    Ok(serde_json::json!({
        "node": shell.node.name(), "rollouts": "graph", "models_published": run.model_version, "env_steps": run.env_steps,
        "rounds": run.rounds, "advantages": advantages, "chosen": run.chosen, "graph_steps": counts.steps,
        "graph_steps_per_s": counts.steps as f64 / seconds.max(1e-9), "sim_requests": counts.requests,
        "graph_wait_s": counts.wait_s, "models_swapped": counts.models, "seconds": seconds,
    }))
}

/// OIL on rollout workers: every rollout a job, s1 kept here.
fn on_workers(
    shell: &mut Shell,
    exec: Executor,
    vehicle: VehicleKind,
    (cfg, sim, tracks, teachers): (RunConfig, SimConfig, Vec<Track>, Vec<BoxedPolicy>),
    plan: WorkerPlan,
    (services, table): (ParameterServices, ParameterTable),
) -> Result<serde_json::Value, NodeError> {
    let traffic = Rc::new(RefCell::new(TransportCounts::default()));
    let on_model = recording_models(shell);
    let transport = DdsWorkers::new(&mut shell.node, vehicle, exec, on_model, Rc::clone(&traffic))?.serving(services, table);
    let counts = Rc::new(RefCell::new(WorkerCounts::default()));
    let shared = Rc::clone(&counts);
    let run =
        OilRun::around_local_world(vehicle, cfg, sim, tracks, teachers, |local| Box::new(WorkerWorld::new(local, plan, transport, shared)));
    let Trained { run, advantages, seconds } = train_in(shell, run, "on rollout workers")?;
    let counts = counts.borrow().clone();
    let traffic = traffic.borrow().clone();
    Ok(serde_json::json!({
        "node": shell.node.name(), "rollouts": "workers", "models_published": run.model_version, "env_steps": run.env_steps,
        "rounds": run.rounds, "advantages": advantages, "chosen": run.chosen, "workers": counts.workers, "ignored_workers": counts.ignored,
        "worker_steps": counts.worker_steps, "dispatch": counts.dispatch, "traffic": traffic, "wait_s": counts.wait_s,
        "env_steps_per_s": run.env_steps as f64 / seconds.max(1e-9), "seconds": seconds,
    }))
}

/// OIL on the supervisor's own simulator copies (`logic`); at the end it
/// waits up to `hold` for a control node to answer the last network.
fn in_process(
    shell: &mut Shell,
    mut exec: Executor,
    (mut services, mut table): (ParameterServices, ParameterTable),
    mut logic: InProcessSupervisor,
    hold: Duration,
) -> Result<serde_json::Value, NodeError> {
    let models = shell.node.publish_on::<ControlModel>(&topics::CONTROL_MODEL)?;
    // Control nodes answer every model they receive; the last one is waited for (see below).
    let answers = shell.node.subscribe_to::<ModelStatus>(&topics::CONTROL_MODEL_STATUS)?;
    while !shell.stop.load(Ordering::Relaxed) && !logic.done() {
        logic.train()?;
        let stamp = shell.clock.wait_now(Duration::from_secs(10))?;
        let Publication { model, status } = logic.publication(stamp)?;
        record(&shell.history, &mut |h| {
            let t = crate::wall_clock_ns();
            Ok(h.writer.write(h.models, &model, t, t)?)
        })?;
        if let Err(e) = models.publish(model) {
            tracing::warn!(error = %e, "model not published");
        }
        if let Some(status) = status {
            shell.publish_status(status);
        }
        exec.health().total("models_published", logic.version() as u64);
        exec.report_if_due();
        // Training blocks this thread: requests are answered between rounds.
        services.serve(&mut table, &mut |_| Err("the supervisor's parameters take effect when it starts".into()));
    }
    let version = logic.version();
    let last_model_taken = version > 0 && last_model_answered(&answers, version, hold, &shell.stop);
    Ok(logic.summary(shell.node.name(), last_model_taken))
}

/// Waits up to `hold` for a control node's answer to model `version` on
/// `/control/model_status`. The last model is published just before the
/// supervisor leaves, and a reliable writer that has gone cannot resend
/// what a busy reader dropped: waiting for the answer (not a fixed pause)
/// is what makes the last model reach the control node. True if one came.
fn last_model_answered(answers: &Subscription<ModelStatus>, version: u32, hold: Duration, stop: &AtomicBool) -> bool {
    let start = Instant::now();
    while start.elapsed() < hold && !stop.load(Ordering::Relaxed) {
        while let Ok(Some((status, _))) = answers.take() {
            if status.version == version {
                return true;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    tracing::warn!(version, hold_s = hold.as_secs_f64(), "no control node answered the last model");
    false
}

/// The OilStatus message of one phase.
pub fn status_message(r: &PhaseReport, names: &[String], stamp: Time) -> OilStatus {
    OilStatus {
        header: Header::new(stamp, ""),
        round: r.round as u32,
        phase: r.phase.as_str().into(),
        teacher_names: names.to_vec(),
        teacher_values: r.teacher_values.to_vec(),
        selected_teacher: r.selected as i32,
        learner_value: r.learner_value,
        advantage: r.advantage(),
        env_steps: r.env_steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car_file() -> ParamFile {
        crate::config::read_param_file(None, VehicleKind::Car).unwrap()
    }

    #[test]
    fn teachers_are_all_a_list_or_refused_by_number() {
        let never = || -> Result<Vec<BoxedPolicy>, NodeError> { panic!("only `best` ranks the teachers") };
        let (sim, cfg) = (SimConfig::for_vehicle(VehicleKind::Car), RunConfig::for_vehicle(VehicleKind::Car));
        assert_eq!(resolve_teachers("all", &never, &sim, &cfg, &[]).unwrap(), vec![1, 2, 3, 4, 5]);
        assert_eq!(resolve_teachers(" 1, 3,4", &never, &sim, &cfg, &[]).unwrap(), vec![1, 3, 4]);
        let err = resolve_teachers("1,6", &never, &sim, &cfg, &[]).err().unwrap().to_string();
        assert!(err.contains("teacher 6 does not exist"), "{err}");
        let err = resolve_teachers("two", &never, &sim, &cfg, &[]).err().unwrap().to_string();
        assert!(err.contains("`two`"), "{err}");
    }

    #[test]
    fn oils_configuration_leaves_out_the_nodes_own_parameters_and_refuses_unknown_ones() {
        let cfg =
            run_config(&car_file(), &["supervisor.rollouts:=graph".into(), "supervisor.max_env_steps:=1234".into()], VehicleKind::Car)
                .unwrap();
        assert_eq!(cfg.max_env_steps, 1234);
        let err = run_config(&car_file(), &["supervisor.oil.rollout_stepz:=3".into()], VehicleKind::Car).err().unwrap().to_string();
        assert!(err.contains("rollout_stepz"), "{err}");
    }

    #[test]
    fn the_in_process_supervisor_hands_out_a_numbered_network_and_a_status_per_stretch() {
        let file = car_file();
        let mut cfg = run_config(&file, &[], VehicleKind::Car).unwrap();
        // A round rolls out every teacher and the learner N steps: three rounds' worth, one network after each.
        cfg.max_env_steps = 3 * 3 * cfg.oil.rollout_steps as u64;
        let sim = crate::config::sim_config(&file, &[], VehicleKind::Car).unwrap();
        let teachers: Vec<BoxedPolicy> = [1, 3].iter().map(|k| crate::config::teacher(&file, &[], VehicleKind::Car, *k).unwrap()).collect();
        let tracks = load_tracks(VehicleKind::Car, &[], Split::Train).unwrap();
        let run = OilRun::new(VehicleKind::Car, cfg.clone(), sim, tracks, teachers);
        let mut node = InProcessSupervisor::new(run, VehicleKind::Car, 1, vec!["teacher1".into(), "teacher3".into()]);
        let mut versions = Vec::new();
        while !node.done() {
            node.train().unwrap();
            let p = node.publication(Time::from_secs_f64(versions.len() as f64)).unwrap();
            assert_eq!((p.model.format.as_str(), p.model.vehicle.as_str()), ("onnx", "car"));
            assert!(!p.model.data.is_empty());
            if let Some(s) = &p.status {
                assert_eq!(s.teacher_names, ["teacher1", "teacher3"]);
                assert_eq!(s.teacher_values.len(), 2);
            }
            versions.push(p.model.version);
        }
        assert!(versions.len() >= 2 && versions.windows(2).all(|w| w[1] == w[0] + 1), "{versions:?}");
        let s = node.summary("supervisor", false);
        assert_eq!(s["models_published"].as_u64(), Some(versions.len() as u64));
        assert!(s["env_steps"].as_u64().unwrap() >= cfg.max_env_steps);
    }
}
