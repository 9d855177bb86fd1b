//! A trained model on disk: `model.onnx` (what nodes run, with tract-onnx),
//! `model.safetensors` (the weights), `model.json` (what it is), `config.json`
//! (the resolved configuration), `metrics.csv` and `learning_curve.png`.

use anyhow::{bail, Context, Result};
use oil_core::{BoxedPolicy, VehicleKind};
use oil_learn::{MlpWeights, OnnxPolicy, FEATURE_VERSION};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// `model.json`: what a model directory holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelInfo {
    pub vehicle: VehicleKind,
    pub algorithm: String,
    /// Teacher numbers (1-based) it learned from.
    pub teachers: Vec<usize>,
    pub seed: u64,
    pub env_steps: u64,
    pub updates: u64,
    pub samples: usize,
    pub inputs: usize,
    pub outputs: usize,
    pub feature_version: u32,
}

/// Writes every file of a model directory.
pub fn save(dir: &Path, info: &ModelInfo, weights: &MlpWeights, config: &serde_json::Value, metrics_csv: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let write =
        |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).with_context(|| format!("writing {}", dir.join(name).display()));
    let doc = serde_json::to_string(info)?;
    write("model.onnx", &oil_learn::onnx::to_onnx(weights, &doc)?)?;
    let meta = HashMap::from([("oil".to_string(), doc)]);
    write("model.safetensors", &oil_learn::store::to_safetensors(weights, meta)?)?;
    write("model.json", serde_json::to_string_pretty(info)?.as_bytes())?;
    write("config.json", serde_json::to_string_pretty(config)?.as_bytes())?;
    write("metrics.csv", metrics_csv.as_bytes())?;
    Ok(())
}

/// Reads `model.json` of `dir`.
pub fn info(dir: &Path) -> Result<ModelInfo> {
    let p = dir.join("model.json");
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {} (is {} a model directory?)", p.display(), dir.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a model description", p.display()))
}

/// The model of `dir` as a tract-onnx policy for `vehicle`.
pub fn load_policy(dir: &Path, vehicle: VehicleKind) -> Result<BoxedPolicy> {
    let info = info(dir)?;
    if info.vehicle != vehicle {
        bail!("{} is a {} model, not a {vehicle} one", dir.display(), info.vehicle);
    }
    if info.feature_version != FEATURE_VERSION {
        bail!("{} uses feature version {}, this build uses {FEATURE_VERSION}: retrain it", dir.display(), info.feature_version);
    }
    let p = dir.join("model.onnx");
    let bytes = std::fs::read(&p).with_context(|| format!("reading {}", p.display()))?;
    let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "model".into());
    let policy = OnnxPolicy::from_bytes(name, vehicle, &bytes, info.inputs).with_context(|| format!("loading {}", p.display()))?;
    Ok(Box::new(policy))
}
