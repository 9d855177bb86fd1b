//! Plain MLP weights and a dependency-free forward pass (dense layers, ReLU
//! between them, linear output): the form the trained network is stored,
//! exported and run in-process in.

use crate::LearnError;
use serde::{Deserialize, Serialize};

/// One dense layer: `y = x W + b`, `W` stored row-major as [inputs][outputs].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Weights, row-major [inputs, outputs].
    pub weight: Vec<f32>,
    /// One bias per output.
    pub bias: Vec<f32>,
}

/// A stack of dense layers with ReLU after every layer but the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MlpWeights {
    /// The layers, input first.
    pub layers: Vec<Dense>,
}

impl MlpWeights {
    /// Checks that the layers chain and every value is finite.
    pub fn validate(&self) -> Result<(), LearnError> {
        if self.layers.is_empty() {
            return Err(LearnError::Weights("no layers".into()));
        }
        for (i, l) in self.layers.iter().enumerate() {
            if l.weight.len() != l.inputs * l.outputs || l.bias.len() != l.outputs {
                return Err(LearnError::Weights(format!("layer {i}: sizes do not match {}x{}", l.inputs, l.outputs)));
            }
            if i > 0 && self.layers[i - 1].outputs != l.inputs {
                return Err(LearnError::Weights(format!(
                    "layer {i} takes {} inputs, layer {} gives {}",
                    l.inputs,
                    i - 1,
                    self.layers[i - 1].outputs
                )));
            }
            if !l.weight.iter().chain(&l.bias).all(|v| v.is_finite()) {
                return Err(LearnError::Weights(format!("layer {i} has non-finite values")));
            }
        }
        Ok(())
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.layers.first().map(|l| l.inputs).unwrap_or(0)
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.layers.last().map(|l| l.outputs).unwrap_or(0)
    }

    /// The network's output for one input vector.
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut cur = x.to_vec();
        let last = self.layers.len().saturating_sub(1);
        for (k, l) in self.layers.iter().enumerate() {
            let mut next = l.bias.clone();
            for (i, xi) in cur.iter().enumerate().take(l.inputs) {
                let row = &l.weight[i * l.outputs..(i + 1) * l.outputs];
                for (o, w) in next.iter_mut().zip(row) {
                    *o += xi * w;
                }
            }
            if k < last {
                next.iter_mut().for_each(|v| *v = v.max(0.0));
            }
            cur = next;
        }
        cur
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_by_hand() {
        let m = MlpWeights {
            layers: vec![
                Dense { inputs: 2, outputs: 2, weight: vec![1.0, -1.0, 2.0, 0.5], bias: vec![0.0, -10.0] },
                Dense { inputs: 2, outputs: 1, weight: vec![3.0, 1.0], bias: vec![1.0] },
            ],
        };
        m.validate().unwrap();
        // Hidden: [1*1 + 2*2, -1 + 1 - 10] = [5, -10] -> ReLU [5, 0]; output 3*5 + 1 = 16.
        assert_eq!(m.forward(&[1.0, 2.0]), vec![16.0]);
        let mut bad = m.clone();
        bad.layers[1].inputs = 3;
        assert!(bad.validate().is_err());
    }
}
