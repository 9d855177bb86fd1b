//! A fully connected layer for one image (a matrix-vector product), in
//! AVX-512 or AVX2 + FMA. With one image a layer reads each of its weights
//! once: the paper's first fully connected layer is 114 MB at 180x320, and
//! its time is how fast the weights stream from memory. Four output rows
//! at a time, each its own stream of weights against one load of the
//! input, keep the loads in flight; rows are padded to whole vectors.

use crate::direct_conv::Isa;
use crate::PerceptionError;

/// Rows computed together.
const ROWS: usize = 4;

/// A fully connected layer with its weights padded for the kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectDense {
    inputs: usize,
    outputs: usize,
    isa: Isa,
    /// Row length padded to whole vectors.
    stride: usize,
    /// outputs (padded to [`ROWS`]) x stride, zero in the padding.
    weights: Vec<f32>,
    bias: Vec<f32>,
    relu: bool,
}

// Outside x86_64 `new` refuses every instruction set (see `direct_conv`).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unreachable_code, unused_mut, unused_variables))]
impl DirectDense {
    /// `weights` row-major, one row of `inputs` per output; `bias` one per output.
    pub fn new(inputs: usize, outputs: usize, weights: &[f32], bias: &[f32], isa: Isa) -> Result<DirectDense, PerceptionError> {
        if !isa.available() {
            return Err(PerceptionError::Onnx(format!("direct dense layer: this CPU has no {isa:?}")));
        }
        if inputs == 0 || outputs == 0 || weights.len() != inputs * outputs || bias.len() != outputs {
            return Err(PerceptionError::Onnx(format!(
                "direct dense layer: {} weights and {} biases for {inputs} inputs and {outputs} outputs",
                weights.len(),
                bias.len()
            )));
        }
        let lanes = isa.lanes();
        let stride = inputs.div_ceil(lanes) * lanes;
        let rows = outputs.div_ceil(ROWS) * ROWS;
        let mut padded = vec![0.0; rows * stride];
        for (dst, src) in padded.chunks_exact_mut(stride).zip(weights.chunks_exact(inputs)) {
            dst[..inputs].copy_from_slice(src);
        }
        Ok(DirectDense { inputs, outputs, isa, stride, weights: padded, bias: bias.to_vec(), relu: false })
    }

    /// The same layer followed by a ReLU.
    pub fn with_relu(self) -> DirectDense {
        DirectDense { relu: true, ..self }
    }

    /// Inputs and outputs.
    pub fn size(&self) -> (usize, usize) {
        (self.inputs, self.outputs)
    }

    /// Whether it clips negative sums to zero.
    pub fn relu(&self) -> bool {
        self.relu
    }

    /// The instructions it runs on.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// `out` = weights x `x` + bias (then the ReLU, if fused).
    pub fn run(&self, x: &[f32], out: &mut [f32]) -> Result<(), PerceptionError> {
        if x.len() != self.inputs || out.len() != self.outputs {
            return Err(PerceptionError::Onnx(format!(
                "direct dense layer: {} inputs and {} outputs for {}x{}",
                x.len(),
                out.len(),
                self.inputs,
                self.outputs
            )));
        }
        let mut padded = vec![0.0; self.stride];
        padded[..self.inputs].copy_from_slice(x);
        let mut sums = vec![0.0; self.weights.len() / self.stride];
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `new` checked that the CPU has `isa`; `padded` is one
        // row long and `sums` one per weight row.
        unsafe {
            match self.isa {
                Isa::Avx512 => x86::avx512(&self.weights, self.stride, &padded, &mut sums),
                Isa::Avx2 => x86::avx2(&self.weights, self.stride, &padded, &mut sums),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        return Err(PerceptionError::Onnx("direct dense layer: no kernels for this architecture".into()));
        for ((o, s), b) in out.iter_mut().zip(&sums).zip(&self.bias) {
            let v = s + b;
            *o = if self.relu { v.max(0.0) } else { v };
        }
        Ok(())
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::ROWS;
    use std::arch::x86_64::*;

    macro_rules! kernel {
        ($name:ident, $feature:literal, $lanes:literal, $vec:ty, $zero:ident, $load:ident, $fmadd:ident, $sum:expr) => {
            /// # Safety
            /// The CPU must have the feature; `weights` holds `sums.len()`
            /// rows of `stride` (a multiple of the lanes), `x` one row, and
            /// `sums.len()` is a multiple of [`ROWS`].
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn $name(weights: &[f32], stride: usize, x: &[f32], sums: &mut [f32]) {
                for (block, out) in sums.chunks_exact_mut(ROWS).enumerate() {
                    let w = weights.as_ptr().add(block * ROWS * stride);
                    let mut acc: [$vec; ROWS] = [$zero(); ROWS];
                    for c in (0..stride).step_by($lanes) {
                        let xv = $load(x.as_ptr().add(c));
                        for (r, a) in acc.iter_mut().enumerate() {
                            *a = $fmadd($load(w.add(r * stride + c)), xv, *a);
                        }
                    }
                    for (o, a) in out.iter_mut().zip(acc) {
                        *o = $sum(a);
                    }
                }
            }
        };
    }

    #[target_feature(enable = "avx2,fma")]
    unsafe fn sum256(v: __m256) -> f32 {
        let quad = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
        let pair = _mm_add_ps(quad, _mm_movehl_ps(quad, quad));
        _mm_cvtss_f32(_mm_add_ss(pair, _mm_shuffle_ps::<1>(pair, pair)))
    }

    kernel!(avx512, "avx512f", 16, __m512, _mm512_setzero_ps, _mm512_loadu_ps, _mm512_fmadd_ps, |a| _mm512_reduce_add_ps(a));
    kernel!(avx2, "avx2,fma", 8, __m256, _mm256_setzero_ps, _mm256_loadu_ps, _mm256_fmadd_ps, |a| sum256(a));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_equals_the_plain_sum_for_any_size_on_this_cpu() {
        let Some(best) = Isa::detect() else { return };
        let isas: Vec<Isa> = if best == Isa::Avx512 { vec![Isa::Avx512, Isa::Avx2] } else { vec![Isa::Avx2] };
        for (k, &(inputs, outputs)) in [(1664, 1800), (1800, 800), (100, 15), (7, 3), (1, 1)].iter().enumerate() {
            let value = |i: usize, salt: usize| (((i * 7919 + salt * 104_729 + k) % 1000) as f32 / 1000.0) - 0.5;
            let w: Vec<f32> = (0..inputs * outputs).map(|i| value(i, 1)).collect();
            let b: Vec<f32> = (0..outputs).map(|i| value(i, 2)).collect();
            let x: Vec<f32> = (0..inputs).map(|i| value(i, 3)).collect();
            let want: Vec<f64> =
                (0..outputs).map(|o| b[o] as f64 + (0..inputs).map(|i| w[o * inputs + i] as f64 * x[i] as f64).sum::<f64>()).collect();
            for &isa in &isas {
                for relu in [false, true] {
                    let layer = DirectDense::new(inputs, outputs, &w, &b, isa).unwrap();
                    let layer = if relu { layer.with_relu() } else { layer };
                    let mut got = vec![f32::NAN; outputs];
                    layer.run(&x, &mut got).unwrap();
                    for (g, w) in got.iter().zip(&want) {
                        let w = if relu { w.max(0.0) } else { *w };
                        assert!((*g as f64 - w).abs() < 1e-4, "{isa:?} {inputs}x{outputs} relu {relu}: {g} against {w}");
                    }
                }
            }
        }
    }

    #[test]
    fn wrong_sizes_are_refused() {
        let Some(isa) = Isa::detect() else { return };
        assert!(DirectDense::new(4, 2, &[0.0; 7], &[0.0; 2], isa).is_err());
        let layer = DirectDense::new(4, 2, &[0.0; 8], &[0.0; 2], isa).unwrap();
        assert!(layer.run(&[0.0; 3], &mut [0.0; 2]).is_err());
        assert!(layer.run(&[0.0; 4], &mut [0.0; 3]).is_err());
    }
}
