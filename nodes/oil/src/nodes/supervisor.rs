//! `oil node supervisor`: online OIL. Trains the controller with OIL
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
//! to wait for a node's answer, default 30), `seed`, `bag` (a ROS 2 MCAP file
//! that gets every model and status it publishes, flushed as it goes,
//! finished on exit: the training's history, which `oil bag play` can push to
//! a controller again).

use super::graph_world::{GraphCounts, GraphPlan, GraphWorld};
use super::{stopping, NodeSetup};
use crate::commands::train::{resolve_teachers, run_config};
use crate::defaults::Split;
use crate::setup::load_tracks;
use anyhow::{bail, Context, Result};
use oil_bag::{BagOptions, BagWriter, QosDescription};
use oil_core::{BoxedPolicy, VehicleKind};
use oil_msgs::oil_msgs::{ControlModel, ModelStatus, OilStatus};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_nodes::params::NodeParams;
use oil_ros::Executor;
use oil_ros::{NodeClock, RosNode};
use oil_train::{OilRun, Phase, PhaseReport, RunConfig, WorldError};
use ros2_client::{Publisher, Subscription};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::fs::File;
use std::io::BufWriter;
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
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
    pub rollouts: Rollouts,
    /// in_process: environment steps between two published models.
    pub publish_every: u64,
    /// in_process: how long to wait at the end for a control node to answer the last model, seconds.
    pub hold_s: f64,
    /// graph: how long to wait for a node's answer, seconds.
    pub timeout_s: f64,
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

/// The supervisor's own bag: its two topics.
struct History {
    writer: BagWriter<BufWriter<File>>,
    models: u16,
    status: u16,
}

impl History {
    fn create(path: &std::path::Path) -> Result<History> {
        oil_nodes::out_path::create_parent(path)?;
        let mut writer = BagWriter::create(path, &BagOptions::default())?;
        let models = writer.add_topic::<ControlModel>(topics::CONTROL_MODEL.name, &QosDescription::of(topics::CONTROL_MODEL.qos))?;
        let status = writer.add_topic::<OilStatus>(topics::OIL_STATUS.name, &QosDescription::of(topics::OIL_STATUS.qos))?;
        Ok(History { writer, models, status })
    }
}

/// Writes into the supervisor's bag, when it keeps one.
fn record(history: &Rc<RefCell<Option<History>>>, write: &mut dyn FnMut(&mut History) -> Result<()>) -> Result<()> {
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
            let t = oil_nodes::wall_clock_ns();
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

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<SupervisorParams>(args)?;
    let params: SupervisorParams = ns.config.params("supervisor")?;
    let vehicle = ns.setup.vehicle;
    let mut cfg = run_config(&ns.setup)?;
    cfg.train.seed = params.seed;
    cfg.max_env_steps = params.max_env_steps.unwrap_or(cfg.max_env_steps);
    let tracks = load_tracks(vehicle, &[], Split::Train)?;
    let numbers = resolve_teachers(&ns.setup, &params.teachers, &cfg, &tracks)?;
    let teachers: Vec<BoxedPolicy> = numbers.iter().map(|k| ns.setup.teacher(*k)).collect::<Result<_>>()?;
    let names: Vec<String> = teachers.iter().map(|t| t.name().to_string()).collect();
    let exec = Executor::new(None)?;
    let stop = exec.stop_flag();
    let mut node = RosNode::new("supervisor", ns.config.ros.clone())?;
    let status = node.publish_on::<OilStatus>(&topics::OIL_STATUS)?;
    let clock = NodeClock::new(&mut node, ns.get("use_sim_time", false)?)?;
    let history = Rc::new(RefCell::new(match &params.bag {
        Some(p) => Some(History::create(std::path::Path::new(p)).with_context(|| format!("bag:={p}"))?),
        None => None,
    }));
    let mut shell = Shell { node, status, clock, history, stop, names };
    let summary = if params.rollouts == Rollouts::Graph {
        if vehicle == VehicleKind::Uav && cfg.oil.missed_gate_terminal {
            // The simulator node's rollouts end only where its own state says so.
            tracing::warn!("rollouts:=graph: a missed gate does not end a rollout over the graph (supervisor.oil.missed_gate_terminal applies to in_process rollouts)");
        }
        let timeout = Duration::from_secs_f64(params.timeout_s.max(0.1));
        let plan = GraphPlan { teacher_ids: numbers, tracks: tracks.iter().map(|t| t.name().to_string()).collect(), timeout };
        over_graph(&mut shell, exec, vehicle, cfg, plan)
    } else {
        let every = params.publish_every.max(1);
        let run = OilRun::new(vehicle, cfg.clone(), ns.setup.sim.clone(), tracks, teachers);
        let hold = Duration::from_secs_f64(params.hold_s.max(0.0));
        in_process(&mut shell, vehicle, cfg, run, every, hold)
    };
    // The bag is finished whether the run succeeded or not: what it holds stays readable.
    if let Some(h) = shell.history.borrow_mut().take() {
        h.writer.finish()?;
    }
    let summary = summary?;
    if params.rollouts == Rollouts::Graph {
        // Give late subscribers of the latched model a moment before leaving.
        std::thread::sleep(Duration::from_millis(500));
    }
    println!("{summary}");
    Ok(())
}

/// OIL over the graph: the simulator, the teachers and the control node are other nodes.
fn over_graph(shell: &mut Shell, exec: Executor, vehicle: VehicleKind, cfg: RunConfig, plan: GraphPlan) -> Result<serde_json::Value> {
    let started = Instant::now();
    let counts = Rc::new(RefCell::new(GraphCounts::default()));
    let h = Rc::clone(&shell.history);
    let on_model = Box::new(move |m: &ControlModel| {
        let t = oil_nodes::wall_clock_ns();
        if let Err(e) = record(&h, &mut |h| Ok(h.writer.write(h.models, m, t, t)?)) {
            tracing::warn!(error = %e, "model not recorded");
        }
    });
    let world = GraphWorld::new(&mut shell.node, vehicle, plan, exec, on_model, Rc::clone(&counts))?;
    let mut run = OilRun::with_world(vehicle, cfg, Box::new(world));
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
        Err(WorldError::Failed(e)) => bail!("OIL over the graph: {e}"),
    }
    let counts = counts.borrow().clone();
    let seconds = started.elapsed().as_secs_f64();
    Ok(serde_json::json!({
        "node": shell.node.name(), "rollouts": "graph", "models_published": run.model_version, "env_steps": run.env_steps,
        "rounds": run.rounds, "advantages": advantages, "chosen": run.chosen, "graph_steps": counts.steps,
        "graph_steps_per_s": counts.steps as f64 / seconds.max(1e-9), "sim_requests": counts.requests,
        "graph_wait_s": counts.wait_s, "models_swapped": counts.models, "seconds": seconds,
    }))
}

/// OIL on the supervisor's own simulator copies; the network and the latest
/// round's status go out every `every` environment steps; at the end it
/// waits up to `hold` for a control node to answer the last network.
fn in_process(
    shell: &mut Shell,
    vehicle: VehicleKind,
    cfg: RunConfig,
    mut run: OilRun,
    every: u64,
    hold: Duration,
) -> Result<serde_json::Value> {
    let models = shell.node.publish_on::<ControlModel>(&topics::CONTROL_MODEL)?;
    // Control nodes answer every model they receive; the last one is waited for (see below).
    let answers = shell.node.subscribe_to::<ModelStatus>(&topics::CONTROL_MODEL_STATUS)?;
    let (mut version, mut advantages) = (0u32, Vec::new());
    while !stopping(&shell.stop) && run.env_steps < cfg.max_env_steps {
        run.run_until(run.env_steps + every, &mut |_| {})?;
        let stamp = shell.clock.wait_now(Duration::from_secs(10))?;
        let weights = run.learner.trainer.weights();
        version += 1;
        let data = oil_learn::onnx::to_onnx(&weights, &format!("OIL {vehicle} v{version}")).context("exporting the model")?;
        let model = ControlModel {
            header: Header::new(stamp, ""),
            format: "onnx".into(),
            version,
            vehicle: vehicle.as_str().into(),
            feature_version: oil_learn::FEATURE_VERSION,
            data,
        };
        record(&shell.history, &mut |h| {
            let t = oil_nodes::wall_clock_ns();
            Ok(h.writer.write(h.models, &model, t, t)?)
        })?;
        if let Err(e) = models.publish(model) {
            tracing::warn!(error = %e, "model not published");
        }
        if let Some(row) = run.metrics.rows.last() {
            advantages.push(row.advantage);
            shell.publish_status(OilStatus {
                header: Header::new(stamp, ""),
                round: run.rounds as u32,
                phase: "act".into(),
                teacher_names: shell.names.clone(),
                teacher_values: run.last_teacher_values.clone(),
                selected_teacher: row.teacher,
                learner_value: row.learner_value,
                advantage: row.advantage,
                env_steps: run.env_steps,
            });
        }
        tracing::info!(version, env_steps = run.env_steps, rounds = run.rounds, "model published");
    }
    let last_model_taken = version > 0 && last_model_answered(&answers, version, hold, &shell.stop);
    Ok(
        serde_json::json!({ "node": shell.node.name(), "rollouts": "in_process", "models_published": version, "env_steps": run.env_steps, "rounds": run.rounds, "advantages": advantages, "chosen": run.chosen, "last_model_taken": last_model_taken }),
    )
}

/// Waits up to `hold` for a control node's answer to model `version` on
/// `/control/model_status`. The last model is published just before the
/// supervisor leaves, and a reliable writer that has gone cannot resend
/// what a busy reader dropped: waiting for the answer (not a fixed pause)
/// is what makes the last model reach the control node. True if one came.
fn last_model_answered(answers: &Subscription<ModelStatus>, version: u32, hold: Duration, stop: &AtomicBool) -> bool {
    let start = Instant::now();
    while start.elapsed() < hold && !stopping(stop) {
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
fn status_message(r: &PhaseReport, names: &[String], stamp: oil_msgs::builtin_interfaces::Time) -> OilStatus {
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
