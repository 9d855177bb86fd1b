//! `oil node control`: the learned controller as a ROS 2 node. Subscribes to
//! `/waypoints` and `/odom` and publishes its command, stamped like its
//! input, on `/control/cmd`; subscribes to `/control_model`
//! (oil_msgs/ControlModel, reliable + transient local) and swaps networks
//! when a new one arrives — the ONNX is loaded on a worker thread and swapped
//! in between two cycles, so no cycle is missed; a model of the wrong format,
//! vehicle or feature version, or one that does not load, is refused with a
//! warning and the running one stays. Every model received is answered on
//! `/control/model_status` (oil_msgs/ModelStatus, latched): swapped in and
//! driving, or refused and why — the OIL supervisor waits for it before it
//! lets the new network drive.
//!
//! Own parameters: `vehicle`, `model` (a model directory from `oil train`;
//! without one the node sends the safe command until a ControlModel comes),
//! `max_idle_s` (exit after this long without input; 0 = never). A Path that
//! is not five finite poses, or non-finite odometry, gets the safe command
//! (brake, or level hover) for its stamp, with a warning at most once a second.

use super::command_topics::CommandPub;
use super::{shutdown_flag, stopping, NodeSetup};
use crate::model_dir;
use anyhow::Result;
use oil_core::{BoxedPolicy, Command, Observation, VehicleKind};
use oil_learn::{OnnxPolicy, FEATURE_VERSION};
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{ControlModel, ModelStatus};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::{convert, ObservationSync, RosNode};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const OWN: &[&str] = &["model", "max_idle_s"];

/// Checks a ControlModel's header fields and loads its network.
pub fn load_model(m: &ControlModel, vehicle: VehicleKind) -> Result<OnnxPolicy, String> {
    if m.format != "onnx" {
        return Err(format!("format `{}`, this node runs `onnx`", m.format));
    }
    if m.vehicle != vehicle.as_str() {
        return Err(format!("a {} model, this node drives a {vehicle}", m.vehicle));
    }
    if m.feature_version != FEATURE_VERSION {
        return Err(format!("feature version {}, this build uses {FEATURE_VERSION}", m.feature_version));
    }
    OnnxPolicy::from_bytes(format!("model v{}", m.version), vehicle, &m.data, oil_learn::feature_len(vehicle)).map_err(|e| e.to_string())
}

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let vehicle = ns.setup.vehicle;
    let max_idle: f64 = ns.get("max_idle_s", 0.0)?;
    let mut policy: Option<BoxedPolicy> = match ns.own.get("model") {
        Some(dir) => Some(model_dir::load_policy(std::path::Path::new(dir), vehicle)?),
        None => None,
    };
    let stop = shutdown_flag()?;
    let mut node = RosNode::new("control", ns.ros.clone())?;
    let paths = node.subscribe_to::<Path>(&topics::WAYPOINTS)?;
    let odoms = node.subscribe_to::<Odometry>(&topics::ODOM)?;
    let models = node.subscribe_to::<ControlModel>(&topics::CONTROL_MODEL)?;
    let out = CommandPub::new(&mut node, vehicle, topics::CONTROL_CMD.name)?;
    let model_status = node.publish_on::<ModelStatus>(&topics::CONTROL_MODEL_STATUS)?;
    let answer = |version: u32, active: bool, message: String| {
        let now = oil_msgs::builtin_interfaces::Time::from_secs_f64(super::wall_clock_ns() as f64 * 1e-9);
        let status = ModelStatus { header: Header::new(now, ""), version, active, message };
        if let Err(e) = model_status.publish(status) {
            tracing::warn!(error = %e, "model status not published");
        }
    };
    // Models load on a worker thread; the loop picks the result up between cycles.
    let (to_loader, loader_in) = mpsc::channel::<ControlModel>();
    let (loaded_tx, loaded) = mpsc::channel::<(u32, Result<OnnxPolicy, String>)>();
    std::thread::spawn(move || {
        for m in loader_in {
            if loaded_tx.send((m.version, load_model(&m, vehicle))).is_err() {
                break;
            }
        }
    });
    let dt = ns.setup.sim.dt();
    let mut sync = ObservationSync::new();
    let (mut last_input, mut last_warning) = (Instant::now(), None::<Instant>);
    let (mut sent, mut safe, mut loaded_count, mut refused) = (0u64, 0u64, 0u64, 0u64);
    let mut version: Option<u32> = None;
    let warn = |msg: String, last_warning: &mut Option<Instant>| {
        if last_warning.is_none_or(|w| w.elapsed() > Duration::from_secs(1)) {
            tracing::warn!("{msg}");
            *last_warning = Some(Instant::now());
        }
    };
    while !stopping(&stop) {
        while let Ok(Some((m, _))) = models.take() {
            tracing::info!(version = m.version, bytes = m.data.len(), "control model received");
            let _ = to_loader.send(m);
        }
        while let Ok((v, r)) = loaded.try_recv() {
            match r {
                Ok(p) => {
                    policy = Some(Box::new(p));
                    version = Some(v);
                    loaded_count += 1;
                    tracing::info!(version = v, "control model swapped in");
                    answer(v, true, String::new());
                }
                Err(e) => {
                    refused += 1;
                    tracing::warn!(version = v, error = %e, "control model refused; the running one stays");
                    answer(v, false, e);
                }
            }
        }
        if super::drain_inputs(&paths, &odoms, &mut sync) {
            last_input = Instant::now();
        } else if max_idle > 0.0 && last_input.elapsed().as_secs_f64() > max_idle {
            break;
        }
        let Some((stamp, path, odom)) = sync.take_ready() else {
            std::thread::sleep(Duration::from_micros(50));
            continue;
        };
        if sync.take_restarted() {
            if let Some(p) = policy.as_mut() {
                p.reset();
            }
        }
        let obs: Result<Observation, String> = convert::observation(&path, &odom).map_err(|e| e.to_string());
        let cmd = match (&mut policy, obs) {
            (Some(p), Ok(o)) if o.is_finite() => p.act(&o, dt),
            (None, _) => {
                warn("no control model yet: safe command".into(), &mut last_warning);
                safe += 1;
                Command::safe(vehicle)
            }
            (_, Ok(_)) => {
                warn("non-finite odometry: safe command".into(), &mut last_warning);
                safe += 1;
                Command::safe(vehicle)
            }
            (_, Err(e)) => {
                warn(format!("waypoints unusable ({e}): safe command"), &mut last_warning);
                safe += 1;
                Command::safe(vehicle)
            }
        };
        out.send(&cmd, stamp);
        sent += 1;
    }
    println!(
        "{}",
        serde_json::json!({ "node": node.name(), "commands": sent, "safe_commands": safe, "models_loaded": loaded_count, "models_refused": refused, "model_version": version })
    );
    Ok(())
}
