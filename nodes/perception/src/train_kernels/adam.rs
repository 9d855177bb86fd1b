//! Adam as burn 0.22 computes it (`AdamConfig::new()`: beta 0.9 and
//! 0.999, epsilon 1e-5 scaled by the second moment's bias correction, no
//! weight decay), in place on plain arrays, split across rayon's threads
//! for large tensors; each value's update depends on that value alone, so
//! the split changes no number. An update's constants ([`AdamStep`]) can be
//! applied piece by piece, where a gradient is made (the dense layers'
//! fused backward pass).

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

/// The constants of one update (bias corrections of its time step, the
/// learning rate), applied to any piece of any tensor.
#[derive(Debug, Clone, Copy)]
pub struct AdamStep {
    beta_1: f32,
    beta_2: f32,
    combined: f32,
    eps: f32,
    lr: f32,
}

impl AdamStep {
    /// Updates the values `p` with their gradients `g` and moments `m`, `v`.
    #[inline(always)]
    pub fn apply(&self, p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        let (b1, b2) = (self.beta_1, self.beta_2);
        let (f1, f2) = (1.0 - b1, 1.0 - b2);
        for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            *m = *m * b1 + *g * f1;
            *v = *v * b2 + *g * *g * f2;
            *p -= *m * self.combined / (v.sqrt() + self.eps) * self.lr;
        }
    }
}

impl Adam {
    /// Updates taken so far.
    pub fn time(&self) -> i32 {
        self.time
    }

    /// Starts the next update of tensors of `sizes` values (the same at
    /// every call; their moments are made at the first): its constants.
    pub fn begin(&mut self, learning_rate: f64, sizes: &[usize]) -> AdamStep {
        if self.moments.is_empty() {
            self.moments = sizes.iter().map(|n| (vec![0.0; *n], vec![0.0; *n])).collect();
        }
        assert!(
            self.moments.len() == sizes.len() && self.moments.iter().zip(sizes).all(|(m, n)| m.0.len() == *n),
            "the same tensors at every step"
        );
        self.time += 1;
        let bias_correction2_sqrt = (1.0 - self.beta_2.powi(self.time)).sqrt();
        AdamStep {
            beta_1: self.beta_1,
            beta_2: self.beta_2,
            combined: bias_correction2_sqrt / (1.0 - self.beta_1.powi(self.time)),
            eps: self.epsilon * bias_correction2_sqrt,
            lr: learning_rate as f32,
        }
    }

    /// The first and second moments of tensor `index`.
    pub fn moments_mut(&mut self, index: usize) -> (&mut [f32], &mut [f32]) {
        let (m, v) = &mut self.moments[index];
        (m, v)
    }

    /// Applies `step` to tensor `index` (`p` with its gradient `g`), in pieces across the cores.
    pub fn apply(&mut self, step: &AdamStep, index: usize, p: &mut [f32], g: &[f32]) {
        let (m, v) = self.moments_mut(index);
        assert!(p.len() == g.len() && p.len() == m.len(), "a tensor changed size");
        p.par_chunks_mut(PIECE)
            .zip(g.par_chunks(PIECE))
            .zip(m.par_chunks_mut(PIECE))
            .zip(v.par_chunks_mut(PIECE))
            .for_each(|(((p, g), m), v)| step.apply(p, g, m, v));
    }

    /// One update of every tensor in `params` with its gradient in `grads`
    /// (the same tensors in the same order at every call).
    pub fn step(&mut self, learning_rate: f64, params: Vec<&mut [f32]>, grads: Vec<&[f32]>) {
        assert_eq!(params.len(), grads.len(), "one gradient per tensor");
        let sizes: Vec<usize> = params.iter().map(|p| p.len()).collect();
        let step = self.begin(learning_rate, &sizes);
        for (i, (p, g)) in params.into_iter().zip(grads).enumerate() {
            self.apply(&step, i, p, g);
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
