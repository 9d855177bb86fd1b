//! A valid, strided convolution with bias and ReLU, forward and backward,
//! for one image: the patches laid out as a matrix (im2col, `[c k k,
//! positions]`), one matrix product with the filters `[out, c k k]`, and back
//! through the same products, the patches' gradient scattered onto the
//! input (col2im). One image per call, so a batch's images run on all cores
//! side by side and each image's weight gradient is its own (summed in image
//! order afterwards: the same numbers whatever the number of threads).

use super::matmul::{matmul, Mat, Threads};

/// One convolution's shape: input maps `c` x `h` x `w`, `o` filters of
/// `k` x `k`, stride `s`, no padding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvShape {
    /// Input channels.
    pub c: usize,
    /// Input rows.
    pub h: usize,
    /// Input columns.
    pub w: usize,
    /// Filters (output channels).
    pub o: usize,
    /// Kernel size.
    pub k: usize,
    /// Stride.
    pub s: usize,
}

impl ConvShape {
    /// Output rows.
    pub fn out_h(&self) -> usize {
        (self.h - self.k) / self.s + 1
    }

    /// Output columns.
    pub fn out_w(&self) -> usize {
        (self.w - self.k) / self.s + 1
    }

    /// Output positions per map.
    pub fn positions(&self) -> usize {
        self.out_h() * self.out_w()
    }

    /// Values of one patch (`c k k`).
    pub fn patch(&self) -> usize {
        self.c * self.k * self.k
    }

    /// Values of the input.
    pub fn input_len(&self) -> usize {
        self.c * self.h * self.w
    }

    /// Values of the output.
    pub fn output_len(&self) -> usize {
        self.o * self.positions()
    }

    /// Values of the patch matrix.
    pub fn cols_len(&self) -> usize {
        self.positions() * self.patch()
    }
}

/// Values per phase row of a `w`-wide row at stride `s`.
fn phase_width(w: usize, s: usize) -> usize {
    w.div_ceil(s)
}

/// Values of the input in its column phases, `[c, h, s, phase width]`.
fn phases_len(sh: &ConvShape) -> usize {
    sh.c * sh.h * sh.s * phase_width(sh.w, sh.s)
}

/// `x` (`[c, h, w]`) split into its stride's column phases, `[c, h, s,
/// phase width]`: phase q of a row holds its values q, q + s, q + 2s, ...,
/// so every tap of a strided convolution reads one contiguous run.
fn split_phases(x: &[f32], sh: &ConvShape, phases: &mut Vec<f32>) {
    let (s, pw) = (sh.s, phase_width(sh.w, sh.s));
    phases.clear();
    phases.resize(phases_len(sh), 0.0);
    for (row, out) in x[..sh.input_len()].chunks_exact(sh.w).zip(phases.chunks_exact_mut(s * pw)) {
        for (q, plane) in out.chunks_exact_mut(pw).enumerate() {
            for (o, v) in plane.iter_mut().zip(row[q..].iter().step_by(s)) {
                *o = *v;
            }
        }
    }
}

/// The source of tap (`ci`, `ky`, `kx`) under output row `oy`: its run in
/// the phase layout (stride above 1) or in `x` itself.
#[inline(always)]
fn tap_start(sh: &ConvShape, ci: usize, ky: usize, kx: usize, oy: usize) -> usize {
    let y = oy * sh.s + ky;
    if sh.s == 1 {
        (ci * sh.h + y) * sh.w + kx
    } else {
        let pw = phase_width(sh.w, sh.s);
        ((ci * sh.h + y) * sh.s + kx % sh.s) * pw + kx / sh.s
    }
}

/// The patch matrix of `x` (`[c, h, w]`) as `[c k k, positions]`: row
/// (channel, kernel row, kernel column) holds that tap's input under every
/// output position — for each output row one contiguous run, from `x` at
/// stride 1, from its column phases (`phases`, scratch) above — so the
/// copies are long.
pub fn im2col(x: &[f32], sh: &ConvShape, cols: &mut [f32], phases: &mut Vec<f32>) {
    let (ow, k) = (sh.out_w(), sh.k);
    let src: &[f32] = if sh.s == 1 {
        x
    } else {
        split_phases(x, sh, phases);
        phases
    };
    for (tap, row) in cols[..sh.cols_len()].chunks_exact_mut(sh.positions()).enumerate() {
        let (ci, ky, kx) = (tap / (k * k), tap / k % k, tap % k);
        for (oy, out) in row.chunks_exact_mut(ow).enumerate() {
            let start = tap_start(sh, ci, ky, kx, oy);
            out.copy_from_slice(&src[start..start + ow]);
        }
    }
}

/// Adds the patch matrix's gradient `dcols` (`[c k k, positions]`) onto the
/// input's, `dx` (`[c, h, w]`), through the column phases (`phases`, scratch)
/// at strides above 1.
pub fn col2im(dcols: &[f32], sh: &ConvShape, dx: &mut [f32], phases: &mut Vec<f32>) {
    let (ow, k, s) = (sh.out_w(), sh.k, sh.s);
    if s > 1 {
        phases.clear();
        phases.resize(phases_len(sh), 0.0);
    }
    for (tap, row) in dcols[..sh.cols_len()].chunks_exact(sh.positions()).enumerate() {
        let (ci, ky, kx) = (tap / (k * k), tap / k % k, tap % k);
        for (oy, g) in row.chunks_exact(ow).enumerate() {
            let start = tap_start(sh, ci, ky, kx, oy);
            let run = if s == 1 { &mut dx[start..start + ow] } else { &mut phases[start..start + ow] };
            for (d, g) in run.iter_mut().zip(g) {
                *d += g;
            }
        }
    }
    if s > 1 {
        let pw = phase_width(sh.w, s);
        for (row, planes) in dx[..sh.input_len()].chunks_exact_mut(sh.w).zip(phases.chunks_exact(s * pw)) {
            for (q, plane) in planes.chunks_exact(pw).enumerate() {
                for (d, g) in row[q..].iter_mut().step_by(s).zip(plane) {
                    *d += g;
                }
            }
        }
    }
}

/// `y = relu(conv(x, weight) + bias)` for one image, `y` as `[o, positions]`
/// (the output maps, channels first); `cols` keeps the patch matrix for the
/// backward pass (making it again there was slower: 473 against 420 ms a
/// step at 180x320); `phases` is scratch. A NaN stays a NaN (it is not
/// hidden as a zero).
pub fn forward(x: &[f32], sh: &ConvShape, weight: &[f32], bias: &[f32], cols: &mut [f32], y: &mut [f32], phases: &mut Vec<f32>) {
    let (p, patch) = (sh.positions(), sh.patch());
    im2col(x, sh, cols, phases);
    matmul(y, Mat::rows(weight, sh.o, patch), Mat::rows(&cols[..p * patch], patch, p), false, Threads::One);
    for (map, b) in y[..sh.output_len()].chunks_exact_mut(p).zip(bias) {
        for v in map {
            let z = *v + b;
            *v = if z <= 0.0 { 0.0 } else { z };
        }
    }
}

/// The gradients of one image through [`forward`]: `dy` holds the loss's
/// gradient with respect to `y` and is turned into the gradient before the
/// ReLU in place; `dweight` and `dbias` get this image's gradients
/// (overwritten); `cols`, the patch matrix `forward` left, is overwritten
/// with its gradient; with `dx`, the input's gradient is written there
/// (`phases`: scratch).
#[allow(clippy::too_many_arguments)]
pub fn backward(
    sh: &ConvShape,
    weight: &[f32],
    y: &[f32],
    dy: &mut [f32],
    cols: &mut [f32],
    dweight: &mut [f32],
    dbias: &mut [f32],
    dx: Option<&mut [f32]>,
    phases: &mut Vec<f32>,
) {
    let (p, patch, o) = (sh.positions(), sh.patch(), sh.o);
    let dy = &mut dy[..o * p];
    for (g, v) in dy.iter_mut().zip(&y[..o * p]) {
        if *v <= 0.0 {
            *g = 0.0;
        }
    }
    for (b, map) in dbias.iter_mut().zip(dy.chunks_exact(p)) {
        *b = map.iter().sum();
    }
    matmul(dweight, Mat::rows(dy, o, p), Mat::transposed(&cols[..p * patch], p, patch), false, Threads::One);
    if let Some(dx) = dx {
        matmul(cols, Mat::transposed(weight, patch, o), Mat::rows(dy, o, p), false, Threads::One);
        dx[..sh.input_len()].fill(0.0);
        col2im(cols, sh, dx, phases);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook convolution, pre-activation: the one the inference kernels are tested against.
    fn reference(x: &[f32], sh: &ConvShape, weight: &[f32], bias: &[f32]) -> Vec<f32> {
        let shape = crate::direct_conv::ConvShape {
            outputs: sh.o,
            channels: sh.c,
            kernel: (sh.k, sh.k),
            stride: (sh.s, sh.s),
            input: (sh.h, sh.w),
        };
        crate::direct_conv::tests::reference(&shape, weight, bias, x)
    }

    fn values(n: usize, seed: usize) -> Vec<f32> {
        (0..n).map(|i| (((i * 7919 + seed * 104729) % 2003) as f32 / 2003.0 - 0.5) * 2.0).collect()
    }

    /// Loss: sum of `g * y` for fixed `g`; its gradient by our backward
    /// against central differences of the reference, at a few weights,
    /// biases and inputs.
    fn check_gradients(sh: ConvShape) {
        let x = values(sh.input_len(), 1);
        let weight: Vec<f32> = values(sh.o * sh.patch(), 2).iter().map(|v| v * 0.3).collect();
        let bias = values(sh.o, 3);
        let g = values(sh.output_len(), 4);
        let loss =
            |x: &[f32], w: &[f32], b: &[f32]| -> f64 { reference(x, &sh, w, b).iter().zip(&g).map(|(z, g)| (z.max(0.0) * g) as f64).sum() };
        let mut cols = vec![0.0; sh.cols_len()];
        let mut y = vec![0.0; sh.output_len()];
        let mut phases = Vec::new();
        forward(&x, &sh, &weight, &bias, &mut cols, &mut y, &mut phases);
        for (a, z) in y.iter().zip(reference(&x, &sh, &weight, &bias)) {
            assert!((a - z.max(0.0)).abs() < 1e-4, "{sh:?}: forward {a} vs {}", z.max(0.0));
        }
        let mut dy = g.clone();
        let (mut dw, mut db, mut dx) = (vec![0.0; weight.len()], vec![0.0; sh.o], vec![0.0; sh.input_len()]);
        backward(&sh, &weight, &y, &mut dy, &mut cols, &mut dw, &mut db, Some(&mut dx), &mut phases);
        let eps = 1e-2f32;
        let numeric = |f: &dyn Fn(f32) -> f64| ((f(eps) - f(-eps)) / (2.0 * eps as f64)) as f32;
        let close = |a: f32, b: f32, what: &str| assert!((a - b).abs() < 2e-2 * (1.0 + b.abs()), "{sh:?} {what}: {a} vs numeric {b}");
        for i in (0..weight.len()).step_by(weight.len() / 7 + 1) {
            let n = numeric(&|d| {
                let mut w = weight.clone();
                w[i] += d;
                loss(&x, &w, &bias)
            });
            close(dw[i], n, &format!("dweight[{i}]"));
        }
        for i in 0..sh.o {
            let n = numeric(&|d| {
                let mut b = bias.clone();
                b[i] += d;
                loss(&x, &weight, &b)
            });
            close(db[i], n, &format!("dbias[{i}]"));
        }
        for i in (0..x.len()).step_by(x.len() / 11 + 1) {
            let n = numeric(&|d| {
                let mut xx = x.clone();
                xx[i] += d;
                loss(&xx, &weight, &bias)
            });
            close(dx[i], n, &format!("dx[{i}]"));
        }
    }

    #[test]
    fn forward_and_backward_agree_with_the_textbook_convolution_and_its_derivative() {
        // The real layers' kernels and strides, on small odd-sized maps.
        check_gradients(ConvShape { c: 3, h: 13, w: 17, o: 4, k: 5, s: 2 });
        check_gradients(ConvShape { c: 5, h: 11, w: 9, o: 3, k: 3, s: 1 });
        check_gradients(ConvShape { c: 2, h: 6, w: 7, o: 5, k: 5, s: 2 });
        // Odd and even widths at stride 2 (the last column phase one shorter or not), and stride 3.
        check_gradients(ConvShape { c: 2, h: 9, w: 12, o: 3, k: 5, s: 2 });
        check_gradients(ConvShape { c: 2, h: 10, w: 11, o: 2, k: 3, s: 3 });
    }
}
