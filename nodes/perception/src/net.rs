//! The paper's perception CNN as a burn module: five valid convolutions with
//! ReLU, flatten, three fully connected layers with ReLU and dropout, a
//! linear output. Weights are drawn from the caller's seeded generator (not
//! burn's device-global one), so training is reproducible.

use crate::architecture::{InputSize, FC, FILTERS, KERNELS, STRIDES};
use crate::PerceptionError;
use burn::module::{Module, Param};
use burn::nn::conv::Conv2d;
use burn::nn::{Linear, PaddingConfig2d, Relu};
use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The network.
#[derive(Module, Debug)]
pub struct PerceptionNet {
    pub(crate) convs: Vec<Conv2d>,
    pub(crate) fcs: Vec<Linear>,
    pub(crate) out: Linear,
    relu: Relu,
}

/// Checks one tensor read back from a file against the shape the network needs.
fn check(v: &[f32], dims: &[usize], want: &[usize], what: &str) -> Result<(), PerceptionError> {
    if dims != want || v.len() != want.iter().product::<usize>() {
        return Err(PerceptionError::Onnx(format!("{what}: shape {dims:?} with {} values, the network needs {want:?}", v.len())));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PerceptionError::Onnx(format!("{what}: non-finite weights")));
    }
    Ok(())
}

/// He (Kaiming) uniform: variance 2 / fan_in, which keeps the signal's
/// size through ReLU layers. The +-1/sqrt(fan_in) of burn's default
/// shrinks it threefold per layer: after eight layers the output is its bias
/// and the network only learns the labels' mean (seen: test error equal to
/// the labels' variance).
fn he_uniform(n: usize, fan_in: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let bound = (6.0 / fan_in as f32).sqrt();
    (0..n).map(|_| rng.random_range(-bound..bound)).collect()
}

fn conv(inputs: usize, outputs: usize, k: usize, stride: usize, rng: &mut ChaCha8Rng, device: &Device) -> Conv2d {
    let fan_in = inputs * k * k;
    Conv2d {
        weight: Param::from_data(TensorData::new(he_uniform(outputs * fan_in, fan_in, rng), [outputs, inputs, k, k]), device),
        bias: Some(Param::from_data(TensorData::new(vec![0.0; outputs], [outputs]), device)),
        stride: [stride, stride],
        kernel_size: [k, k],
        dilation: [1, 1],
        groups: 1,
        padding: PaddingConfig2d::Valid,
    }
}

fn linear(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(TensorData::new(he_uniform(inputs * outputs, inputs, rng), [inputs, outputs]), device),
        bias: Some(Param::from_data(TensorData::new(vec![0.0; outputs], [outputs]), device)),
    }
}

/// One layer's weights as read back from a file: values and dims.
pub type LayerValues = (Vec<f32>, Vec<usize>);

impl PerceptionNet {
    /// The network with the given weights: per layer (five convolutions,
    /// three fully connected, the output) its weight `[out, in, k, k]` or
    /// `[in, out]` and bias `[out]`, checked against the architecture.
    pub fn from_weights(
        input: InputSize,
        outputs: usize,
        layers: &[(LayerValues, LayerValues)],
        device: &Device,
    ) -> Result<PerceptionNet, PerceptionError> {
        let flat = input.flat_len()?;
        let want = FILTERS.len() + FC.len() + 1;
        if layers.len() != want {
            return Err(PerceptionError::Onnx(format!("{} layers, the network has {want}", layers.len())));
        }
        let param = |(v, d): &LayerValues, dims: &[usize], what: &str| -> Result<Param<Tensor<2>>, PerceptionError> {
            check(v, d, dims, what)?;
            Ok(Param::from_data(TensorData::new(v.clone(), [dims[0], dims[1]]), device))
        };
        let bias = |(v, d): &LayerValues, n: usize, what: &str| -> Result<Param<Tensor<1>>, PerceptionError> {
            check(v, d, &[n], what)?;
            Ok(Param::from_data(TensorData::new(v.clone(), [n]), device))
        };
        let mut convs = Vec::new();
        let mut channels = 3;
        for i in 0..FILTERS.len() {
            let (w, b) = &layers[i];
            let (o, k) = (FILTERS[i], KERNELS[i]);
            check(&w.0, &w.1, &[o, channels, k, k], &format!("conv{i}.weight"))?;
            convs.push(Conv2d {
                weight: Param::from_data(TensorData::new(w.0.clone(), [o, channels, k, k]), device),
                bias: Some(bias(b, o, &format!("conv{i}.bias"))?),
                stride: [STRIDES[i], STRIDES[i]],
                kernel_size: [k, k],
                dilation: [1, 1],
                groups: 1,
                padding: PaddingConfig2d::Valid,
            });
            channels = o;
        }
        let mut fcs = Vec::new();
        let mut width = flat;
        for (j, units) in FC.iter().enumerate() {
            let (w, b) = &layers[FILTERS.len() + j];
            fcs.push(Linear {
                weight: param(w, &[width, *units], &format!("fc{j}.weight"))?,
                bias: Some(bias(b, *units, &format!("fc{j}.bias"))?),
            });
            width = *units;
        }
        let (w, b) = &layers[want - 1];
        let out = Linear { weight: param(w, &[width, outputs], "out.weight")?, bias: Some(bias(b, outputs, "out.bias")?) };
        Ok(PerceptionNet { convs, fcs, out, relu: Relu::new() })
    }

    /// A freshly initialised network for `input` images and `outputs` values.
    pub fn new(input: InputSize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Result<PerceptionNet, PerceptionError> {
        let flat = input.flat_len()?;
        let mut channels = 3;
        let mut convs = Vec::new();
        for i in 0..FILTERS.len() {
            convs.push(conv(channels, FILTERS[i], KERNELS[i], STRIDES[i], rng, device));
            channels = FILTERS[i];
        }
        let mut fcs = Vec::new();
        let mut width = flat;
        for units in FC {
            fcs.push(linear(width, units, rng, device));
            width = units;
        }
        Ok(PerceptionNet { convs, fcs, out: linear(width, outputs, rng, device), relu: Relu::new() })
    }

    /// Forward pass on images `[n, 3, H, W]`; `keep` holds a dropout mask per
    /// fully connected layer (scaled by 1 / (1 - p)), none at inference.
    pub fn forward(&self, x: Tensor<4>, keep: Option<&[Tensor<2>]>) -> Tensor<2> {
        let mut x = x;
        for c in &self.convs {
            x = self.relu.forward(c.forward(x));
        }
        let mut h: Tensor<2> = x.flatten(1, 3);
        for (i, fc) in self.fcs.iter().enumerate() {
            h = self.relu.forward(fc.forward(h));
            if let Some(mask) = keep.and_then(|k| k.get(i)) {
                h = h * mask.clone();
            }
        }
        self.out.forward(h)
    }
}
