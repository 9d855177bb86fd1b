//! Training the perception CNN on the CPU — on our kernels
//! ([`crate::backprop`], the default) or with burn (`flex` backend with
//! autodiff, the reference they are tested against): L2 loss on the waypoint labels in a [`LabelScale`]'s units
//! (one scale for all, or each value standardised) — optionally plus a
//! weighted L2 loss on the path's shape, its second differences in metres —
//! Adam, dropout 0.5 in the fully connected layers, a constant or
//! cosine-decayed learning rate.
//! Initial weights, dropout masks and minibatch order come from the
//! trainer's own seeded generator.

use crate::architecture::{InputSize, FC};
use crate::backprop::{infer, Workspace};
use crate::labels::LabelScale;
use crate::net::PerceptionNet;
use crate::train_kernels::adam::Adam;
use crate::weights::NetWeights;
use crate::PerceptionError;
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Training hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionTrainConfig {
    /// Adam's step size (the peak of a cosine schedule).
    pub learning_rate: f64,
    /// Images per update.
    pub batch_size: usize,
    /// Dropout on the fully connected layers (paper: 0.5).
    pub dropout: f64,
    /// Seed of the initial weights, batches and dropout masks.
    pub seed: u64,
    /// 0: a constant learning rate. N > 0: a half cosine from
    /// `learning_rate` down to 1% of it over N updates (then 1%).
    pub cosine_updates: u64,
    /// Weight of the shape loss: the mean squared error (m²) of the
    /// horizontal path's second differences, vehicle to last waypoint — how
    /// much it bends, which a driver's corner speed reads. 0 (the paper's
    /// loss): positions only, and L2 on positions alone regresses a sharp
    /// corner towards the mean, gentler than it is.
    pub shape_weight: f32,
    /// Online hard-example mining: the share of each minibatch, its samples
    /// with the largest loss, that the gradient is taken from (1: all of
    /// them, the paper's training). Below 1 the rare views the network reads
    /// worst weigh as much as a whole batch of the views it already reads
    /// well.
    pub hard_share: f64,
    /// The kernels the network trains on (the same numbers within float
    /// rounding; ours are the faster).
    pub kernels: TrainKernels,
}

/// The kernels a [`PerceptionTrainer`] runs its steps on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainKernels {
    /// Ours ([`crate::backprop`]: im2col and `gemm` products, a batch's
    /// images on all cores, Adam in place).
    #[default]
    Ours,
    /// burn's `flex` backend with autodiff (the reference).
    Burn,
}

impl Default for PerceptionTrainConfig {
    fn default() -> Self {
        PerceptionTrainConfig {
            learning_rate: 1e-4,
            batch_size: 16,
            dropout: 0.5,
            seed: 0,
            cosine_updates: 0,
            shape_weight: 0.0,
            hard_share: 1.0,
            kernels: TrainKernels::Ours,
        }
    }
}

/// The linear map from a label error in the scale's units ([outputs]) to
/// the error of the horizontal path's second differences in metres: for
/// each waypoint i, x and y of `p[i+1] - 2 p[i] + p[i-1]` over the path
/// vehicle (the origin), waypoint 1, ..., waypoint 5, as an [outputs, 2 x
/// (waypoints - 1)] row-major matrix.
pub fn shape_matrix(scale: &LabelScale, outputs: usize) -> Vec<f32> {
    let n = oil_core::NUM_WAYPOINTS;
    let c = outputs / n;
    let cols = 2 * (n - 1);
    let mut m = vec![0.0f32; outputs * cols];
    for i in 0..n - 1 {
        for axis in 0..2 {
            let col = 2 * i + axis;
            let mut add = |wp: usize, w: f32| m[(wp * c + axis) * cols + col] += w * scale.std[wp * c + axis];
            add(i + 1, 1.0);
            add(i, -2.0);
            if i > 0 {
                add(i - 1, 1.0);
            }
        }
    }
    m
}

impl PerceptionTrainConfig {
    /// The learning rate of update number `update` (from 0).
    pub fn learning_rate_at(&self, update: u64) -> f64 {
        if self.cosine_updates == 0 {
            return self.learning_rate;
        }
        let floor = 0.01 * self.learning_rate;
        let t = (update as f64 / self.cosine_updates as f64).min(1.0);
        floor + (self.learning_rate - floor) * 0.5 * (1.0 + (std::f64::consts::PI * t).cos())
    }
}

/// How many of a batch of `n` the gradient comes from at `share`: `None`
/// for all of them (a share of 1 or more), else at least one.
fn hard_count(share: f64, n: usize) -> Option<usize> {
    if share >= 1.0 {
        return None;
    }
    Some(((share * n as f64).ceil() as usize).clamp(1, n))
}

/// Weights 1/k on the `k` largest of `losses` (the earlier of equal ones
/// first), 0 on the rest: their mean as a weighted sum.
fn hardest_weights(losses: &[f32], k: usize) -> Vec<f32> {
    let mut order: Vec<usize> = (0..losses.len()).collect();
    order.sort_by(|&a, &b| losses[b].total_cmp(&losses[a]).then(a.cmp(&b)));
    let mut w = vec![0.0f32; losses.len()];
    for &i in order.iter().take(k) {
        w[i] = 1.0 / k as f32;
    }
    w
}

/// A label scale must have a value for each output.
fn check_scale(scale: &LabelScale, outputs: usize) -> Result<(), PerceptionError> {
    if scale.len() != outputs {
        return Err(PerceptionError::Dataset(format!("a label scale of {} values for {outputs} outputs", scale.len())));
    }
    Ok(())
}

/// The network and its optimiser on one kind of kernels.
enum Engine {
    /// Plain weights trained by our kernels.
    Ours { weights: NetWeights, adam: Adam, work: Workspace },
    /// A burn module and its optimiser (taken out during a step).
    Burn { model: Option<PerceptionNet>, optim: Box<ModuleOptimizer>, device: Device },
}

impl Engine {
    fn new(weights: NetWeights, kernels: TrainKernels) -> Engine {
        match kernels {
            TrainKernels::Ours => Engine::Ours { work: Workspace::new(&weights), weights, adam: Adam::default() },
            TrainKernels::Burn => {
                let device = Device::flex().autodiff();
                Engine::Burn { model: Some(PerceptionNet::of(&weights, &device)), optim: Box::new(AdamConfig::new().init()), device }
            }
        }
    }
}

/// A perception network being trained, with its optimizer state.
pub struct PerceptionTrainer {
    engine: Engine,
    cfg: PerceptionTrainConfig,
    input: InputSize,
    outputs: usize,
    rng: ChaCha8Rng,
    updates: u64,
    scale: LabelScale,
}

/// The loss of a batch's outputs against its labels (both in the scale's
/// units, `[n, outputs]`) as the trainer minimises it: each sample's mean
/// squared error plus `shape_weight` times the mean squared error of its
/// bends (`shape`, the [`shape_matrix`], when the weight is above 0), over
/// the batch or the `k` hardest samples. Returns the loss's gradient with
/// respect to the outputs.
fn loss_gradient(out: &[f32], y: &[f32], n: usize, outputs: usize, shape: Option<(&[f32], f32)>, hard: Option<usize>) -> Vec<f32> {
    let cols = 2 * (oil_core::NUM_WAYPOINTS - 1);
    let diff: Vec<f32> = out.iter().zip(y).map(|(o, y)| o - y).collect();
    // Each sample's bends' error, [n, cols].
    let bend: Option<Vec<f32>> = shape.map(|(m, _)| {
        diff.chunks_exact(outputs).flat_map(|d| (0..cols).map(move |c| (0..outputs).map(|k| d[k] * m[k * cols + c]).sum::<f32>())).collect()
    });
    let w = shape.map_or(0.0, |(_, w)| w);
    // The weight of each sample's loss: 1/n each, or 1/k on the k hardest.
    let weights: Vec<f32> = match hard {
        None => vec![1.0 / n as f32; n],
        Some(k) => {
            let per_sample: Vec<f32> = (0..n)
                .map(|i| {
                    let sq = diff[i * outputs..(i + 1) * outputs].iter().map(|d| d * d).sum::<f32>() / outputs as f32;
                    let b = bend.as_ref().map_or(0.0, |b| b[i * cols..(i + 1) * cols].iter().map(|v| v * v).sum::<f32>() / cols as f32);
                    sq + b * w
                })
                .collect();
            hardest_weights(&per_sample, k)
        }
    };
    let mut grad = vec![0.0f32; n * outputs];
    for i in 0..n {
        let g = &mut grad[i * outputs..(i + 1) * outputs];
        let d = &diff[i * outputs..(i + 1) * outputs];
        for (g, d) in g.iter_mut().zip(d) {
            *g = 2.0 * d / outputs as f32 * weights[i];
        }
        if let (Some(b), Some((m, _))) = (&bend, shape) {
            let b = &b[i * cols..(i + 1) * cols];
            for (k, g) in g.iter_mut().enumerate() {
                let back: f32 = (0..cols).map(|c| b[c] * m[k * cols + c]).sum();
                *g += w * 2.0 * back / cols as f32 * weights[i];
            }
        }
    }
    grad
}

impl PerceptionTrainer {
    /// A freshly initialised network for `input` images and `outputs` label values.
    pub fn new(input: InputSize, outputs: usize, cfg: PerceptionTrainConfig) -> Result<PerceptionTrainer, PerceptionError> {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC0FF_EE5E_ED00);
        let weights = NetWeights::new(input, outputs, &mut rng)?;
        PerceptionTrainer::with_weights(weights, cfg, outputs, rng, LabelScale::uniform(outputs))
    }

    /// A trainer around `weights` learning labels in `scale`'s units, fresh optimiser state.
    fn with_weights(
        weights: NetWeights,
        cfg: PerceptionTrainConfig,
        outputs: usize,
        rng: ChaCha8Rng,
        scale: LabelScale,
    ) -> Result<PerceptionTrainer, PerceptionError> {
        check_scale(&scale, outputs)?;
        let input = weights.input;
        Ok(PerceptionTrainer { engine: Engine::new(weights, cfg.kernels), cfg, input, outputs, rng, updates: 0, scale })
    }

    /// Learns the labels in `scale`'s units from now on (before the first
    /// step: the network's last layer is not rescaled).
    pub fn with_label_scale(mut self, scale: LabelScale) -> Result<PerceptionTrainer, PerceptionError> {
        check_scale(&scale, self.outputs)?;
        self.scale = scale;
        Ok(self)
    }

    /// The units the labels are learned in.
    pub fn label_scale(&self) -> &LabelScale {
        &self.scale
    }

    /// Training that goes on from a network `oil train-perception` exported
    /// (its input size and vehicle read from the file); the optimiser's
    /// moments start afresh, the seed draws dropout masks and batch order.
    pub fn from_onnx(bytes: &[u8], cfg: PerceptionTrainConfig) -> Result<PerceptionTrainer, PerceptionError> {
        let info = crate::runtime::PerceptionModel::from_bytes(bytes)?;
        let (input, outputs) = (info.input(), crate::architecture::outputs(info.vehicle()));
        let (layers, scale) = crate::onnx::weights_of(bytes)?;
        let weights = NetWeights::from_layers(input, outputs, &layers)?;
        let rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC0FF_EE5E_ED00);
        PerceptionTrainer::with_weights(weights, cfg, outputs, rng, scale)
    }

    /// Gradient updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The input size.
    pub fn input(&self) -> InputSize {
        self.input
    }

    /// Label values per image.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Samples per update.
    pub fn batch_size(&self) -> usize {
        self.cfg.batch_size.max(1)
    }

    /// The kernels the steps run on.
    pub fn kernels(&self) -> TrainKernels {
        self.cfg.kernels
    }

    /// The generator for minibatch order (shared with dropout, so one seed fixes the run).
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }

    /// The dropout masks of one step (`[n, units]` per hidden layer, scaled
    /// by 1 / (1 - p)), drawn from the trainer's generator; none without dropout.
    fn masks(&mut self, n: usize) -> Option<Vec<Vec<f32>>> {
        let p = self.cfg.dropout;
        if p <= 0.0 {
            return None;
        }
        let scale = (1.0 / (1.0 - p)) as f32;
        Some(FC.iter().map(|units| (0..n * units).map(|_| if self.rng.random_bool(1.0 - p) { scale } else { 0.0 }).collect()).collect())
    }

    /// One Adam step on a minibatch: `x` holds `n` images (3 x H x W each, see
    /// [`crate::labels::image_input`]), `y` their labels in metres. Returns
    /// the mean squared error in m^2 (what is minimised is the error in the
    /// label scale's units).
    pub fn step(&mut self, x: Vec<f32>, y: Vec<f32>, n: usize) -> Result<f32, PerceptionError> {
        if n == 0 || x.len() != n * self.input.pixels() || y.len() != n * self.outputs {
            return Err(PerceptionError::Dataset(format!(
                "a batch of {n} needs {} pixel values and {} labels, got {} and {}",
                n * self.input.pixels(),
                n * self.outputs,
                x.len(),
                y.len()
            )));
        }
        let mut y = y;
        self.scale.normalise(&mut y);
        let masks = self.masks(n);
        let lr = self.cfg.learning_rate_at(self.updates);
        let value = match &mut self.engine {
            Engine::Ours { weights, adam, work } => {
                let out = work.forward(weights, &x, n, masks);
                // The reported loss: the mean squared error back in m^2.
                let value = out
                    .chunks_exact(self.outputs)
                    .zip(y.chunks_exact(self.outputs))
                    .map(|(o, y)| o.iter().zip(y).zip(&self.scale.std).map(|((o, y), s)| (o - y) * (o - y) * (s * s)).sum::<f32>())
                    .sum::<f32>()
                    / (n * self.outputs) as f32;
                let m = (self.cfg.shape_weight > 0.0).then(|| shape_matrix(&self.scale, self.outputs));
                let shape = m.as_deref().map(|m| (m, self.cfg.shape_weight));
                let dout = loss_gradient(out, &y, n, self.outputs, shape, hard_count(self.cfg.hard_share, n));
                work.backward_update(weights, &dout, adam, lr);
                value
            }
            Engine::Burn { model, optim, device } => {
                let Some(net) = model.take() else { return Err(PerceptionError::Dataset("no model".into())) };
                let (value, next) = burn_step(net, optim, device, &self.cfg, &self.scale, self.input, self.outputs, x, y, n, masks, lr);
                *model = Some(next);
                value
            }
        };
        self.updates += 1;
        Ok(value)
    }

    /// The network's outputs (metres) for `n` images, in inference mode (no dropout).
    pub fn predict(&self, x: Vec<f32>, n: usize) -> Vec<f32> {
        if x.len() != n * self.input.pixels() {
            return Vec::new();
        }
        let mut out = match &self.engine {
            Engine::Ours { weights, .. } => infer(weights, &x, n),
            Engine::Burn { model: Some(model), .. } => {
                let t = Tensor::from_data(TensorData::new(x, [n, 3, self.input.height, self.input.width]), &Device::flex());
                model.valid().forward(t, None).into_data().try_to_vec::<f32>().unwrap_or_default()
            }
            Engine::Burn { model: None, .. } => return Vec::new(),
        };
        self.scale.denormalise(&mut out);
        out
    }

    /// The network's weights as they are now.
    pub fn weights(&self) -> Result<NetWeights, PerceptionError> {
        match &self.engine {
            Engine::Ours { weights, .. } => Ok(weights.clone()),
            Engine::Burn { model: Some(model), .. } => model.weights(self.input),
            Engine::Burn { model: None, .. } => Err(PerceptionError::Onnx("no model".into())),
        }
    }

    /// The trained network as an ONNX file (`doc` in its doc string).
    pub fn to_onnx(&self, vehicle: oil_core::VehicleKind, doc: &str) -> Result<Vec<u8>, PerceptionError> {
        match &self.engine {
            // The export refuses non-finite weights, naming them.
            Engine::Ours { weights, .. } => {
                crate::onnx::to_onnx(&PerceptionNet::of(weights, &Device::flex()), &self.scale, self.input, vehicle, doc)
            }
            Engine::Burn { model: Some(model), .. } => crate::onnx::to_onnx(&model.valid(), &self.scale, self.input, vehicle, doc),
            Engine::Burn { model: None, .. } => Err(PerceptionError::Onnx("no model".into())),
        }
    }
}

/// One Adam step of the burn network `model` (see [`PerceptionTrainer::step`]):
/// the reported loss and the updated network.
#[allow(clippy::too_many_arguments)]
fn burn_step(
    model: PerceptionNet,
    optim: &mut ModuleOptimizer,
    device: &Device,
    cfg: &PerceptionTrainConfig,
    scale: &LabelScale,
    input: InputSize,
    outputs: usize,
    x: Vec<f32>,
    y: Vec<f32>,
    n: usize,
    masks: Option<Vec<Vec<f32>>>,
    lr: f64,
) -> (f32, PerceptionNet) {
    let x: Tensor<4> = Tensor::from_data(TensorData::new(x, [n, 3, input.height, input.width]), device);
    let y: Tensor<2> = Tensor::from_data(TensorData::new(y, [n, outputs]), device);
    let keep: Option<Vec<Tensor<2>>> =
        masks.map(|m| m.into_iter().zip(FC).map(|(m, units)| Tensor::from_data(TensorData::new(m, [n, units]), device)).collect());
    // The scale's squared spreads, [1, outputs]: the reported loss back in m^2.
    let spread2: Vec<f32> = scale.std.iter().map(|s| s * s).collect();
    let spread2: Tensor<2> = Tensor::from_data(TensorData::new(spread2, [1, outputs]), device);
    let diff = model.forward(x, keep.as_deref()) - y;
    let squared = diff.clone() * diff.clone();
    let value = (squared.clone().detach() * spread2).mean().into_scalar::<f32>();
    // The squared bends, [n, 2 x (waypoints - 1)], when the shape loss is on.
    let bend2 = (cfg.shape_weight > 0.0).then(|| {
        let cols = 2 * (oil_core::NUM_WAYPOINTS - 1);
        let m = shape_matrix(scale, outputs);
        let m: Tensor<2> = Tensor::from_data(TensorData::new(m, [outputs, cols]), device);
        let bend = diff.matmul(m);
        bend.clone() * bend
    });
    let w = cfg.shape_weight;
    let loss = match hard_count(cfg.hard_share, n) {
        None => match bend2 {
            None => squared.mean(),
            Some(b) => squared.mean() + b.mean() * w,
        },
        Some(k) => {
            // Each sample's loss, [n, 1]; the mean of the k largest.
            let per_sample = match bend2 {
                None => squared.mean_dim(1),
                Some(b) => squared.mean_dim(1) + b.mean_dim(1) * w,
            };
            let values = per_sample.clone().detach().into_data().try_to_vec::<f32>().unwrap_or_default();
            let weights = hardest_weights(&values, k);
            let weights: Tensor<2> = Tensor::from_data(TensorData::new(weights, [n, 1]), device);
            (per_sample * weights).sum()
        }
    };
    let grads = GradientsParams::from_grads(loss.backward(), &model);
    (value, optim.step(lr, model, grads))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` random images of `input` and labels of `outputs` values (metres) from `seed`.
    fn batch(input: InputSize, n: usize, outputs: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
        use rand::Rng;
        let mut data = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<f32> = (0..n * input.pixels()).map(|_| data.random()).collect();
        let y: Vec<f32> = (0..n * outputs).map(|_| data.random_range(-5.0..30.0)).collect();
        (x, y)
    }

    #[test]
    fn the_shape_matrix_gives_the_paths_second_differences_in_metres() {
        // UAV layout (x, y, z per waypoint), a standardised scale.
        let scale = LabelScale { mean: vec![0.0; 15], std: (0..15).map(|k| 0.5 + k as f32 * 0.1).collect() };
        let m = shape_matrix(&scale, 15);
        let bend = |e: &[f32; 15]| -> Vec<f32> { (0..8).map(|j| (0..15).map(|k| e[k] * m[k * 8 + j]).sum()).collect() };
        // An error (in the scale's units) that moves waypoint 3 one metre left:
        // y of p[i+1] - 2 p[i] + p[i-1] centred on waypoints 2, 3, 4 is +1, -2, +1 m; nothing in x.
        let mut e = [0.0f32; 15];
        e[2 * 3 + 1] = 1.0 / scale.std[2 * 3 + 1];
        let got = bend(&e);
        for (b, x) in got.iter().zip([0.0, 0.0, 0.0, 1.0, 0.0, -2.0, 0.0, 1.0]) {
            assert!((b - x).abs() < 1e-5, "{got:?}");
        }
        // Height is no part of the shape.
        let mut up = [0.0f32; 15];
        (0..5).for_each(|i| up[i * 3 + 2] = 1.0);
        assert!(bend(&up).iter().all(|b| *b == 0.0));
        // An even shift of the whole path bends it only at the vehicle (the origin stays put).
        let mut left = [0.0f32; 15];
        (0..5).for_each(|i| left[i * 3 + 1] = 1.0 / scale.std[i * 3 + 1]);
        let got = bend(&left);
        assert!((got[1] + 1.0).abs() < 1e-5 && got[2..].iter().all(|b| b.abs() < 1e-5), "{got:?}");
    }

    #[test]
    fn training_on_our_kernels_follows_the_burn_trainer_step_by_step() {
        let input = InputSize { height: 64, width: 96 };
        let n = 4;
        let (x, y) = batch(input, n, 15, 11);
        let scale = LabelScale::fit(&y, 15).unwrap();
        // The paper's loss with dropout; the shape loss and hard-example
        // mining without; a cosine schedule.
        for cfg in [
            PerceptionTrainConfig { learning_rate: 3e-4, seed: 2, ..Default::default() },
            PerceptionTrainConfig { dropout: 0.0, shape_weight: 0.5, hard_share: 0.5, cosine_updates: 4, seed: 3, ..Default::default() },
        ] {
            let trainer = |kernels| {
                PerceptionTrainer::new(input, 15, PerceptionTrainConfig { kernels, ..cfg.clone() })
                    .unwrap()
                    .with_label_scale(scale.clone())
                    .unwrap()
            };
            let (mut ours, mut burn) = (trainer(TrainKernels::Ours), trainer(TrainKernels::Burn));
            assert_eq!(ours.weights().unwrap(), burn.weights().unwrap(), "one seed, one initial network");
            for step in 0..4 {
                let (a, b) = (ours.step(x.clone(), y.clone(), n).unwrap(), burn.step(x.clone(), y.clone(), n).unwrap());
                assert!((a - b).abs() <= 1e-4 * b.abs(), "{cfg:?} step {step}: loss {a} on ours, {b} on burn");
            }
            for (a, b) in ours.predict(x.clone(), n).iter().zip(burn.predict(x.clone(), n)) {
                assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "{cfg:?}: predicted {a} on ours, {b} on burn");
            }
            // Adam moves a weight by about the learning rate per step whatever
            // its gradient's size, so a gradient near zero, where the two
            // sums round apart, can take a visible share of a step: within 5%
            // of the four steps' reach (the gradients themselves are compared
            // within 1e-4 in `backprop`).
            let reach = 4.0 * cfg.learning_rate as f32;
            let (wa, wb) = (ours.weights().unwrap(), burn.weights().unwrap());
            for (la, lb) in wa.all().zip(wb.all()) {
                for (a, b) in la.weight.iter().chain(&la.bias).zip(lb.weight.iter().chain(&lb.bias)) {
                    assert!((a - b).abs() <= 0.05 * reach, "{cfg:?}: weight {a} on ours, {b} on burn");
                }
            }
            assert_eq!(ours.updates(), 4);
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_weights_on_any_number_of_threads() {
        let input = InputSize { height: 64, width: 96 };
        let n = 3;
        let (x, y) = batch(input, n, 10, 5);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut t = PerceptionTrainer::new(input, 10, PerceptionTrainConfig { seed: 6, ..Default::default() }).unwrap();
                let losses: Vec<f32> = (0..3).map(|_| t.step(x.clone(), y.clone(), n).unwrap()).collect();
                (losses, t.weights().unwrap(), t.predict(x.clone(), n))
            })
        };
        let one = run(1);
        assert_eq!(one, run(1), "one thread, twice");
        assert_eq!(one, run(3), "three threads: every sum in the same order");
    }

    #[test]
    fn hard_example_mining_takes_the_mean_of_the_largest_losses() {
        assert_eq!(hard_count(1.0, 16), None, "a share of 1: the whole batch, as without mining");
        assert_eq!(hard_count(0.25, 16), Some(4));
        assert_eq!(hard_count(0.3, 16), Some(5), "rounded up");
        assert_eq!(hard_count(0.01, 16), Some(1), "at least one");
        assert_eq!(hard_count(0.25, 3), Some(1));
        let w = hardest_weights(&[0.1, 3.0, 0.5, 2.0, 0.5], 3);
        assert_eq!(w, vec![0.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0], "the three largest, the earlier of two equal ones");
        assert_eq!(hardest_weights(&[1.0, f32::NAN, 2.0], 1), vec![0.0, 1.0, 0.0], "a NaN loss sorts as the largest: it is not hidden");
    }

    #[test]
    fn the_cosine_schedule_falls_from_the_peak_to_one_percent() {
        let constant = PerceptionTrainConfig { learning_rate: 3e-4, ..Default::default() };
        assert_eq!(constant.learning_rate_at(0), 3e-4);
        assert_eq!(constant.learning_rate_at(1_000_000), 3e-4);
        let cosine = PerceptionTrainConfig { cosine_updates: 1000, ..constant };
        assert!((cosine.learning_rate_at(0) - 3e-4).abs() < 1e-12);
        assert!((cosine.learning_rate_at(500) - (3e-6 + (3e-4 - 3e-6) * 0.5)).abs() < 1e-12, "half way: the mean");
        assert!((cosine.learning_rate_at(1000) - 3e-6).abs() < 1e-12);
        assert!((cosine.learning_rate_at(5000) - 3e-6).abs() < 1e-12, "stays at the floor");
        let falling: Vec<f64> = (0..=10).map(|k| cosine.learning_rate_at(k * 100)).collect();
        assert!(falling.windows(2).all(|w| w[1] < w[0]), "{falling:?}");
    }
}
