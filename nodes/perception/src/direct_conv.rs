//! A direct convolution (no im2col) for the perception network's wide
//! layers, in AVX-512 or AVX2 + FMA: one image, channels first, valid
//! padding, any kernel and stride. tract-onnx 0.23 builds an im2col patch
//! matrix for them (or, at most 64 inputs per output point over rows at
//! least 128 wide, a direct convolution of its own), which at 90x160 costs
//! three times onnxruntime's first layer (`oil bench perception`).
//!
//! Each input row is split by column into its `stride` phases, so the
//! inputs of consecutive outputs of a row lie next to each other; an output
//! tile is a few channels by a few vectors of a row, held in registers over
//! every tap (input channel x kernel row x kernel column): one load of the
//! row's inputs serves every channel of the tile, one broadcast weight
//! every vector. Sums run in the order bias, then taps by channel, kernel
//! row and column, each a fused multiply-add.

use crate::PerceptionError;

/// The vector instructions the kernel runs on, found at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Isa {
    /// 16 lanes, 32 registers.
    Avx512,
    /// 8 lanes and FMA, 16 registers.
    Avx2,
}

impl Isa {
    /// The best this CPU has, or None (another architecture, or an x86 CPU
    /// without AVX2 and FMA): the network then runs on tract's own kernels.
    pub fn detect() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Some(Isa::Avx512);
            }
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                return Some(Isa::Avx2);
            }
        }
        None
    }

    fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 16,
            Isa::Avx2 => 8,
        }
    }

    /// Whether this CPU has it.
    pub fn available(self) -> bool {
        match Isa::detect() {
            Some(Isa::Avx512) => true,
            Some(Isa::Avx2) => self == Isa::Avx2,
            None => false,
        }
    }

    /// The most vectors a tile row holds, and the channels of a tile for
    /// each count of vectors: the accumulators (channels x vectors) leave
    /// registers for a row's inputs and a weight.
    fn blocks(self) -> &'static [usize] {
        match self {
            Isa::Avx512 => &[8, 8, 6, 5, 5],
            Isa::Avx2 => &[6, 6, 4],
        }
    }

    /// Vectors per tile row and channels per tile for output rows of
    /// `row` values: the count of vectors that leaves the least padding at
    /// the rows' end, the larger on a tie.
    fn tile(self, row: usize) -> (usize, usize) {
        let lanes = self.lanes();
        let blocks = self.blocks();
        let padded = |v: usize| row.div_ceil(v * lanes) * v * lanes;
        let vectors = (1..=blocks.len()).rev().min_by_key(|&v| padded(v)).unwrap_or(1);
        (vectors, blocks[vectors - 1])
    }
}

/// The shape of one convolution: `outputs` filters of `channels` x
/// `kernel` over an image of `input` (height, width), moving by `stride`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ConvShape {
    pub outputs: usize,
    pub channels: usize,
    pub kernel: (usize, usize),
    pub stride: (usize, usize),
    pub input: (usize, usize),
}

impl ConvShape {
    /// Height and width of the output maps.
    pub fn output(&self) -> (usize, usize) {
        let ((kh, kw), (sh, sw), (h, w)) = (self.kernel, self.stride, self.input);
        ((h - kh) / sh + 1, (w - kw) / sw + 1)
    }
}

/// A convolution with its weights packed for the kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectConv {
    shape: ConvShape,
    isa: Isa,
    /// Vectors per tile row, channels per tile.
    tile: (usize, usize),
    /// Weights as [channel block][tap][channel in block], zero past the last filter.
    packed: Vec<f32>,
    bias: Vec<f32>,
    /// Offset of each tap's first input in the phase buffer.
    taps: Vec<usize>,
    /// Length of one phase row: the tiles' width plus the kernel's reach.
    phase_row: usize,
    /// Whether negative sums are clipped to zero (a following ReLU, fused).
    relu: bool,
}

impl DirectConv {
    /// Packs `weights` (filters x channels x kernel rows x kernel columns)
    /// and `bias` (one per filter) for `isa`.
    pub fn new(shape: ConvShape, weights: &[f32], bias: &[f32], isa: Isa) -> Result<DirectConv, PerceptionError> {
        let ConvShape { outputs, channels, kernel: (kh, kw), stride: (sh, sw), input: (h, w) } = shape;
        if outputs == 0 || channels == 0 || kh == 0 || kw == 0 || sh == 0 || sw == 0 || h < kh || w < kw {
            return Err(PerceptionError::Onnx(format!("direct convolution: unusable shape {shape:?}")));
        }
        if !isa.available() {
            return Err(PerceptionError::Onnx(format!("direct convolution: this CPU has no {isa:?}")));
        }
        let tap_count = channels * kh * kw;
        if weights.len() != outputs * tap_count || bias.len() != outputs {
            return Err(PerceptionError::Onnx(format!(
                "direct convolution: {} weights and {} biases for {shape:?}",
                weights.len(),
                bias.len()
            )));
        }
        let (_, ow) = shape.output();
        let tile = isa.tile(ow);
        let (vectors, block) = tile;
        let tiles = ow.div_ceil(vectors * isa.lanes());
        let phase_row = tiles * vectors * isa.lanes() + (kw - 1) / sw + 1;
        let blocks = outputs.div_ceil(block);
        let mut packed = vec![0.0; blocks * tap_count * block];
        for o in 0..outputs {
            for tap in 0..tap_count {
                packed[((o / block) * tap_count + tap) * block + o % block] = weights[o * tap_count + tap];
            }
        }
        let mut taps = Vec::with_capacity(tap_count);
        for c in 0..channels {
            for ky in 0..kh {
                for kx in 0..kw {
                    taps.push(((c * sw + kx % sw) * h + ky) * phase_row + kx / sw);
                }
            }
        }
        Ok(DirectConv { shape, isa, tile, packed, bias: bias.to_vec(), taps, phase_row, relu: false })
    }

    /// The same convolution followed by a ReLU, in one pass.
    pub fn with_relu(self) -> DirectConv {
        DirectConv { relu: true, ..self }
    }

    /// Whether it clips negative sums to zero.
    pub fn relu(&self) -> bool {
        self.relu
    }

    /// Its shape.
    pub fn shape(&self) -> ConvShape {
        self.shape
    }

    /// The instructions it runs on.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The share of the tiles' lanes that hold outputs (the rest is padding
    /// the kernel computes and drops).
    pub fn lane_use(&self) -> f32 {
        let (_, ow) = self.shape.output();
        let span = self.tile.0 * self.isa.lanes();
        ow as f32 / (ow.div_ceil(span) * span) as f32
    }

    /// Convolves `x` (channels x height x width) into `out` (filters x
    /// output height x output width).
    pub fn run(&self, x: &[f32], out: &mut [f32]) -> Result<(), PerceptionError> {
        let ConvShape { outputs, channels, input: (h, w), .. } = self.shape;
        let (oh, ow) = self.shape.output();
        if x.len() != channels * h * w || out.len() != outputs * oh * ow {
            return Err(PerceptionError::Onnx(format!(
                "direct convolution: {} inputs and {} outputs for {:?}",
                x.len(),
                out.len(),
                self.shape
            )));
        }
        let phases = self.split_phases(x);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `isa` was detected on this CPU (only `Isa::detect` makes
        // one on x86_64, and `new` takes it from there); the buffers have
        // the lengths checked above and `split_phases` made.
        unsafe {
            match (self.isa, self.tile) {
                (Isa::Avx512, (5, 5)) => x86::avx512::<5, 5>(self, &phases, out),
                (Isa::Avx512, (4, 5)) => x86::avx512::<4, 5>(self, &phases, out),
                (Isa::Avx512, (3, 6)) => x86::avx512::<3, 6>(self, &phases, out),
                (Isa::Avx512, (2, 8)) => x86::avx512::<2, 8>(self, &phases, out),
                (Isa::Avx512, (1, 8)) => x86::avx512::<1, 8>(self, &phases, out),
                (Isa::Avx2, (3, 4)) => x86::avx2::<3, 4>(self, &phases, out),
                (Isa::Avx2, (2, 6)) => x86::avx2::<2, 6>(self, &phases, out),
                (Isa::Avx2, (1, 6)) => x86::avx2::<1, 6>(self, &phases, out),
                (isa, tile) => unreachable!("no {isa:?} kernel for tile {tile:?}"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (phases, out);
            unreachable!("Isa::detect finds no direct convolution outside x86_64");
        }
        Ok(())
    }

    /// Each input row as its `stride` column phases, zero-padded to the
    /// phase row: [channel][phase][row][phase_row].
    fn split_phases(&self, x: &[f32]) -> Vec<f32> {
        let ConvShape { channels, stride: (_, sw), input: (h, w), .. } = self.shape;
        let mut phases = vec![0.0; channels * sw * h * self.phase_row];
        for c in 0..channels {
            for y in 0..h {
                let src = &x[(c * h + y) * w..][..w];
                for p in 0..sw {
                    let dst = &mut phases[((c * sw + p) * h + y) * self.phase_row..][..self.phase_row];
                    for (d, s) in dst.iter_mut().zip(src.iter().skip(p).step_by(sw)) {
                        *d = *s;
                    }
                }
            }
        }
        phases
    }

    /// Writes one tile's accumulators (`block` filters from `o0`, `vectors x
    /// lanes` outputs of row `y` from column `x0`) into `out`, dropping the
    /// padding.
    fn store(&self, tile: &[f32], lanes: usize, o0: usize, y: usize, x0: usize, out: &mut [f32]) {
        let (oh, ow) = self.shape.output();
        let span = self.tile.0 * lanes;
        let n = (ow - x0).min(span);
        for (q, acc) in tile.chunks_exact(span).enumerate() {
            let o = o0 + q;
            if o >= self.shape.outputs {
                break;
            }
            let dst = &mut out[(o * oh + y) * ow + x0..][..n];
            if self.relu {
                dst.iter_mut().zip(acc).for_each(|(d, a)| *d = a.max(0.0));
            } else {
                dst.copy_from_slice(&acc[..n]);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::DirectConv;
    use std::arch::x86_64::*;

    macro_rules! kernel {
        ($name:ident, $feature:literal, $lanes:literal, $vec:ty, $zero:ident, $set1:ident, $load:ident, $store:ident, $fmadd:ident) => {
            /// # Safety
            /// The CPU must have the feature; `phases` is `split_phases`'s
            /// buffer and `out` the output's length (`DirectConv::run` checks).
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn $name<const V: usize, const B: usize>(conv: &DirectConv, phases: &[f32], out: &mut [f32]) {
                let s = conv.shape;
                let (oh, ow) = s.output();
                let (sh, _) = s.stride;
                let taps = conv.taps.len();
                let span = V * $lanes;
                let mut spill = vec![0.0f32; B * span];
                for y in 0..oh {
                    for (block, weights) in conv.packed.chunks_exact(taps * B).enumerate() {
                        let o0 = block * B;
                        for x0 in (0..ow).step_by(span) {
                            let mut acc: [[$vec; V]; B] = [[$zero(); V]; B];
                            for (q, row) in acc.iter_mut().enumerate() {
                                let b = conv.bias.get(o0 + q).copied().unwrap_or(0.0);
                                row.iter_mut().for_each(|a| *a = $set1(b));
                            }
                            let base = phases.as_ptr().add(sh * y * conv.phase_row + x0);
                            for (tap, &offset) in conv.taps.iter().enumerate() {
                                // in bounds: offset + x0 + span <= a phase row's end
                                let src = base.add(offset);
                                let mut xs: [$vec; V] = [$zero(); V];
                                for (v, xv) in xs.iter_mut().enumerate() {
                                    *xv = $load(src.add(v * $lanes));
                                }
                                let wt = weights.as_ptr().add(tap * B);
                                for (q, row) in acc.iter_mut().enumerate() {
                                    let wv = $set1(*wt.add(q));
                                    for (a, xv) in row.iter_mut().zip(xs.iter()) {
                                        *a = $fmadd(wv, *xv, *a);
                                    }
                                }
                            }
                            for (q, row) in acc.iter().enumerate() {
                                for (v, a) in row.iter().enumerate() {
                                    $store(spill.as_mut_ptr().add(q * span + v * $lanes), *a);
                                }
                            }
                            conv.store(&spill, $lanes, o0, y, x0, out);
                        }
                    }
                }
            }
        };
    }

    kernel!(avx512, "avx512f", 16, __m512, _mm512_setzero_ps, _mm512_set1_ps, _mm512_loadu_ps, _mm512_storeu_ps, _mm512_fmadd_ps);
    kernel!(avx2, "avx2,fma", 8, __m256, _mm256_setzero_ps, _mm256_set1_ps, _mm256_loadu_ps, _mm256_storeu_ps, _mm256_fmadd_ps);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(s: &ConvShape, w: &[f32], b: &[f32], x: &[f32]) -> Vec<f32> {
        let (oh, ow) = s.output();
        let ((kh, kw), (sh, sw), (h, wd)) = (s.kernel, s.stride, s.input);
        let mut out = vec![0.0; s.outputs * oh * ow];
        for o in 0..s.outputs {
            for y in 0..oh {
                for xx in 0..ow {
                    let mut acc = b[o] as f64;
                    for c in 0..s.channels {
                        for ky in 0..kh {
                            for kx in 0..kw {
                                let wv = w[((o * s.channels + c) * kh + ky) * kw + kx] as f64;
                                acc += wv * x[(c * h + sh * y + ky) * wd + sw * xx + kx] as f64;
                            }
                        }
                    }
                    out[(o * oh + y) * ow + xx] = acc as f32;
                }
            }
        }
        out
    }

    fn values(n: usize, seed: u32) -> Vec<f32> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 8) as f32 / (1u32 << 24) as f32 - 0.5
            })
            .collect()
    }

    #[test]
    fn every_tile_equals_the_plain_sum_on_this_cpu() {
        let Some(best) = Isa::detect() else {
            eprintln!("no AVX2 or AVX-512 on this CPU: nothing to test");
            return;
        };
        let isas: Vec<Isa> = if best == Isa::Avx512 { vec![Isa::Avx512, Isa::Avx2] } else { vec![Isa::Avx2] };
        // the network's layers at 90x160 and 180x320, odd sizes, a stride
        // of 3, a rectangular kernel, filters not a multiple of the block
        let shapes = [
            ConvShape { outputs: 20, channels: 3, kernel: (5, 5), stride: (2, 2), input: (90, 160) },
            ConvShape { outputs: 24, channels: 20, kernel: (5, 5), stride: (2, 2), input: (43, 78) },
            ConvShape { outputs: 20, channels: 3, kernel: (5, 5), stride: (2, 2), input: (61, 330) },
            ConvShape { outputs: 7, channels: 2, kernel: (3, 3), stride: (1, 1), input: (9, 21) },
            ConvShape { outputs: 9, channels: 4, kernel: (2, 5), stride: (3, 3), input: (11, 40) },
            ConvShape { outputs: 3, channels: 1, kernel: (1, 1), stride: (1, 1), input: (1, 1) },
        ];
        for (k, s) in shapes.iter().enumerate() {
            let (kh, kw) = s.kernel;
            let w = values(s.outputs * s.channels * kh * kw, k as u32);
            let b = values(s.outputs, 100 + k as u32);
            let x = values(s.channels * s.input.0 * s.input.1, 200 + k as u32);
            let want = reference(s, &w, &b, &x);
            for &isa in &isas {
                let conv = DirectConv::new(*s, &w, &b, isa).unwrap();
                let mut got = vec![f32::NAN; want.len()];
                conv.run(&x, &mut got).unwrap();
                let worst = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0f32, f32::max);
                assert!(worst < 1e-5, "{isa:?} {s:?}: off by {worst}");
                let relu = DirectConv::new(*s, &w, &b, isa).unwrap().with_relu();
                relu.run(&x, &mut got).unwrap();
                let worst = got.iter().zip(&want).map(|(g, w)| (g - w.max(0.0)).abs()).fold(0.0f32, f32::max);
                assert!(worst < 1e-5, "{isa:?} {s:?} with ReLU: off by {worst}");
            }
        }
    }

    #[test]
    fn wrong_sizes_are_refused() {
        let s = ConvShape { outputs: 4, channels: 2, kernel: (3, 3), stride: (1, 1), input: (8, 8) };
        let Some(isa) = Isa::detect() else { return };
        let err = DirectConv::new(s, &[0.0; 10], &[0.0; 4], isa).unwrap_err().to_string();
        assert!(err.contains("10 weights"), "{err}");
        let conv = DirectConv::new(s, &[0.0; 72], &[0.0; 4], isa).unwrap();
        assert!(conv.run(&[0.0; 127], &mut [0.0; 144]).is_err());
        assert!(conv.run(&[0.0; 128], &mut [0.0; 143]).is_err());
        let too_small = ConvShape { input: (2, 8), ..s };
        assert!(DirectConv::new(too_small, &[0.0; 72], &[0.0; 4], isa).is_err());
        if isa == Isa::Avx2 {
            let err = DirectConv::new(s, &[0.0; 72], &[0.0; 4], Isa::Avx512).unwrap_err().to_string();
            assert!(err.contains("no Avx512"), "{err}");
        }
    }
}
