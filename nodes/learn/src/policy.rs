//! The learned controller as a [`Policy`]: in-process on plain weights
//! ([`MlpPolicy`], for training rollouts) or from an ONNX file through
//! tract-onnx ([`OnnxPolicy`], for deployment). Both turn a non-finite
//! observation or output into the vehicle's safe command.

use crate::features::features;
use crate::mlp::MlpWeights;
use crate::LearnError;
use oil_core::{BoxedPolicy, Command, Observation, Policy, VehicleKind};
use std::sync::Arc;
use tract_onnx::prelude::*;

/// The command a network gives for `obs`: the safe command when the
/// observation is not finite, inference fails or the output is unusable.
fn act_with(name: &str, vehicle: VehicleKind, obs: &Observation, run: impl FnOnce(&[f32]) -> Result<Vec<f32>, LearnError>) -> Command {
    if !obs.is_finite() {
        return Command::safe(vehicle);
    }
    match run(&features(vehicle, obs)).and_then(|out| Command::from_slice(vehicle, &out).map_err(|e| LearnError::Onnx(e.to_string()))) {
        Ok(c) => c.sanitized(vehicle).0,
        Err(e) => {
            tracing::warn!(policy = name, error = %e, "no usable network output; safe command");
            Command::safe(vehicle)
        }
    }
}

/// The network on plain weights.
#[derive(Clone)]
pub struct MlpPolicy {
    name: String,
    vehicle: VehicleKind,
    weights: Arc<MlpWeights>,
}

impl MlpPolicy {
    /// The network it runs.
    pub fn weights(&self) -> &MlpWeights {
        &self.weights
    }

    /// A policy running `weights` for `vehicle`.
    pub fn new(name: impl Into<String>, vehicle: VehicleKind, weights: MlpWeights) -> MlpPolicy {
        MlpPolicy { name: name.into(), vehicle, weights: Arc::new(weights) }
    }

    /// The raw network output for `obs`.
    pub fn output(&self, obs: &Observation) -> Vec<f32> {
        self.weights.forward(&features(self.vehicle, obs))
    }
}

impl Policy for MlpPolicy {
    fn name(&self) -> &str {
        &self.name
    }
    fn vehicle(&self) -> VehicleKind {
        self.vehicle
    }
    fn act(&mut self, obs: &Observation, _dt: f32) -> Command {
        act_with(&self.name, self.vehicle, obs, |x| Ok(self.weights.forward(x)))
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

type Plan = Arc<TypedRunnableModel>;

/// The network from an ONNX file, run by tract-onnx with an optimised plan for one input row.
#[derive(Clone)]
pub struct OnnxPolicy {
    name: String,
    vehicle: VehicleKind,
    inputs: usize,
    plan: Plan,
}

impl OnnxPolicy {
    /// Loads ONNX bytes taking `inputs` features.
    pub fn from_bytes(name: impl Into<String>, vehicle: VehicleKind, bytes: &[u8], inputs: usize) -> Result<OnnxPolicy, LearnError> {
        let err = |e: TractError| LearnError::Onnx(format!("{e:#}"));
        // tract panics on some malformed models (found by oil-fuzz's control_onnx target): a model
        // from outside that does not load is refused, the node goes on.
        let plan = oil_core::guard::catch_panic("loading the ONNX model", || {
            tract_onnx::onnx()
                .model_for_read(&mut std::io::Cursor::new(bytes))
                .map_err(err)?
                .with_input_fact(0, f32::fact([1, inputs]).into())
                .map_err(err)?
                .into_optimized()
                .map_err(err)?
                .into_runnable()
                .map_err(err)
        })
        .map_err(LearnError::Onnx)??;
        let policy = OnnxPolicy { name: name.into(), vehicle, inputs, plan };
        let out = policy.run(&vec![0.0; inputs])?;
        if out.len() != vehicle.command_len() {
            return Err(LearnError::Onnx(format!("model gives {} outputs, a {vehicle} command has {}", out.len(), vehicle.command_len())));
        }
        Ok(policy)
    }

    /// Runs the model on one feature row.
    pub fn run(&self, x: &[f32]) -> Result<Vec<f32>, LearnError> {
        let err = |e: TractError| LearnError::Onnx(format!("{e:#}"));
        let input = Tensor::from_shape(&[1, self.inputs], x).map_err(err)?;
        let out = oil_core::guard::catch_panic("running the ONNX model", || self.plan.run(tvec!(input.into())))
            .map_err(LearnError::Onnx)?
            .map_err(err)?;
        // A model without an output (oil-fuzz's control_onnx, seed 1, input 47124) is an error, not an index panic.
        let first = out.first().ok_or_else(|| LearnError::Onnx("the model has no output".into()))?;
        let view = first.to_plain_array_view::<f32>().map_err(err)?;
        Ok(view.iter().copied().collect())
    }
}

impl Policy for OnnxPolicy {
    fn name(&self) -> &str {
        &self.name
    }
    fn vehicle(&self) -> VehicleKind {
        self.vehicle
    }
    fn act(&mut self, obs: &Observation, _dt: f32) -> Command {
        act_with(&self.name, self.vehicle, obs, |x| self.run(x))
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}
