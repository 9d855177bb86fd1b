//! A trained model on disk: `model.onnx` (what nodes run, with tract-onnx),
//! `model.safetensors` (the weights), `model.json` (what it is), `config.json`
//! (the resolved configuration), `metrics.csv` and `learning_curve.png`.
//! Errors name the file.

use crate::{LearnError, MlpWeights, OnnxPolicy, FEATURE_VERSION};
use oil_core::{BoxedPolicy, VehicleKind};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// `model.json`: what a model directory holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelInfo {
    /// The vehicle it drives.
    pub vehicle: VehicleKind,
    /// How it was trained: oil, bc, dagger or ddpg.
    pub algorithm: String,
    /// Teacher numbers (1-based) it learned from.
    pub teachers: Vec<usize>,
    /// The training seed.
    pub seed: u64,
    /// Environment steps it was trained for.
    pub env_steps: u64,
    /// Gradient updates made.
    pub updates: u64,
    /// Samples in its final dataset.
    pub samples: usize,
    /// Feature-vector length.
    pub inputs: usize,
    /// Command length.
    pub outputs: usize,
    /// The feature layout it was trained on ([`crate::FEATURE_VERSION`]).
    pub feature_version: u32,
}

fn io(what: &str, path: PathBuf) -> impl FnOnce(std::io::Error) -> LearnError {
    let what = what.to_string();
    move |source| LearnError::Io { what, path, source }
}

fn json(e: serde_json::Error) -> LearnError {
    LearnError::ModelDir(format!("JSON: {e}"))
}

/// Writes every file of a model directory.
pub fn save(dir: &Path, info: &ModelInfo, weights: &MlpWeights, config: &serde_json::Value, metrics_csv: &str) -> Result<(), LearnError> {
    std::fs::create_dir_all(dir).map_err(io("creating", dir.to_path_buf()))?;
    let write = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).map_err(io("writing", dir.join(name)));
    let doc = serde_json::to_string(info).map_err(json)?;
    write("model.onnx", &crate::onnx::to_onnx(weights, &doc)?)?;
    let meta = HashMap::from([("oil".to_string(), doc)]);
    write("model.safetensors", &crate::store::to_safetensors(weights, meta)?)?;
    write("model.json", serde_json::to_string_pretty(info).map_err(json)?.as_bytes())?;
    write("config.json", serde_json::to_string_pretty(config).map_err(json)?.as_bytes())?;
    write("metrics.csv", metrics_csv.as_bytes())?;
    Ok(())
}

/// Reads `model.json` of `dir`.
pub fn info(dir: &Path) -> Result<ModelInfo, LearnError> {
    let p = dir.join("model.json");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| LearnError::ModelDir(format!("reading {} (is {} a model directory?): {e}", p.display(), dir.display())))?;
    serde_json::from_str(&text).map_err(|e| LearnError::ModelDir(format!("{}: not a model description: {e}", p.display())))
}

/// The model of `dir` as a tract-onnx policy for `vehicle`.
pub fn load_policy(dir: &Path, vehicle: VehicleKind) -> Result<BoxedPolicy, LearnError> {
    let info = info(dir)?;
    if info.vehicle != vehicle {
        return Err(LearnError::ModelDir(format!("{} is a {} model, not a {vehicle} one", dir.display(), info.vehicle)));
    }
    if info.feature_version != FEATURE_VERSION {
        return Err(LearnError::ModelDir(format!(
            "{} uses feature version {}, this build uses {FEATURE_VERSION}: retrain it",
            dir.display(),
            info.feature_version
        )));
    }
    let p = dir.join("model.onnx");
    let bytes = std::fs::read(&p).map_err(io("reading", p.clone()))?;
    let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "model".into());
    let policy = OnnxPolicy::from_bytes(name, vehicle, &bytes, info.inputs)
        .map_err(|e| LearnError::ModelDir(format!("loading {}: {e}", p.display())))?;
    Ok(Box::new(policy))
}
