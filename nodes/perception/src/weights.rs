//! The perception network's weights as plain arrays, one [`LayerWeights`]
//! per layer — five convolutions `[out, in, k, k]`, three fully connected
//! layers and the output `[in, out]` (burn's `Linear` layout), each with its
//! bias — and their He initialisation from the caller's seeded generator.
//! Both trainers start from these (the burn network is built from them, our
//! kernels train them in place), so one seed gives one initial network.

use crate::architecture::{InputSize, FC, FILTERS, KERNELS};
use crate::PerceptionError;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// One layer's weight and bias, with the weight's shape.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerWeights {
    /// The weight, row-major in `dims`.
    pub weight: Vec<f32>,
    /// `[out, in, k, k]` for a convolution, `[in, out]` for a dense layer.
    pub dims: Vec<usize>,
    /// One bias per output.
    pub bias: Vec<f32>,
}

/// The whole network's weights: the five convolutions, then the three fully
/// connected layers and the output.
#[derive(Debug, Clone, PartialEq)]
pub struct NetWeights {
    /// The input size the network was built for.
    pub input: InputSize,
    /// The convolutions, first to last.
    pub convs: Vec<LayerWeights>,
    /// The fully connected layers and, last, the output layer.
    pub dense: Vec<LayerWeights>,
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

/// One layer's weights as read back from a file: values and dims.
pub type LayerValues = (Vec<f32>, Vec<usize>);

impl NetWeights {
    /// A freshly initialised network for `input` images and `outputs`
    /// values: He uniform weights drawn layer by layer, zero biases.
    pub fn new(input: InputSize, outputs: usize, rng: &mut ChaCha8Rng) -> Result<NetWeights, PerceptionError> {
        let mut w = NetWeights { input, convs: Vec::new(), dense: Vec::new() };
        for dims in NetWeights::shapes(input, outputs)? {
            // A convolution's fan-in is c k k of [out, c, k, k]; a dense layer's, its inputs.
            let (units, fan_in) = if dims.len() == 4 { (dims[0], dims[1..].iter().product()) } else { (dims[1], dims[0]) };
            let layer = LayerWeights { weight: he_uniform(units * fan_in, fan_in, rng), bias: vec![0.0; units], dims };
            if layer.dims.len() == 4 {
                w.convs.push(layer);
            } else {
                w.dense.push(layer);
            }
        }
        Ok(w)
    }

    /// The network with the given weights: per layer (five convolutions,
    /// three fully connected, the output) its weight `[out, in, k, k]` or
    /// `[in, out]` and bias `[out]`, checked against the architecture.
    pub fn from_layers(input: InputSize, outputs: usize, layers: &[(LayerValues, LayerValues)]) -> Result<NetWeights, PerceptionError> {
        let want = FILTERS.len() + FC.len() + 1;
        if layers.len() != want {
            return Err(PerceptionError::Onnx(format!("{} layers, the network has {want}", layers.len())));
        }
        let shapes = NetWeights::shapes(input, outputs)?;
        let mut convs = Vec::new();
        let mut dense = Vec::new();
        for (i, ((w, b), dims)) in layers.iter().zip(shapes).enumerate() {
            let name = match i {
                i if i < FILTERS.len() => format!("conv{i}"),
                i if i < want - 1 => format!("fc{}", i - FILTERS.len()),
                _ => "out".to_string(),
            };
            check(&w.0, &w.1, &dims, &format!("{name}.weight"))?;
            let units = if dims.len() == 4 { dims[0] } else { dims[1] };
            check(&b.0, &b.1, &[units], &format!("{name}.bias"))?;
            let layer = LayerWeights { weight: w.0.clone(), dims, bias: b.0.clone() };
            if i < FILTERS.len() {
                convs.push(layer);
            } else {
                dense.push(layer);
            }
        }
        Ok(NetWeights { input, convs, dense })
    }

    /// The weight shape of every layer, first to last.
    fn shapes(input: InputSize, outputs: usize) -> Result<Vec<Vec<usize>>, PerceptionError> {
        let mut width = input.flat_len()?;
        let mut channels = 3;
        let mut shapes = Vec::new();
        for i in 0..FILTERS.len() {
            shapes.push(vec![FILTERS[i], channels, KERNELS[i], KERNELS[i]]);
            channels = FILTERS[i];
        }
        for units in FC.into_iter().chain([outputs]) {
            shapes.push(vec![width, units]);
            width = units;
        }
        Ok(shapes)
    }

    /// Every layer as (weight, dims) and (bias, dims), first to last, as
    /// [`NetWeights::from_layers`] takes them.
    pub fn layers(&self) -> Vec<(LayerValues, LayerValues)> {
        self.convs.iter().chain(&self.dense).map(|l| ((l.weight.clone(), l.dims.clone()), (l.bias.clone(), vec![l.bias.len()]))).collect()
    }

    /// Values of the output layer.
    pub fn outputs(&self) -> usize {
        self.dense.last().map(|l| l.bias.len()).unwrap_or(0)
    }

    /// Every layer, convolutions first.
    pub fn all(&self) -> impl Iterator<Item = &LayerWeights> {
        self.convs.iter().chain(&self.dense)
    }

    /// Every layer, convolutions first, to change.
    pub fn all_mut(&mut self) -> impl Iterator<Item = &mut LayerWeights> {
        self.convs.iter_mut().chain(&mut self.dense)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn weights_read_back_from_their_layers_are_the_same_network() {
        let input = InputSize { height: 64, width: 96 };
        let w = NetWeights::new(input, 10, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(w.convs.len(), 5);
        assert_eq!(w.dense.len(), 4);
        assert_eq!(w.dense[0].dims, vec![input.flat_len().unwrap(), 1800]);
        assert_eq!(w.outputs(), 10);
        assert_eq!(NetWeights::from_layers(input, 10, &w.layers()).unwrap(), w);
        let mut layers = w.layers();
        layers[6].1 .0.pop();
        let err = NetWeights::from_layers(input, 10, &layers).unwrap_err().to_string();
        assert!(err.contains("fc1.bias"), "{err}");
        let mut layers = w.layers();
        layers[2].0 .0[3] = f32::NAN;
        let err = NetWeights::from_layers(input, 10, &layers).unwrap_err().to_string();
        assert!(err.contains("conv2.weight") && err.contains("non-finite"), "{err}");
    }
}
