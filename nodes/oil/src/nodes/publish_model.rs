//! `oil node publish_model`: publishes a trained model directory as an
//! oil_msgs/ControlModel on `/control_model` (reliable, transient local, so
//! control nodes started later receive it too) and stays up `hold_s`
//! seconds. What the OIL supervisor does after each training round, by hand.
//!
//! Own parameters: `vehicle`, `model` (a model directory from `oil train`),
//! `version` (default 1), `hold_s` (default 5), `use_sim_time` (stamp the
//! model with the time on `/clock`, waiting up to 10 s for it).

use super::{shutdown_flag, stopping, NodeSetup};
use crate::model_dir;
use anyhow::{Context, Result};
use oil_msgs::oil_msgs::ControlModel;
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::{NodeClock, RosNode};
use std::time::{Duration, Instant};

const OWN: &[&str] = &["model", "version", "hold_s"];

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let dir = std::path::PathBuf::from(ns.own.get("model").context("parameter model:=DIR is required")?);
    let info = model_dir::info(&dir)?;
    let bytes = std::fs::read(dir.join("model.onnx")).with_context(|| format!("reading {}", dir.join("model.onnx").display()))?;
    let version: u32 = ns.get("version", 1)?;
    let hold = Duration::from_secs_f64(ns.get("hold_s", 5.0f64)?);
    let stop = shutdown_flag()?;
    let mut node = RosNode::new("model_publisher", ns.ros.clone())?;
    let publisher = node.publish_on::<ControlModel>(&topics::CONTROL_MODEL)?;
    let mut clock = NodeClock::new(&mut node, ns.get("use_sim_time", false)?)?;
    let now = clock.wait_now(Duration::from_secs(10))?;
    let msg = ControlModel {
        header: Header::new(now, ""),
        format: "onnx".into(),
        version,
        vehicle: info.vehicle.as_str().into(),
        feature_version: info.feature_version,
        data: bytes,
    };
    let size = msg.data.len();
    publisher.publish(msg).map_err(|e| anyhow::anyhow!("publishing the model: {e}"))?;
    tracing::info!(version, bytes = size, stamp = now.as_secs_f64(), sim_time = clock.is_sim_time(), "control model published");
    let start = Instant::now();
    while !stopping(&stop) && start.elapsed() < hold {
        std::thread::sleep(Duration::from_millis(20));
    }
    println!("{}", serde_json::json!({ "node": node.name(), "version": version, "bytes": size, "stamp_s": now.as_secs_f64() }));
    Ok(())
}
