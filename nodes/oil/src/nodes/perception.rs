//! `oil node perception`: the perception network ([`oil_nodes::perception`]).
//!
//! Own parameters: [`PerceptionParams`]: `model` (perception.onnx; its
//! input size and vehicle come from the file), `max_idle_s` (exit after
//! this long without images; 0 = never), `fit_frames` (for a real camera:
//! take bgr8, rgba8, bgra8 and mono8 too, at any resolution with the
//! model's aspect ratio, scaled to its size; default false: rgb8 of the
//! model's size only, as the simulator sends), `kernels` (`fastest`, the
//! default: our AVX-512 / AVX2 kernels where the CPU has them; `tract` or
//! `tract_as_written`: tract's alone, to rule ours out).

use super::NodeSetup;
use anyhow::{bail, Context, Result};
use oil_nodes::perception::{self, PerceptionNode, PerceptionParams};
use oil_perception::PerceptionModel;

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<PerceptionParams>(args)?;
    let params: PerceptionParams = ns.params("perception")?;
    let Some(file) = params.model.as_deref() else {
        bail!("parameter model:=FILE (a perception.onnx from `oil perception train`) is required")
    };
    let model =
        PerceptionModel::from_file_with(std::path::Path::new(file), params.kernels.into()).with_context(|| format!("model:={file}"))?;
    if ns.own.contains_key("vehicle") && model.vehicle() != ns.setup.vehicle {
        bail!("model:={file} is a {} model, the node was told vehicle:={}", model.vehicle(), ns.setup.vehicle);
    }
    perception::spin(PerceptionNode::new(model, params.fit_frames), &params, ns.ros.clone())?;
    Ok(())
}
