//! The aggregated dataset D of imitation learning: (features, command) pairs,
//! appended to and never thinned, with seeded minibatch sampling.

use crate::LearnError;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Feature rows and label rows, flat.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Dataset {
    /// Feature-vector length of a sample.
    pub inputs: usize,
    /// Label (command) length of a sample.
    pub outputs: usize,
    features: Vec<f32>,
    labels: Vec<f32>,
}

impl Dataset {
    /// An empty dataset of these widths.
    pub fn new(inputs: usize, outputs: usize) -> Dataset {
        Dataset { inputs, outputs, features: Vec::new(), labels: Vec::new() }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.features.len().checked_div(self.inputs).unwrap_or(0)
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Adds one sample; rejects wrong widths and non-finite values.
    pub fn push(&mut self, features: &[f32], label: &[f32]) -> Result<(), LearnError> {
        if features.len() != self.inputs || label.len() != self.outputs {
            return Err(LearnError::Dataset(format!(
                "sample has {}+{} values, the dataset takes {}+{}",
                features.len(),
                label.len(),
                self.inputs,
                self.outputs
            )));
        }
        if !features.iter().chain(label).all(|v| v.is_finite()) {
            return Err(LearnError::Dataset("sample has non-finite values".into()));
        }
        self.features.extend_from_slice(features);
        self.labels.extend_from_slice(label);
        Ok(())
    }

    /// Appends every sample of `other`.
    pub fn extend(&mut self, other: &Dataset) -> Result<(), LearnError> {
        if other.inputs != self.inputs || other.outputs != self.outputs {
            return Err(LearnError::Dataset("datasets of different widths".into()));
        }
        self.features.extend_from_slice(&other.features);
        self.labels.extend_from_slice(&other.labels);
        Ok(())
    }

    /// Sample `i`: (features, label).
    pub fn sample(&self, i: usize) -> (&[f32], &[f32]) {
        (&self.features[i * self.inputs..(i + 1) * self.inputs], &self.labels[i * self.outputs..(i + 1) * self.outputs])
    }

    /// A minibatch of `size` samples drawn uniformly with replacement: flat features and labels.
    pub fn batch(&self, size: usize, rng: &mut impl Rng) -> (Vec<f32>, Vec<f32>) {
        let mut x = Vec::with_capacity(size * self.inputs);
        let mut y = Vec::with_capacity(size * self.outputs);
        for _ in 0..size {
            let (f, l) = self.sample(rng.random_range(0..self.len()));
            x.extend_from_slice(f);
            y.extend_from_slice(l);
        }
        (x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn aggregation_keeps_every_sample() {
        let mut d = Dataset::new(2, 1);
        for i in 0..10 {
            d.push(&[i as f32, 1.0], &[i as f32 * 2.0]).unwrap();
        }
        let mut e = Dataset::new(2, 1);
        e.push(&[100.0, 1.0], &[200.0]).unwrap();
        d.extend(&e).unwrap();
        assert_eq!(d.len(), 11);
        for i in 0..10 {
            assert_eq!(d.sample(i), (&[i as f32, 1.0][..], &[i as f32 * 2.0][..]));
        }
        assert_eq!(d.sample(10).1, &[200.0]);
        assert!(d.push(&[1.0], &[1.0]).is_err());
        assert!(d.push(&[f32::NAN, 1.0], &[1.0]).is_err());
        assert_eq!(d.len(), 11);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (x, y) = d.batch(4, &mut rng);
        assert_eq!((x.len(), y.len()), (8, 4));
    }
}
