//! The fully connected layers of a small batch (the trainer's 16 images)
//! on kernels of ours, where a general matrix product wastes its time: a
//! batch of 16 against fc0's 15,840 x 1,800 weights is a skinny product
//! that `gemm` runs at 17-24 GFLOP/s, packing the 114 MB matrix every time,
//! when streaming it once is what it needs.
//!
//! * [`forward`]: the weights in pieces of rows across the cores, each piece
//!   streamed once front to back, four rows at a time, into partial sums
//!   that stay in the caches.
//! * [`backward_update`]: row by row of the weights, across the cores, the
//!   input's gradient (with the weights before the update), the row's
//!   weight gradient, and Adam's update of the row there and then: the
//!   gradient is never written out, and the weights and both moments make
//!   one pass through memory instead of three.
//!
//! With AVX2 and FMA (found at run time) the loops are compiled for them
//! and use fused multiply-adds; elsewhere they are plain code.

use super::adam::AdamStep;
use rayon::prelude::*;

/// A dense layer on a batch: `n` rows of `ins` inputs, `outs` outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DenseShape {
    /// Rows (the batch).
    pub n: usize,
    /// Inputs per row.
    pub ins: usize,
    /// Outputs per row.
    pub outs: usize,
}

/// Weight rows per piece of [`forward`].
const ROWS_PER_PIECE: usize = 1024;
/// Weight rows per task of [`backward_update`].
const ROWS: usize = 64;

/// Multiply-add: fused where the CPU has it.
trait MulAdd {
    fn mul_add(a: f32, b: f32, c: f32) -> f32;
}

/// `a * b + c` rounded once (compiled inside `#[target_feature(enable = "fma")]` only).
struct Fused;
/// `a * b + c` rounded twice.
struct Plain;

impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
}

impl MulAdd for Plain {
    #[inline(always)]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
}

/// Whether the loops may run compiled for AVX2 and FMA (what the inference kernels check).
fn has_fma() -> bool {
    crate::direct_conv::Isa::Avx2.available()
}

/// `acc[r, :] += x[r, i0..i1] w[i0..i1, :]` for every row r of the batch,
/// `acc` as `[n, outs]`: four weight rows at a time, each output row a long
/// loop over the outputs.
#[inline(always)]
fn partial<M: MulAdd>(acc: &mut [f32], x: &[f32], w: &[f32], sh: DenseShape, i0: usize, i1: usize) {
    let DenseShape { n, ins, outs } = sh;
    let mut i = i0;
    while i + 4 <= i1 {
        let row = |q: usize| &w[(i + q) * outs..(i + q + 1) * outs];
        let (w0, w1, w2, w3) = (row(0), row(1), row(2), row(3));
        for (r, a) in acc.chunks_exact_mut(outs).enumerate().take(n) {
            let xs = &x[r * ins + i..r * ins + i + 4];
            let (x0, x1, x2, x3) = (xs[0], xs[1], xs[2], xs[3]);
            for ((((a, v0), v1), v2), v3) in a.iter_mut().zip(w0).zip(w1).zip(w2).zip(w3) {
                *a = M::mul_add(x3, *v3, M::mul_add(x2, *v2, M::mul_add(x1, *v1, M::mul_add(x0, *v0, *a))));
            }
        }
        i += 4;
    }
    while i < i1 {
        let w0 = &w[i * outs..(i + 1) * outs];
        for (r, a) in acc.chunks_exact_mut(outs).enumerate().take(n) {
            let x0 = x[r * ins + i];
            for (a, v0) in a.iter_mut().zip(w0) {
                *a = M::mul_add(x0, *v0, *a);
            }
        }
        i += 1;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn partial_fma(acc: &mut [f32], x: &[f32], w: &[f32], sh: DenseShape, i0: usize, i1: usize) {
    partial::<Fused>(acc, x, w, sh, i0, i1)
}

/// `y = x w + bias` for `n` rows: `x` `[n, ins]`, `w` `[ins, outs]`, `y`
/// `[n, outs]`. The weights are split into pieces of [`ROWS_PER_PIECE`]
/// rows, each streamed once, front to back, into its own partial sums
/// (which the caches hold: 115 kB for fc0), summed in piece order — the
/// same numbers on any number of threads.
pub fn forward(x: &[f32], w: &[f32], bias: &[f32], sh: DenseShape, y: &mut [f32]) {
    let DenseShape { n, ins, outs } = sh;
    assert!(x.len() >= n * ins && w.len() >= ins * outs && bias.len() >= outs && y.len() >= n * outs, "dense forward: sizes");
    let fma = has_fma();
    let pieces: Vec<Vec<f32>> = (0..ins.div_ceil(ROWS_PER_PIECE))
        .into_par_iter()
        .map(|p| {
            let (i0, i1) = (p * ROWS_PER_PIECE, ((p + 1) * ROWS_PER_PIECE).min(ins));
            let mut acc = vec![0.0f32; n * outs];
            #[cfg(target_arch = "x86_64")]
            if fma {
                // SAFETY: the CPU has AVX2 and FMA (checked above).
                unsafe { partial_fma(&mut acc, x, w, sh, i0, i1) };
                return acc;
            }
            let _ = fma;
            partial::<Plain>(&mut acc, x, w, sh, i0, i1);
            acc
        })
        .collect();
    for (r, y) in y[..n * outs].chunks_exact_mut(outs).enumerate() {
        y.copy_from_slice(&bias[..outs]);
        for piece in &pieces {
            for (y, a) in y.iter_mut().zip(&piece[r * outs..(r + 1) * outs]) {
                *y += a;
            }
        }
    }
}

/// A run of weight rows from row `i0` on, with their moments and their
/// share of the input's gradient (`dxt`, `[rows, n]`).
struct Rows<'a> {
    i0: usize,
    w: &'a mut [f32],
    m: &'a mut [f32],
    v: &'a mut [f32],
    dxt: &'a mut [f32],
}

/// For each row of `rows`: the input's gradient `dxt[i, r]`, then the
/// row's gradient (into `g`), then Adam's update.
#[inline(always)]
fn rows<M: MulAdd>(x: &[f32], dz: &[f32], sh: DenseShape, rows: Rows<'_>, step: &AdamStep, g: &mut [f32]) {
    let DenseShape { n, ins, outs } = sh;
    let Rows { i0, w, m, v, dxt } = rows;
    for (li, ((wr, (mr, vr)), dx)) in
        w.chunks_exact_mut(outs).zip(m.chunks_exact_mut(outs).zip(v.chunks_exact_mut(outs))).zip(dxt.chunks_exact_mut(n)).enumerate()
    {
        let i = i0 + li;
        for (r, d) in dx.iter_mut().enumerate() {
            let dzr = &dz[r * outs..(r + 1) * outs];
            // 32 partial sums: four vectors of eight, so the fused
            // multiply-adds do not wait on each other's latency.
            let mut acc = [0.0f32; 32];
            let (head, tail) = (dzr.len() / 32 * 32, dzr.len() % 32);
            for (a, b) in dzr[..head].chunks_exact(32).zip(wr[..head].chunks_exact(32)) {
                for k in 0..32 {
                    acc[k] = M::mul_add(a[k], b[k], acc[k]);
                }
            }
            let mut sum = acc.iter().sum::<f32>();
            for k in 0..tail {
                sum = M::mul_add(dzr[head + k], wr[head + k], sum);
            }
            *d = sum;
        }
        g.fill(0.0);
        for r in 0..n {
            let xr = x[r * ins + i];
            for (g, d) in g.iter_mut().zip(&dz[r * outs..(r + 1) * outs]) {
                *g = M::mul_add(xr, *d, *g);
            }
        }
        step.apply(wr, g, mr, vr);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rows_fma(x: &[f32], dz: &[f32], sh: DenseShape, run: Rows<'_>, step: &AdamStep, g: &mut [f32]) {
    rows::<Fused>(x, dz, sh, run, step, g)
}

/// The backward pass of `y = x w + b` and Adam's update of `w` in one:
/// `x` `[n, ins]` the layer's input, `dz` `[n, outs]` the loss's gradient at
/// `y`; `w` `[ins, outs]` is updated in place with its moments `m`, `v` by
/// `step`; `dx` `[n, ins]` gets the input's gradient, taken with the weights
/// before the update. (The bias is the caller's: its gradient is `dz`'s
/// column sums.)
#[allow(clippy::too_many_arguments)]
pub fn backward_update(
    x: &[f32],
    dz: &[f32],
    sh: DenseShape,
    w: &mut [f32],
    m: &mut [f32],
    v: &mut [f32],
    step: &AdamStep,
    dx: &mut [f32],
) {
    let DenseShape { n, ins, outs } = sh;
    assert!(x.len() >= n * ins && dz.len() >= n * outs && dx.len() >= n * ins, "dense backward: sizes");
    assert!(w.len() == ins * outs && m.len() == w.len() && v.len() == w.len(), "dense backward: weights and moments");
    let fma = has_fma();
    let mut dxt = vec![0.0f32; ins * n];
    w.par_chunks_mut(ROWS * outs)
        .zip(m.par_chunks_mut(ROWS * outs))
        .zip(v.par_chunks_mut(ROWS * outs))
        .zip(dxt.par_chunks_mut(ROWS * n))
        .enumerate()
        .for_each_init(
            || vec![0.0f32; outs],
            |g, (t, (((w, m), v), dxt))| {
                let run = Rows { i0: t * ROWS, w, m, v, dxt };
                #[cfg(target_arch = "x86_64")]
                if fma {
                    // SAFETY: the CPU has AVX2 and FMA (checked above).
                    unsafe { rows_fma(x, dz, sh, run, step, g) };
                    return;
                }
                let _ = fma;
                rows::<Plain>(x, dz, sh, run, step, g);
            },
        );
    for (i, row) in dxt.chunks_exact(n).enumerate() {
        for (r, d) in row.iter().enumerate() {
            dx[r * ins + i] = *d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train_kernels::adam::Adam;

    fn values(n: usize, seed: usize) -> Vec<f32> {
        (0..n).map(|i| (((i * 7919 + seed * 104729) % 2003) as f32 / 2003.0 - 0.5) * 2.0).collect()
    }

    #[test]
    fn forward_equals_the_plain_sum_for_odd_sizes() {
        for (n, ins, outs) in [(1, 1, 1), (3, 7, 5), (16, 37, 130), (5, 64, 64)] {
            let (x, w, b) = (values(n * ins, 1), values(ins * outs, 2), values(outs, 3));
            let mut y = vec![f32::NAN; n * outs];
            forward(&x, &w, &b, DenseShape { n, ins, outs }, &mut y);
            for r in 0..n {
                for c in 0..outs {
                    let want: f64 = b[c] as f64 + (0..ins).map(|i| (x[r * ins + i] * w[i * outs + c]) as f64).sum::<f64>();
                    assert!((y[r * outs + c] as f64 - want).abs() < 1e-4 * (1.0 + want.abs()), "{n}x{ins}x{outs} [{r},{c}]");
                }
            }
        }
    }

    #[test]
    fn the_fused_backward_gives_the_plain_gradients_and_adams_update() {
        for (n, ins, outs) in [(1, 3, 2), (4, 70, 13), (16, 130, 90)] {
            let (x, dz, w0) = (values(n * ins, 4), values(n * outs, 5), values(ins * outs, 6));
            // The plain way: the gradients, then Adam.
            let grad: Vec<f32> = (0..ins * outs).map(|k| (0..n).map(|r| x[r * ins + k / outs] * dz[r * outs + k % outs]).sum()).collect();
            let want_dx: Vec<f32> =
                (0..n * ins).map(|k| (0..outs).map(|c| dz[(k / ins) * outs + c] * w0[(k % ins) * outs + c]).sum()).collect();
            let mut plain = w0.clone();
            let mut adam = Adam::default();
            adam.step(1e-3, vec![&mut plain], vec![&grad]);
            // The fused way, twice (the second update reads the moments the first left).
            let mut fused = w0.clone();
            let mut adam2 = Adam::default();
            let step = adam2.begin(1e-3, &[w0.len()]);
            let (m, v) = adam2.moments_mut(0);
            let mut dx = vec![f32::NAN; n * ins];
            backward_update(&x, &dz, DenseShape { n, ins, outs }, &mut fused, m, v, &step, &mut dx);
            for (a, b) in dx.iter().zip(&want_dx) {
                assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "{n}x{ins}x{outs} dx {a} vs {b}");
            }
            for (a, b) in fused.iter().zip(&plain) {
                assert!((a - b).abs() < 2e-5, "{n}x{ins}x{outs} weight {a} vs {b}");
            }
            adam.step(1e-3, vec![&mut plain], vec![&grad]);
            let step = adam2.begin(1e-3, &[w0.len()]);
            let (m, v) = adam2.moments_mut(0);
            backward_update(&x, &dz, DenseShape { n, ins, outs }, &mut fused, m, v, &step, &mut dx);
            for (a, b) in fused.iter().zip(&plain) {
                assert!((a - b).abs() < 2e-5, "{n}x{ins}x{outs} second step: weight {a} vs {b}");
            }
        }
    }
}
