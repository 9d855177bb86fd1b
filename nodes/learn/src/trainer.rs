//! Training the control network with burn on the CPU (`flex` backend with
//! autodiff): the paper's MLP, L2 loss, Adam. Every random draw — weight
//! initialisation, dropout masks, minibatches — comes from the trainer's own
//! seeded generator, not burn's device-global one, so trainers running side by
//! side on several threads stay reproducible.

use crate::dataset::Dataset;
use crate::mlp::{Dense, MlpWeights};
use crate::HIDDEN;
use burn::module::{Module, Param};
use burn::nn::{Linear, Relu};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Training hyperparameters (paper: Adam, learning rate 1e-4, dropout 0.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Adam's step size (paper: 1e-4).
    pub learning_rate: f64,
    /// Samples per update.
    pub batch_size: usize,
    /// Dropout on the second hidden layer (paper: 0.5).
    pub dropout: f64,
    /// Seed of the initial weights, the batches and the dropout masks.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig { learning_rate: 1e-4, batch_size: 64, dropout: 0.5, seed: 0 }
    }
}

/// The paper's control MLP: {64, 32, 16} ReLU, dropout after the second hidden layer.
#[derive(Module, Debug)]
pub struct ControlNet {
    l1: Linear,
    l2: Linear,
    l3: Linear,
    out: Linear,
    relu: Relu,
}

/// A dense layer initialised like burn's default (uniform in +-1/sqrt(inputs)) from `rng`.
fn linear(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Linear {
    let bound = 1.0 / (inputs as f32).sqrt();
    let w: Vec<f32> = (0..inputs * outputs).map(|_| rng.random_range(-bound..bound)).collect();
    let b: Vec<f32> = (0..outputs).map(|_| rng.random_range(-bound..bound)).collect();
    Linear {
        weight: Param::from_data(TensorData::new(w, [inputs, outputs]), device),
        bias: Some(Param::from_data(TensorData::new(b, [outputs]), device)),
    }
}

impl ControlNet {
    pub(crate) fn new(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> ControlNet {
        ControlNet {
            l1: linear(inputs, HIDDEN[0], rng, device),
            l2: linear(HIDDEN[0], HIDDEN[1], rng, device),
            l3: linear(HIDDEN[1], HIDDEN[2], rng, device),
            out: linear(HIDDEN[2], outputs, rng, device),
            relu: Relu::new(),
        }
    }

    /// Forward pass on a batch `[n, inputs]`; `keep` is the dropout mask of the
    /// second hidden layer (already scaled by 1 / (1 - p)), none at inference.
    pub fn forward(&self, x: Tensor<2>, keep: Option<Tensor<2>>) -> Tensor<2> {
        let x = self.relu.forward(self.l1.forward(x));
        let mut x = self.relu.forward(self.l2.forward(x));
        if let Some(k) = keep {
            x = x * k;
        }
        let x = self.relu.forward(self.l3.forward(x));
        self.out.forward(x)
    }

    /// The layers as plain weights.
    pub fn weights(&self) -> MlpWeights {
        MlpWeights { layers: vec![dense(&self.l1), dense(&self.l2), dense(&self.l3), dense(&self.out)] }
    }
}

fn dense(l: &Linear) -> Dense {
    let w = l.weight.val();
    let [inputs, outputs] = w.dims();
    let weight = w.into_data().try_to_vec::<f32>().unwrap_or_default();
    let bias = l.bias.as_ref().map(|b| b.val().into_data().try_to_vec::<f32>().unwrap_or_default()).unwrap_or_else(|| vec![0.0; outputs]);
    Dense { inputs, outputs, weight, bias }
}

/// A control network being trained, with its optimizer state.
pub struct ControlTrainer {
    model: Option<ControlNet>,
    optim: ModuleOptimizer,
    cfg: TrainConfig,
    device: Device,
    rng: ChaCha8Rng,
    updates: u64,
}

impl ControlTrainer {
    /// A freshly initialised network for `inputs` features and `outputs` commands.
    pub fn new(inputs: usize, outputs: usize, cfg: TrainConfig) -> ControlTrainer {
        let device = Device::flex().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5EED_DA7A);
        let model = ControlNet::new(inputs, outputs, &mut rng, &device);
        ControlTrainer { model: Some(model), optim: AdamConfig::new().init(), cfg, device, rng, updates: 0 }
    }

    /// Gradient updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    fn tensor(&self, data: Vec<f32>, rows: usize, cols: usize) -> Tensor<2> {
        Tensor::from_data(TensorData::new(data, [rows, cols]), &self.device)
    }

    /// A dropout mask for the second hidden layer, or None without dropout.
    fn dropout_mask(&mut self, rows: usize) -> Option<Tensor<2>> {
        let p = self.cfg.dropout;
        if p <= 0.0 {
            return None;
        }
        let scale = (1.0 / (1.0 - p)) as f32;
        let mask: Vec<f32> = (0..rows * HIDDEN[1]).map(|_| if self.rng.random_bool(1.0 - p) { scale } else { 0.0 }).collect();
        Some(self.tensor(mask, rows, HIDDEN[1]))
    }

    /// Makes `updates` Adam steps on minibatches of `data`; returns the mean loss.
    pub fn train(&mut self, data: &Dataset, updates: usize) -> f32 {
        if data.is_empty() || updates == 0 {
            return 0.0;
        }
        let mut total = 0.0f32;
        for _ in 0..updates {
            let (x, y) = data.batch(self.cfg.batch_size, &mut self.rng);
            let (x, y) = (self.tensor(x, self.cfg.batch_size, data.inputs), self.tensor(y, self.cfg.batch_size, data.outputs));
            let keep = self.dropout_mask(self.cfg.batch_size);
            let Some(model) = self.model.take() else { break };
            let diff = model.forward(x, keep) - y;
            let loss = (diff.clone() * diff).mean();
            total += loss.clone().into_scalar::<f32>();
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            self.model = Some(self.optim.step(self.cfg.learning_rate, model, grads));
            self.updates += 1;
        }
        total / updates as f32
    }

    /// Mean squared error on all of `data`, without dropout.
    pub fn evaluate(&self, data: &Dataset) -> f32 {
        let Some(model) = &self.model else { return f32::NAN };
        if data.is_empty() {
            return 0.0;
        }
        let valid = model.valid();
        let device = Device::flex();
        let mut x = Vec::with_capacity(data.len() * data.inputs);
        let mut y = Vec::with_capacity(data.len() * data.outputs);
        for i in 0..data.len() {
            let (f, l) = data.sample(i);
            x.extend_from_slice(f);
            y.extend_from_slice(l);
        }
        let x = Tensor::from_data(TensorData::new(x, [data.len(), data.inputs]), &device);
        let y = Tensor::from_data(TensorData::new(y, [data.len(), data.outputs]), &device);
        let diff = valid.forward(x, None) - y;
        (diff.clone() * diff).mean().into_scalar::<f32>()
    }

    /// The network's forward pass in inference mode (no dropout) on a batch, through burn.
    pub fn predict(&self, x: &[f32], rows: usize) -> Vec<f32> {
        let Some(model) = &self.model else { return Vec::new() };
        let valid = model.valid();
        let cols = x.len() / rows.max(1);
        let t = Tensor::from_data(TensorData::new(x.to_vec(), [rows, cols]), &Device::flex());
        valid.forward(t, None).into_data().try_to_vec::<f32>().unwrap_or_default()
    }

    /// The current weights as a plain MLP.
    pub fn weights(&self) -> MlpWeights {
        match &self.model {
            Some(m) => m.weights(),
            None => MlpWeights { layers: Vec::new() },
        }
    }
}
