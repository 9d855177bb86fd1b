//! Adam as burn 0.22 computes it (`AdamConfig::new()`: beta 0.9 and
//! 0.999, epsilon 1e-5 scaled by the second moment's bias correction, no
//! weight decay), in place on plain arrays, split across rayon's threads
//! for large tensors; each value's update depends on that value alone, so
//! the split changes no number.

use rayon::prelude::*;

/// Values per parallel piece.
const PIECE: usize = 1 << 16;

/// The optimiser's state for a list of tensors.
#[derive(Debug, Clone)]
pub struct Adam {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    time: i32,
    moments: Vec<(Vec<f32>, Vec<f32>)>,
}

impl Default for Adam {
    fn default() -> Self {
        Adam { beta_1: 0.9, beta_2: 0.999, epsilon: 1e-5, time: 0, moments: Vec::new() }
    }
}

impl Adam {
    /// Updates taken so far.
    pub fn time(&self) -> i32 {
        self.time
    }

    /// One update of every tensor in `params` with its gradient in `grads`
    /// (the same tensors in the same order at every call).
    pub fn step(&mut self, learning_rate: f64, params: Vec<&mut [f32]>, grads: Vec<&[f32]>) {
        assert_eq!(params.len(), grads.len(), "one gradient per tensor");
        if self.moments.is_empty() {
            self.moments = params.iter().map(|p| (vec![0.0; p.len()], vec![0.0; p.len()])).collect();
        }
        assert_eq!(self.moments.len(), params.len(), "the same tensors at every step");
        self.time += 1;
        let (b1, b2) = (self.beta_1, self.beta_2);
        let bias_correction2_sqrt = (1.0 - b2.powi(self.time)).sqrt();
        let combined = bias_correction2_sqrt / (1.0 - b1.powi(self.time));
        let eps = self.epsilon * bias_correction2_sqrt;
        let lr = learning_rate as f32;
        let (f1, f2) = (1.0 - b1, 1.0 - b2);
        for ((p, g), (m, v)) in params.into_iter().zip(grads).zip(&mut self.moments) {
            assert!(p.len() == g.len() && p.len() == m.len(), "a tensor changed size");
            p.par_chunks_mut(PIECE).zip(g.par_chunks(PIECE)).zip(m.par_chunks_mut(PIECE)).zip(v.par_chunks_mut(PIECE)).for_each(
                |(((p, g), m), v)| {
                    for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                        *m = *m * b1 + *g * f1;
                        *v = *v * b2 + *g * *g * f2;
                        *p -= *m * combined / (v.sqrt() + eps) * lr;
                    }
                },
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_steps_move_each_weight_by_the_learning_rate_against_its_gradient() {
        // Adam's first update is lr * g / (|g| + eps'): about lr for a gradient well above epsilon.
        let mut adam = Adam::default();
        let mut w = vec![1.0f32, 1.0, 1.0, 1.0];
        let g = [0.5f32, -2.0, 1e-3, 0.0];
        adam.step(0.01, vec![&mut w], vec![&g]);
        assert!((w[0] - 0.99).abs() < 1e-5 && (w[1] - 1.01).abs() < 1e-5 && (w[2] - 0.99).abs() < 1e-4, "{w:?}");
        assert_eq!(w[3], 1.0, "no gradient, no move");
        adam.step(0.01, vec![&mut w], vec![&g]);
        assert!((w[0] - 0.98).abs() < 1e-5, "the same gradient again: another lr: {w:?}");
        assert_eq!(adam.time(), 2);
    }
}
