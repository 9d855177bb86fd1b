//! `oil node supervisor`: online OIL. Trains the controller with OIL
//! (Algorithm 1, `oil-train`) from the PID teachers on the training tracks
//! and, every `publish_every` environment steps, publishes the network as an
//! oil_msgs/ControlModel on `/control_model` (latched; the control node swaps
//! it in while it drives) and the latest observation round as
//! oil_msgs/OilStatus on `/oil/status`.
//!
//! This first version runs the observe and rehearse rollouts on its own
//! in-process copies of the simulator (snapshots are in-memory clones), not
//! through the graph's simulator node; the models and the status go over DDS.
//!
//! Own parameters: `vehicle`, `teachers` (all, best or a list like 1,3,4),
//! `max_env_steps` (default: the `supervisor` section), `publish_every`
//! (default 50000), `seed`, `bag` (a ROS 2 MCAP file that gets every model
//! and status it publishes, a chunk per publication, finished on exit: the
//! training's history, which `oil bag play` can push to a controller again).

use super::{shutdown_flag, stopping, NodeSetup};
use crate::commands::train::{resolve_teachers, run_config};
use crate::defaults::Split;
use crate::setup::load_tracks;
use anyhow::{Context, Result};
use oil_bag::{BagOptions, BagWriter, QosDescription};
use oil_core::BoxedPolicy;
use oil_msgs::oil_msgs::{ControlModel, OilStatus};
use oil_msgs::std_msgs::Header;
use oil_ros::{qos, NodeClock, RosNode};
use oil_train::OilRun;
use std::fs::File;
use std::io::BufWriter;
use std::time::Duration;

const OWN: &[&str] = &["teachers", "max_env_steps", "publish_every", "seed", "bag"];

/// The supervisor's own bag: its two topics.
struct History {
    writer: BagWriter<BufWriter<File>>,
    models: u16,
    status: u16,
}

impl History {
    fn create(path: &std::path::Path) -> Result<History> {
        let mut writer = BagWriter::create(path, &BagOptions::default())?;
        let models =
            writer.add_topic::<ControlModel>("/control_model", &QosDescription { reliable: true, transient_local: true, depth: 1 })?;
        let status = writer.add_topic::<OilStatus>("/oil/status", &QosDescription { reliable: true, transient_local: false, depth: 10 })?;
        Ok(History { writer, models, status })
    }
}

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let vehicle = ns.setup.vehicle;
    let mut cfg = run_config(&ns.setup)?;
    cfg.train.seed = ns.get("seed", 0u64)?;
    cfg.max_env_steps = ns.get("max_env_steps", cfg.max_env_steps)?;
    let every: u64 = ns.get::<u64>("publish_every", 50_000)?.max(1);
    let tracks = load_tracks(vehicle, &[], Split::Train)?;
    let numbers = resolve_teachers(&ns.setup, &ns.get("teachers", "all".to_string())?, &cfg, &tracks)?;
    let teachers: Vec<BoxedPolicy> = numbers.iter().map(|k| ns.setup.teacher(*k)).collect::<Result<_>>()?;
    let names: Vec<String> = teachers.iter().map(|t| t.name().to_string()).collect();
    let stop = shutdown_flag()?;
    let mut node = RosNode::new("supervisor", ns.ros.clone())?;
    let models = node.publisher::<ControlModel>("/control_model", qos::latched())?;
    let status = node.publisher::<OilStatus>("/oil/status", qos::commands())?;
    let mut clock = NodeClock::new(&mut node, ns.get("use_sim_time", false)?)?;
    let mut history = match ns.own.get("bag") {
        Some(p) => Some(History::create(std::path::Path::new(p)).with_context(|| format!("bag:={p}"))?),
        None => None,
    };
    let mut run = OilRun::new(vehicle, cfg.clone(), ns.setup.sim.clone(), tracks, teachers);
    let (mut version, mut advantages) = (0u32, Vec::new());
    while !stopping(&stop) && run.env_steps < cfg.max_env_steps {
        run.run_until(run.env_steps + every, &mut |_| {});
        let stamp = clock.wait_now(Duration::from_secs(10))?;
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
        if let Some(h) = &mut history {
            let t = super::wall_clock_ns();
            h.writer.write(h.models, &model, t, t)?;
        }
        if let Err(e) = models.publish(model) {
            tracing::warn!(error = %e, "model not published");
        }
        if let Some(row) = run.metrics.rows.last() {
            advantages.push(row.advantage);
            let msg = OilStatus {
                header: Header::new(stamp, ""),
                round: run.rounds as u32,
                phase: "act".into(),
                teacher_names: names.clone(),
                teacher_values: run.last_teacher_values.clone(),
                selected_teacher: row.teacher,
                learner_value: row.learner_value,
                advantage: row.advantage,
                env_steps: run.env_steps,
            };
            if let Some(h) = &mut history {
                let t = super::wall_clock_ns();
                h.writer.write(h.status, &msg, t, t)?;
            }
            if let Err(e) = status.publish(msg) {
                tracing::warn!(error = %e, "status not published");
            }
        }
        if let Some(h) = &mut history {
            h.writer.flush()?;
        }
        tracing::info!(version, env_steps = run.env_steps, rounds = run.rounds, "model published");
    }
    if let Some(h) = history {
        h.writer.finish()?;
    }
    // Give late subscribers of the latched model a moment before leaving.
    std::thread::sleep(Duration::from_millis(500));
    println!(
        "{}",
        serde_json::json!({ "node": node.name(), "models_published": version, "env_steps": run.env_steps, "rounds": run.rounds, "advantages": advantages, "chosen": run.chosen })
    );
    Ok(())
}
