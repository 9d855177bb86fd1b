//! The paper's perception CNN as a burn module: five valid convolutions with
//! ReLU, flatten, three fully connected layers with ReLU and dropout, a
//! linear output. Weights are drawn from the caller's seeded generator (not
//! burn's device-global one), so training is reproducible
//! ([`crate::weights`]). The reference our training kernels are tested
//! against, and the network the ONNX export reads.

use crate::architecture::{InputSize, STRIDES};
pub use crate::weights::LayerValues;
use crate::weights::{LayerWeights, NetWeights};
use crate::PerceptionError;
use burn::module::{Module, Param};
use burn::nn::conv::Conv2d;
use burn::nn::{Linear, PaddingConfig2d, Relu};
use burn::tensor::{Device, Tensor, TensorData};
use rand_chacha::ChaCha8Rng;

/// The network.
#[derive(Module, Debug)]
pub struct PerceptionNet {
    pub(crate) convs: Vec<Conv2d>,
    pub(crate) fcs: Vec<Linear>,
    pub(crate) out: Linear,
    relu: Relu,
}

fn conv(l: &LayerWeights, stride: usize, device: &Device) -> Conv2d {
    let d = &l.dims;
    Conv2d {
        weight: Param::from_data(TensorData::new(l.weight.clone(), [d[0], d[1], d[2], d[3]]), device),
        bias: Some(Param::from_data(TensorData::new(l.bias.clone(), [d[0]]), device)),
        stride: [stride, stride],
        kernel_size: [d[2], d[3]],
        dilation: [1, 1],
        groups: 1,
        padding: PaddingConfig2d::Valid,
    }
}

fn linear(l: &LayerWeights, device: &Device) -> Linear {
    let d = &l.dims;
    Linear {
        weight: Param::from_data(TensorData::new(l.weight.clone(), [d[0], d[1]]), device),
        bias: Some(Param::from_data(TensorData::new(l.bias.clone(), [d[1]]), device)),
    }
}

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
        Ok(PerceptionNet::of(&NetWeights::from_layers(input, outputs, layers)?, device))
    }

    /// The burn network holding `w`.
    pub fn of(w: &NetWeights, device: &Device) -> PerceptionNet {
        PerceptionNet {
            convs: w.convs.iter().zip(STRIDES).map(|(l, s)| conv(l, s, device)).collect(),
            fcs: w.dense[..w.dense.len() - 1].iter().map(|l| linear(l, device)).collect(),
            out: linear(&w.dense[w.dense.len() - 1], device),
            relu: Relu::new(),
        }
    }

    /// The network's weights as plain arrays (`input`: the size it takes).
    pub fn weights(&self, input: InputSize) -> Result<NetWeights, PerceptionError> {
        fn values<const D: usize>(p: &Param<Tensor<D>>) -> Result<(Vec<f32>, Vec<usize>), PerceptionError> {
            let t = p.val();
            let dims = t.dims().to_vec();
            let v = t.into_data().try_to_vec::<f32>().map_err(|e| PerceptionError::Onnx(format!("reading weights: {e:?}")))?;
            Ok((v, dims))
        }
        let bias = |b: &Option<Param<Tensor<1>>>, n: usize| -> Result<Vec<f32>, PerceptionError> {
            b.as_ref().map_or(Ok(vec![0.0; n]), |b| Ok(values(b)?.0))
        };
        let mut w = NetWeights { input, convs: Vec::new(), dense: Vec::new() };
        for c in &self.convs {
            let (weight, dims) = values(&c.weight)?;
            w.convs.push(LayerWeights { bias: bias(&c.bias, dims[0])?, weight, dims });
        }
        for l in self.fcs.iter().chain([&self.out]) {
            let (weight, dims) = values(&l.weight)?;
            w.dense.push(LayerWeights { bias: bias(&l.bias, dims[1])?, weight, dims });
        }
        Ok(w)
    }

    /// A freshly initialised network for `input` images and `outputs` values
    /// ([`NetWeights::new`]).
    pub fn new(input: InputSize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Result<PerceptionNet, PerceptionError> {
        Ok(PerceptionNet::of(&NetWeights::new(input, outputs, rng)?, device))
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
