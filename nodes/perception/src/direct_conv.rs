//! A direct convolution (no im2col) for the perception network's layers,
//! in AVX-512 or AVX2 + FMA: one image, channels first, valid padding, any
//! kernel and stride. tract-onnx 0.23 builds an im2col patch matrix for
//! them (or, at most 64 inputs per output point over rows at least 128
//! wide, a direct convolution of its own), which at 90x160 costs three
//! times onnxruntime's first layer (`oil bench perception`).
//!
//! A tile of outputs stays in registers over every tap (input channel x
//! kernel row x kernel column), laid out one of two ways, whichever fills
//! more of the vector lanes for the layer's shape:
//!
//! * [`Tile::Rows`], for wide rows and few filters: a few filters by a few
//!   vectors of one output row. Each input row is split by column into its
//!   `stride` phases, so the inputs of consecutive outputs lie next to each
//!   other: one load of a row's inputs serves every filter of the tile, one
//!   broadcast weight every vector.
//! * [`Tile::Filters`], for narrow rows: a few outputs of one row by a few
//!   vectors of filters. One broadcast input serves every filter vector, one
//!   load of the tap's weights every output.
//!
//! Sums run in the order bias, then taps by channel, kernel row and
//! column, each a fused multiply-add.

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

    /// Whether this CPU has it.
    pub fn available(self) -> bool {
        match Isa::detect() {
            Some(Isa::Avx512) => true,
            Some(Isa::Avx2) => self == Isa::Avx2,
            None => false,
        }
    }

    pub(crate) fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 16,
            Isa::Avx2 => 8,
        }
    }

    /// [`Tile::Rows`]: the most vectors of a row a tile holds, and its
    /// filters for each count of vectors (the accumulators, filters x
    /// vectors, leave registers for a row's inputs and a weight).
    fn row_blocks(self) -> &'static [usize] {
        match self {
            Isa::Avx512 => &[8, 8, 6, 5, 5],
            Isa::Avx2 => &[6, 6, 4],
        }
    }

    /// [`Tile::Filters`]: vectors of filters, and the outputs of a row a tile
    /// holds at most and at least.
    fn filter_tile(self) -> (usize, usize, usize) {
        match self {
            Isa::Avx512 => (2, 12, 6),
            Isa::Avx2 => (1, 12, 6),
        }
    }

    /// The tile for `outputs` filters over rows of `row` outputs, with the
    /// share of its lanes that hold outputs. Each candidate is scored by that
    /// share times the share of its per-tap instructions that are
    /// multiply-adds (a rows tile of V vectors by B filters loads V vectors
    /// and broadcasts B weights for V x B of them; a filters tile of X
    /// columns by C vectors broadcasts X inputs and loads C weight vectors
    /// for X x C): a tile of few accumulators spends its time on loads. A
    /// tie goes to [`Tile::Rows`], and within a layout to the larger tile.
    fn tile(self, outputs: usize, row: usize) -> (Tile, f32) {
        let lanes = self.lanes();
        let fill = |used: usize, step: usize| used as f32 / (used.div_ceil(step) * step) as f32;
        let work = |fmas: usize, moves: usize| fmas as f32 / (fmas + moves) as f32;
        let blocks = self.row_blocks();
        let rows = (1..=blocks.len()).rev().map(|v| {
            let b = blocks[v - 1];
            let used = fill(row, v * lanes) * fill(outputs, b);
            (Tile::Rows { vectors: v, filters: b }, used, used * work(v * b, v + b))
        });
        let (c, most, least) = self.filter_tile();
        let filters = (least..=most).rev().map(|x| {
            let used = fill(row, x) * fill(outputs, c * lanes);
            (Tile::Filters { columns: x, vectors: c }, used, used * work(x * c, x + c))
        });
        let (tile, used, _) =
            rows.chain(filters)
                .fold((Tile::Rows { vectors: 1, filters: blocks[0] }, 0.0, f32::MIN), |best, t| if t.2 > best.2 { t } else { best });
        (tile, used)
    }
}

/// How a tile of outputs is laid out in registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Tile {
    /// `filters` filters by `vectors` vectors of one output row.
    Rows {
        /// SIMD vectors of one output row.
        vectors: usize,
        /// Filters.
        filters: usize,
    },
    /// `columns` outputs of one row by `vectors` vectors of filters.
    Filters {
        /// Outputs of one row.
        columns: usize,
        /// SIMD vectors of filters.
        vectors: usize,
    },
}

/// The shape of one convolution: `outputs` filters of `channels` x
/// `kernel` over an image of `input` (height, width), moving by `stride`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ConvShape {
    /// Filters.
    pub outputs: usize,
    /// Input channels.
    pub channels: usize,
    /// Kernel (height, width).
    pub kernel: (usize, usize),
    /// Stride (rows, columns).
    pub stride: (usize, usize),
    /// Input (height, width).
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
    tile: Tile,
    /// The share of the tiles' lanes that hold outputs.
    lane_use: f32,
    /// Weights as [filter block][tap][filter in block], zero past the last filter.
    packed: Vec<f32>,
    /// One per filter, zero past the last (a whole number of blocks).
    bias: Vec<f32>,
    /// Offset of each tap's first input in the prepared input.
    taps: Vec<usize>,
    /// Length of one row of the prepared input.
    row_len: usize,
    /// Whether negative sums are clipped to zero (a following ReLU, fused).
    relu: bool,
}

// Outside x86_64 `Isa::detect` finds nothing, `new` refuses every
// instruction set and the kernels are not compiled: what only they call
// would read as dead code there.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unreachable_code, unused_mut, unused_variables))]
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
        let lanes = isa.lanes();
        let (tile, lane_use) = isa.tile(outputs, ow);
        let (block, row_len) = match tile {
            // each input row as its stride's column phases, each as long as the tiles plus the kernel's reach
            Tile::Rows { vectors, filters } => (filters, ow.div_ceil(vectors * lanes) * vectors * lanes + (kw - 1) / sw + 1),
            // each input row as it is, with room for the last tile's outputs past the row's end
            Tile::Filters { columns, vectors } => (vectors * lanes, sw * (ow.div_ceil(columns) * columns - 1) + kw),
        };
        let blocks = outputs.div_ceil(block);
        let mut packed = vec![0.0; blocks * tap_count * block];
        for o in 0..outputs {
            for tap in 0..tap_count {
                packed[((o / block) * tap_count + tap) * block + o % block] = weights[o * tap_count + tap];
            }
        }
        let mut padded_bias = vec![0.0; blocks * block];
        padded_bias[..outputs].copy_from_slice(bias);
        let mut taps = Vec::with_capacity(tap_count);
        for c in 0..channels {
            for ky in 0..kh {
                for kx in 0..kw {
                    taps.push(match tile {
                        Tile::Rows { .. } => ((c * sw + kx % sw) * h + ky) * row_len + kx / sw,
                        Tile::Filters { .. } => (c * h + ky) * row_len + kx,
                    });
                }
            }
        }
        Ok(DirectConv { shape, isa, tile, lane_use, packed, bias: padded_bias, taps, row_len, relu: false })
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

    /// How its tiles are laid out.
    pub fn tile(&self) -> Tile {
        self.tile
    }

    /// The share of the tiles' lanes that hold outputs (the rest is padding
    /// the kernel computes and drops).
    pub fn lane_use(&self) -> f32 {
        self.lane_use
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
        let prepared = self.prepare(x);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `new` checked that this CPU has `isa`; the buffers have
        // the lengths checked above and `prepare` made.
        unsafe {
            use x86::{filters_avx2, filters_avx512, rows_avx2, rows_avx512};
            let p = prepared.as_slice();
            match (self.isa, self.tile) {
                (Isa::Avx512, Tile::Rows { vectors: 5, filters: 5 }) => rows_avx512::<5, 5>(self, p, out),
                (Isa::Avx512, Tile::Rows { vectors: 4, filters: 5 }) => rows_avx512::<4, 5>(self, p, out),
                (Isa::Avx512, Tile::Rows { vectors: 3, filters: 6 }) => rows_avx512::<3, 6>(self, p, out),
                (Isa::Avx512, Tile::Rows { vectors: 2, filters: 8 }) => rows_avx512::<2, 8>(self, p, out),
                (Isa::Avx512, Tile::Rows { vectors: 1, filters: 8 }) => rows_avx512::<1, 8>(self, p, out),
                (Isa::Avx2, Tile::Rows { vectors: 3, filters: 4 }) => rows_avx2::<3, 4>(self, p, out),
                (Isa::Avx2, Tile::Rows { vectors: 2, filters: 6 }) => rows_avx2::<2, 6>(self, p, out),
                (Isa::Avx2, Tile::Rows { vectors: 1, filters: 6 }) => rows_avx2::<1, 6>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 12, vectors: 2 }) => filters_avx512::<12, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 11, vectors: 2 }) => filters_avx512::<11, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 10, vectors: 2 }) => filters_avx512::<10, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 9, vectors: 2 }) => filters_avx512::<9, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 8, vectors: 2 }) => filters_avx512::<8, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 7, vectors: 2 }) => filters_avx512::<7, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 6, vectors: 2 }) => filters_avx512::<6, 2>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 12, vectors: 1 }) => filters_avx2::<12, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 11, vectors: 1 }) => filters_avx2::<11, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 10, vectors: 1 }) => filters_avx2::<10, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 9, vectors: 1 }) => filters_avx2::<9, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 8, vectors: 1 }) => filters_avx2::<8, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 7, vectors: 1 }) => filters_avx2::<7, 1>(self, p, out),
                (Isa::Avx2, Tile::Filters { columns: 6, vectors: 1 }) => filters_avx2::<6, 1>(self, p, out),
                (isa, tile) => unreachable!("no {isa:?} kernel for {tile:?}"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (prepared, out);
            return Err(PerceptionError::Onnx("direct convolution: no kernels for this architecture".into()));
        }
        Ok(())
    }

    /// The input as the tiles read it, zero-padded to `row_len`:
    /// [`Tile::Rows`] each row as its stride's column phases,
    /// [channel][phase][row][row_len]; [`Tile::Filters`] the rows as they
    /// are, [channel][row][row_len].
    fn prepare(&self, x: &[f32]) -> Vec<f32> {
        let ConvShape { channels, stride: (_, sw), input: (h, w), .. } = self.shape;
        let phases = if matches!(self.tile, Tile::Rows { .. }) { sw } else { 1 };
        let mut prepared = vec![0.0; channels * phases * h * self.row_len];
        for c in 0..channels {
            for y in 0..h {
                let src = &x[(c * h + y) * w..][..w];
                for p in 0..phases {
                    let dst = &mut prepared[((c * phases + p) * h + y) * self.row_len..][..self.row_len];
                    for (d, s) in dst.iter_mut().zip(src.iter().skip(p).step_by(phases)) {
                        *d = *s;
                    }
                }
            }
        }
        prepared
    }

    fn put(&self, v: f32) -> f32 {
        if self.relu {
            v.max(0.0)
        } else {
            v
        }
    }

    /// Writes a [`Tile::Rows`] tile (`spill`: a row of `span` outputs per
    /// filter from `o0`, from column `x0` of row `y`) into `out`, dropping
    /// the padding.
    fn store_rows(&self, spill: &[f32], span: usize, o0: usize, y: usize, x0: usize, out: &mut [f32]) {
        let (oh, ow) = self.shape.output();
        let n = (ow - x0).min(span);
        for (q, acc) in spill.chunks_exact(span).enumerate().take(self.shape.outputs.saturating_sub(o0)) {
            let dst = &mut out[((o0 + q) * oh + y) * ow + x0..][..n];
            dst.iter_mut().zip(acc).for_each(|(d, a)| *d = self.put(*a));
        }
    }

    /// Writes a [`Tile::Filters`] tile (`spill`: `block` filters from `o0`
    /// per output column from `x0` of row `y`) into `out`, dropping the padding.
    fn store_filters(&self, spill: &[f32], block: usize, o0: usize, y: usize, x0: usize, out: &mut [f32]) {
        let (oh, ow) = self.shape.output();
        let filters = (self.shape.outputs - o0).min(block);
        let n = (ow - x0).min(spill.len() / block);
        // one filter's outputs at a time: contiguous in `out`, strided in the spill (in cache)
        for q in 0..filters {
            let dst = &mut out[((o0 + q) * oh + y) * ow + x0..][..n];
            for (i, d) in dst.iter_mut().enumerate() {
                *d = self.put(spill[i * block + q]);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::DirectConv;
    use std::arch::x86_64::*;

    macro_rules! kernels {
        ($rows:ident, $filters:ident, $feature:literal, $lanes:literal, $vec:ty, $zero:ident, $set1:ident, $load:ident, $store:ident, $fmadd:ident) => {
            /// [`super::Tile::Rows`] with `V` vectors by `B` filters.
            ///
            /// # Safety
            /// The CPU must have the feature; `input` is `prepare`'s buffer
            /// and `out` the output's length (`DirectConv::run` checks).
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn $rows<const V: usize, const B: usize>(conv: &DirectConv, input: &[f32], out: &mut [f32]) {
                let (oh, ow) = conv.shape.output();
                let (sh, _) = conv.shape.stride;
                let taps = conv.taps.len();
                let span = V * $lanes;
                let mut spill = vec![0.0f32; B * span];
                for y in 0..oh {
                    for (block, weights) in conv.packed.chunks_exact(taps * B).enumerate() {
                        let o0 = block * B;
                        for x0 in (0..ow).step_by(span) {
                            let mut acc: [[$vec; V]; B] = [[$zero(); V]; B];
                            for (q, row) in acc.iter_mut().enumerate() {
                                row.iter_mut().for_each(|a| *a = $set1(conv.bias[o0 + q]));
                            }
                            let base = input.as_ptr().add(sh * y * conv.row_len + x0);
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
                            conv.store_rows(&spill, span, o0, y, x0, out);
                        }
                    }
                }
            }

            /// [`super::Tile::Filters`] with `X` columns by `C` vectors of filters.
            ///
            /// # Safety
            /// As for the rows kernel.
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn $filters<const X: usize, const C: usize>(conv: &DirectConv, input: &[f32], out: &mut [f32]) {
                let (oh, ow) = conv.shape.output();
                let (sh, sw) = conv.shape.stride;
                let taps = conv.taps.len();
                let block = C * $lanes;
                let mut spill = vec![0.0f32; X * block];
                for y in 0..oh {
                    for (group, weights) in conv.packed.chunks_exact(taps * block).enumerate() {
                        let o0 = group * block;
                        let mut bias: [$vec; C] = [$zero(); C];
                        for (c, b) in bias.iter_mut().enumerate() {
                            *b = $load(conv.bias.as_ptr().add(o0 + c * $lanes));
                        }
                        for x0 in (0..ow).step_by(X) {
                            let mut acc: [[$vec; C]; X] = [bias; X];
                            let base = input.as_ptr().add(sh * y * conv.row_len + sw * x0);
                            for (tap, &offset) in conv.taps.iter().enumerate() {
                                // in bounds: offset + sw * (x0 + X - 1) < a row's end
                                let src = base.add(offset);
                                let wt = weights.as_ptr().add(tap * block);
                                let mut ws: [$vec; C] = [$zero(); C];
                                for (c, wv) in ws.iter_mut().enumerate() {
                                    *wv = $load(wt.add(c * $lanes));
                                }
                                for (i, column) in acc.iter_mut().enumerate() {
                                    let xv = $set1(*src.add(sw * i));
                                    for (a, wv) in column.iter_mut().zip(ws.iter()) {
                                        *a = $fmadd(*wv, xv, *a);
                                    }
                                }
                            }
                            for (i, column) in acc.iter().enumerate() {
                                for (c, a) in column.iter().enumerate() {
                                    $store(spill.as_mut_ptr().add(i * block + c * $lanes), *a);
                                }
                            }
                            conv.store_filters(&spill, block, o0, y, x0, out);
                        }
                    }
                }
            }
        };
    }

    kernels!(
        rows_avx512,
        filters_avx512,
        "avx512f",
        16,
        __m512,
        _mm512_setzero_ps,
        _mm512_set1_ps,
        _mm512_loadu_ps,
        _mm512_storeu_ps,
        _mm512_fmadd_ps
    );
    kernels!(
        rows_avx2,
        filters_avx2,
        "avx2,fma",
        8,
        __m256,
        _mm256_setzero_ps,
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_fmadd_ps
    );
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The textbook convolution, pre-activation, accumulated in f64.
    pub(crate) fn reference(s: &ConvShape, w: &[f32], b: &[f32], x: &[f32]) -> Vec<f32> {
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
        // of 3, rectangular kernels, filters not a multiple of the block; wide
        // rows take the row tiles, narrow ones the filter tiles
        let shapes = [
            ConvShape { outputs: 20, channels: 3, kernel: (5, 5), stride: (2, 2), input: (90, 160) },
            ConvShape { outputs: 24, channels: 20, kernel: (5, 5), stride: (2, 2), input: (43, 78) },
            ConvShape { outputs: 20, channels: 3, kernel: (5, 5), stride: (2, 2), input: (61, 330) },
            ConvShape { outputs: 7, channels: 2, kernel: (3, 3), stride: (1, 1), input: (9, 21) },
            ConvShape { outputs: 9, channels: 4, kernel: (2, 5), stride: (3, 3), input: (11, 40) },
            ConvShape { outputs: 3, channels: 1, kernel: (1, 1), stride: (1, 1), input: (1, 1) },
            ConvShape { outputs: 28, channels: 24, kernel: (5, 5), stride: (2, 2), input: (20, 37) },
            ConvShape { outputs: 32, channels: 30, kernel: (3, 3), stride: (1, 1), input: (6, 15) },
            ConvShape { outputs: 40, channels: 5, kernel: (3, 2), stride: (2, 3), input: (9, 50) },
        ];
        let mut layouts = std::collections::HashSet::new();
        for (k, s) in shapes.iter().enumerate() {
            let (kh, kw) = s.kernel;
            let w = values(s.outputs * s.channels * kh * kw, k as u32);
            let b = values(s.outputs, 100 + k as u32);
            let x = values(s.channels * s.input.0 * s.input.1, 200 + k as u32);
            let want = reference(s, &w, &b, &x);
            for &isa in &isas {
                let conv = DirectConv::new(*s, &w, &b, isa).unwrap();
                layouts.insert((isa, std::mem::discriminant(&conv.tile())));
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
        assert_eq!(layouts.len(), 2 * isas.len(), "both tile layouts ran on each instruction set: {layouts:?}");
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
