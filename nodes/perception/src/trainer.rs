//! Training the perception CNN with burn on the CPU (`flex` backend with
//! autodiff): L2 loss on the waypoint labels in a [`LabelScale`]'s units
//! (one scale for all, or each value standardised) — optionally plus a
//! weighted L2 loss on the path's shape, its second differences in metres —
//! Adam, dropout 0.5 in the fully connected layers, a constant or
//! cosine-decayed learning rate.
//! Initial weights, dropout masks and minibatch order come from the
//! trainer's own seeded generator.

use crate::architecture::{InputSize, FC};
use crate::labels::LabelScale;
use crate::net::PerceptionNet;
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

/// A perception network being trained, with its optimizer state.
pub struct PerceptionTrainer {
    model: Option<PerceptionNet>,
    optim: ModuleOptimizer,
    cfg: PerceptionTrainConfig,
    input: InputSize,
    outputs: usize,
    device: Device,
    rng: ChaCha8Rng,
    updates: u64,
    scale: LabelScale,
}

impl PerceptionTrainer {
    /// A freshly initialised network for `input` images and `outputs` label values.
    pub fn new(input: InputSize, outputs: usize, cfg: PerceptionTrainConfig) -> Result<PerceptionTrainer, PerceptionError> {
        let device = Device::flex().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC0FF_EE5E_ED00);
        let model = PerceptionNet::new(input, outputs, &mut rng, &device)?;
        PerceptionTrainer::with_model(model, cfg, input, outputs, device, rng, LabelScale::uniform(outputs))
    }

    /// A trainer around `model` learning labels in `scale`'s units, fresh optimiser state.
    fn with_model(
        model: PerceptionNet,
        cfg: PerceptionTrainConfig,
        input: InputSize,
        outputs: usize,
        device: Device,
        rng: ChaCha8Rng,
        scale: LabelScale,
    ) -> Result<PerceptionTrainer, PerceptionError> {
        check_scale(&scale, outputs)?;
        let optim = AdamConfig::new().init();
        Ok(PerceptionTrainer { model: Some(model), optim, cfg, input, outputs, device, rng, updates: 0, scale })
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
        let device = Device::flex().autodiff();
        let model = PerceptionNet::from_weights(input, outputs, &layers, &device)?;
        let rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC0FF_EE5E_ED00);
        PerceptionTrainer::with_model(model, cfg, input, outputs, device, rng, scale)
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

    /// The generator for minibatch order (shared with dropout, so one seed fixes the run).
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }

    fn images(&self, x: Vec<f32>, n: usize, device: &Device) -> Tensor<4> {
        Tensor::from_data(TensorData::new(x, [n, 3, self.input.height, self.input.width]), device)
    }

    fn masks(&mut self, n: usize) -> Option<Vec<Tensor<2>>> {
        let p = self.cfg.dropout;
        if p <= 0.0 {
            return None;
        }
        let scale = (1.0 / (1.0 - p)) as f32;
        let masks = FC
            .iter()
            .map(|units| {
                let m: Vec<f32> = (0..n * units).map(|_| if self.rng.random_bool(1.0 - p) { scale } else { 0.0 }).collect();
                Tensor::from_data(TensorData::new(m, [n, *units]), &self.device)
            })
            .collect();
        Some(masks)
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
        let x = self.images(x, n, &self.device.clone());
        let mut y = y;
        self.scale.normalise(&mut y);
        let y = Tensor::from_data(TensorData::new(y, [n, self.outputs]), &self.device);
        // The scale's squared spreads, [1, outputs]: the reported loss back in m^2.
        let spread2: Vec<f32> = self.scale.std.iter().map(|s| s * s).collect();
        let spread2: Tensor<2> = Tensor::from_data(TensorData::new(spread2, [1, self.outputs]), &self.device);
        let keep = self.masks(n);
        let Some(model) = self.model.take() else { return Err(PerceptionError::Dataset("no model".into())) };
        let diff = model.forward(x, keep.as_deref()) - y;
        let squared = diff.clone() * diff.clone();
        let value = (squared.clone().detach() * spread2).mean().into_scalar::<f32>();
        // The squared bends, [n, 2 x (waypoints - 1)], when the shape loss is on.
        let bend2 = (self.cfg.shape_weight > 0.0).then(|| {
            let cols = 2 * (oil_core::NUM_WAYPOINTS - 1);
            let m = shape_matrix(&self.scale, self.outputs);
            let m: Tensor<2> = Tensor::from_data(TensorData::new(m, [self.outputs, cols]), &self.device);
            let bend = diff.matmul(m);
            bend.clone() * bend
        });
        let w = self.cfg.shape_weight;
        let loss = match hard_count(self.cfg.hard_share, n) {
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
                let weights: Tensor<2> = Tensor::from_data(TensorData::new(weights, [n, 1]), &self.device);
                (per_sample * weights).sum()
            }
        };
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        self.model = Some(self.optim.step(self.cfg.learning_rate_at(self.updates), model, grads));
        self.updates += 1;
        Ok(value)
    }

    /// The network's outputs (metres) for `n` images, in inference mode (no dropout).
    pub fn predict(&self, x: Vec<f32>, n: usize) -> Vec<f32> {
        let Some(model) = &self.model else { return Vec::new() };
        let valid = model.valid();
        let t = self.images(x, n, &Device::flex());
        let mut out = valid.forward(t, None).into_data().try_to_vec::<f32>().unwrap_or_default();
        self.scale.denormalise(&mut out);
        out
    }

    /// The trained network as an ONNX file (`doc` in its doc string).
    pub fn to_onnx(&self, vehicle: oil_core::VehicleKind, doc: &str) -> Result<Vec<u8>, PerceptionError> {
        let Some(model) = &self.model else { return Err(PerceptionError::Onnx("no model".into())) };
        crate::onnx::to_onnx(&model.valid(), &self.scale, self.input, vehicle, doc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
