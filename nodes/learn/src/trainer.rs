//! Training the control network with burn on the CPU (`flex` backend with
//! autodiff): the paper's MLP, L2 loss, Adam. Every random draw — weight
//! initialisation, dropout masks, minibatches — comes from the trainer's own
//! seeded generator, not burn's device-global one, so trainers running side by
//! side on several threads stay reproducible.

use crate::dataset::Dataset;
use crate::mlp::{Dense, MlpWeights};
use crate::LearnError;
use crate::HIDDEN;
use burn::module::{Module, Param, ParamId};
use burn::nn::{Linear, Relu};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, OptimizerRecord};
use burn::tensor::{Bytes, Device, Tensor, TensorData};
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

    /// The parameter ids, weight then bias of each layer (the optimiser's state is keyed by them).
    fn param_ids(&self) -> Vec<u64> {
        [&self.l1, &self.l2, &self.l3, &self.out]
            .iter()
            .flat_map(|l| [l.weight.id.val(), l.bias.as_ref().map(|b| b.id.val()).unwrap_or(0)])
            .collect()
    }

    /// The network with `weights` and parameter `ids` (as [`ControlNet::param_ids`] gave them).
    fn from_weights(weights: &MlpWeights, ids: &[u64], device: &Device) -> ControlNet {
        let layer = |k: usize| {
            let d = &weights.layers[k];
            let mut weight = Param::from_data(TensorData::new(d.weight.clone(), [d.inputs, d.outputs]), device);
            weight.id = ParamId::from(ids[2 * k]);
            let mut bias = Param::from_data(TensorData::new(d.bias.clone(), [d.outputs]), device);
            bias.id = ParamId::from(ids[2 * k + 1]);
            Linear { weight, bias: Some(bias) }
        };
        ControlNet { l1: layer(0), l2: layer(1), l3: layer(2), out: layer(3), relu: Relu::new() }
    }
}

/// Everything a [`ControlTrainer`] holds, to make it again exactly
/// ([`ControlTrainer::state`], [`ControlTrainer::from_state`]): the weights
/// and their parameter ids, Adam's moments (burn's record, as bytes), where
/// its generator stands, and the updates made. A training resumed from it
/// continues as if it had never stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// The network.
    pub weights: MlpWeights,
    /// Weight and bias id of each layer.
    pub param_ids: Vec<u64>,
    /// Adam's state: burn's `OptimizerRecord` as burnpack bytes.
    pub optimizer: Vec<u8>,
    /// The generator's seed.
    pub rng_seed: [u8; 32],
    /// The generator's stream.
    pub rng_stream: u64,
    /// The generator's word position, high and low 64 bits.
    pub rng_word_pos: [u64; 2],
    /// Gradient updates made.
    pub updates: u64,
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

    /// Its whole state, for a checkpoint.
    pub fn state(&self) -> Result<TrainerState, LearnError> {
        let model = self.model.as_ref().ok_or_else(|| LearnError::Weights("the trainer holds no network".into()))?;
        let record = self.optim.to_record().into_bytes().map_err(|e| LearnError::Weights(format!("optimiser state: {e}")))?;
        let pos = self.rng.get_word_pos();
        Ok(TrainerState {
            weights: model.weights(),
            param_ids: model.param_ids(),
            optimizer: record.to_vec(),
            rng_seed: self.rng.get_seed(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: [(pos >> 64) as u64, pos as u64],
            updates: self.updates,
        })
    }

    /// A trainer for `inputs` features and `outputs` commands exactly as
    /// `state` left it; a state of other shapes, or a damaged optimiser
    /// record, is an error (burn's own panics on it caught).
    pub fn from_state(inputs: usize, outputs: usize, cfg: TrainConfig, state: TrainerState) -> Result<ControlTrainer, LearnError> {
        let sizes: Vec<(usize, usize)> = state.weights.layers.iter().map(|d| (d.inputs, d.outputs)).collect();
        let want = [(inputs, HIDDEN[0]), (HIDDEN[0], HIDDEN[1]), (HIDDEN[1], HIDDEN[2]), (HIDDEN[2], outputs)];
        let complete = state.weights.layers.iter().all(|d| d.weight.len() == d.inputs * d.outputs && d.bias.len() == d.outputs);
        if sizes != want || !complete || state.param_ids.len() != 8 {
            return Err(LearnError::Weights(format!("checkpoint of a network of layers {sizes:?}, this one is {want:?}")));
        }
        let device = Device::flex().autodiff();
        let model = ControlNet::from_weights(&state.weights, &state.param_ids, &device);
        let optimizer = state.optimizer;
        let optim = oil_core::guard::catch_panic("reading the optimiser state", move || {
            OptimizerRecord::from_bytes(Bytes::from_bytes_vec(optimizer)).map(|r| AdamConfig::new().init().load_record(r))
        })
        .map_err(LearnError::Weights)?
        .map_err(|e| LearnError::Weights(format!("optimiser state: {e}")))?;
        let mut rng = ChaCha8Rng::from_seed(state.rng_seed);
        rng.set_stream(state.rng_stream);
        rng.set_word_pos(((state.rng_word_pos[0] as u128) << 64) | state.rng_word_pos[1] as u128);
        Ok(ControlTrainer { model: Some(model), optim, cfg, device, rng, updates: state.updates })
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

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> Dataset {
        let mut d = Dataset::new(4, 2);
        for i in 0..200 {
            let x = i as f32 / 200.0;
            d.push(&[x, 1.0 - x, x * x, 0.5], &[x.sin(), x.cos()]).unwrap();
        }
        d
    }

    #[test]
    fn a_trainer_made_again_from_its_state_trains_on_exactly_as_the_original() {
        let d = data();
        let mut a = ControlTrainer::new(4, 2, TrainConfig::default());
        a.train(&d, 30);
        let state = a.state().unwrap();
        let mut b = ControlTrainer::from_state(4, 2, TrainConfig::default(), state.clone()).unwrap();
        // (The optimiser's bytes may order its parameters otherwise: what counts is that it trains the same.)
        let again = b.state().unwrap();
        let same = (again.weights == state.weights, again.param_ids == state.param_ids, again.rng_word_pos == state.rng_word_pos);
        assert_eq!(same, (true, true, true), "the state comes back as it was");
        let (la, lb) = (a.train(&d, 40), b.train(&d, 40));
        assert_eq!(la.to_bits(), lb.to_bits());
        assert!(a.weights() == b.weights(), "Adam's moments and the batches' generator carried over");
        assert_eq!(b.updates(), 70);
        // Without Adam's state the same weights train differently: the state is what makes it equal.
        let mut fresh = state.clone();
        fresh.optimizer = ControlTrainer::new(4, 2, TrainConfig::default()).state().unwrap().optimizer;
        let mut c = ControlTrainer::from_state(4, 2, TrainConfig::default(), fresh).unwrap();
        c.train(&d, 40);
        assert!(c.weights() != a.weights());
    }

    #[test]
    fn a_damaged_trainer_state_is_an_error_not_a_panic() {
        let mut a = ControlTrainer::new(4, 2, TrainConfig::default());
        a.train(&data(), 5);
        let state = a.state().unwrap();
        let mut cut = state.clone();
        cut.optimizer.truncate(cut.optimizer.len() / 2);
        assert!(ControlTrainer::from_state(4, 2, TrainConfig::default(), cut).is_err());
        let err = ControlTrainer::from_state(5, 2, TrainConfig::default(), state).err().unwrap().to_string();
        assert!(err.contains("checkpoint of a network of layers"), "{err}");
    }
}
