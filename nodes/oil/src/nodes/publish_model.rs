//! `oil node publish_model`: publishes a trained model directory as an
//! oil_msgs/ControlModel ([`oil_nodes::publish_model`]).
//!
//! Own parameters: `vehicle`, `use_sim_time` and [`PublishModelParams`]:
//! `model` (a model directory from `oil train`), `version` (default 1),
//! `hold_s` (default 5).

use super::NodeSetup;
use crate::model_dir;
use anyhow::{Context, Result};
use oil_nodes::publish_model::{self, ModelRelease, PublishModelParams};

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<PublishModelParams>(args)?;
    let params: PublishModelParams = ns.params("model_publisher")?;
    let dir = std::path::PathBuf::from(params.model.as_deref().context("parameter model:=DIR is required")?);
    let info = model_dir::info(&dir)?;
    let onnx = std::fs::read(dir.join("model.onnx")).with_context(|| format!("reading {}", dir.join("model.onnx").display()))?;
    let release = ModelRelease { vehicle: info.vehicle, feature_version: info.feature_version, onnx };
    publish_model::spin(&release, &params, ns.get("use_sim_time", false)?, ns.ros.clone())?;
    Ok(())
}
