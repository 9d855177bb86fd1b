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
//!   vectors of output positions. The input is split by column and by row
//!   into its stride's phases, so the inputs of consecutive outputs lie next
//!   to each other: one load of a row's inputs serves every filter of the
//!   tile, one broadcast weight every vector. A tile covers part of one
//!   output row, or, where that fills more lanes, runs on across the ends of
//!   rows (the rows laid end to end, each padded by the kernel's reach: an
//!   output row of 78 takes 80 lanes, not 96).
//! * [`Tile::Filters`], for narrow rows: a few outputs of one row by a few
//!   vectors of filters. One broadcast input serves every filter vector, one
//!   load of the tap's weights every output.
//!
//! Sums run in the order bias, then taps by channel, kernel row and
//! column, each a fused multiply-add; a fused ReLU clips them in the
//! registers.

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
    /// vectors, leave registers for a row's inputs and a weight; AVX2's 3 by
    /// 4 takes all 16, and its tap loop is laid out by hand,
    /// `x86::taps_avx2_3x4`).
    fn row_blocks(self) -> &'static [usize] {
        match self {
            Isa::Avx512 => &[8, 8, 6, 5, 5],
            Isa::Avx2 => &[6, 6, 4],
        }
    }

    /// [`Tile::Filters`]: vectors of filters, and the outputs of a row a tile
    /// holds at most and at least. At most 10: with 11 or 12 the compiler
    /// kept more values live than there are registers and spilled
    /// accumulators to the stack inside the tap loop (seen in the
    /// disassembly, on both instruction sets).
    fn filter_tile(self) -> (usize, usize, usize) {
        match self {
            Isa::Avx512 => (2, 10, 6),
            Isa::Avx2 => (1, 10, 6),
        }
    }

    /// The tile for `shape`, with the share of its lanes that hold outputs.
    /// Each candidate is scored by that share times the share of its
    /// per-tap instructions that are multiply-adds (a rows tile of V vectors
    /// by B filters loads V vectors and broadcasts B weights for V x B of
    /// them; a filters tile of X columns by C vectors broadcasts X inputs and
    /// loads C weight vectors for X x C): a tile of few accumulators spends
    /// its time on loads. A tie goes to [`Tile::Rows`], and within a layout
    /// to the larger tile.
    fn tile(self, shape: &ConvShape) -> (Tile, f32) {
        let (outputs, (_, row)) = (shape.outputs, shape.output());
        let lanes = self.lanes();
        let fill = |used: usize, step: usize| used as f32 / (used.div_ceil(step) * step) as f32;
        let work = |fmas: usize, moves: usize| fmas as f32 / (fmas + moves) as f32;
        let blocks = self.row_blocks();
        let rows = (1..=blocks.len()).rev().map(|v| {
            let b = blocks[v - 1];
            let used = RowLayout::new(shape, v * lanes).lane_use * fill(outputs, b);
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

/// Where the tiles of a [`Tile::Rows`] layout lie: output position `(y, x)`
/// is lane `y * row_len + x` of the output plane, and a tile of `span`
/// lanes starts at each of `starts`. Per row, each row's tiles start at its
/// first output and `row_len` is a whole number of tiles plus the kernel's
/// reach; across rows, the tiles run on from one row into the next and
/// `row_len` is the row plus the kernel's reach. Whichever leaves fewer
/// lanes empty.
#[derive(Debug, Clone, PartialEq)]
struct RowLayout {
    across_rows: bool,
    row_len: usize,
    starts: Vec<usize>,
    /// Output positions over the lanes the tiles cover.
    lane_use: f32,
}

impl RowLayout {
    fn new(shape: &ConvShape, span: usize) -> RowLayout {
        let (oh, ow) = shape.output();
        let reach = (shape.kernel.1 - 1) / shape.stride.1;
        let row_tiles = ow.div_ceil(span);
        let per_row_use = ow as f32 / (row_tiles * span) as f32;
        let across_tiles = ((oh - 1) * (ow + reach) + ow).div_ceil(span);
        let across_use = (oh * ow) as f32 / (across_tiles * span) as f32;
        if across_use > per_row_use {
            RowLayout {
                across_rows: true,
                row_len: ow + reach,
                starts: (0..across_tiles).map(|t| t * span).collect(),
                lane_use: across_use,
            }
        } else {
            let row_len = row_tiles * span + reach;
            let starts = (0..oh).flat_map(|y| (0..row_tiles).map(move |t| y * row_len + t * span)).collect();
            RowLayout { across_rows: false, row_len, starts, lane_use: per_row_use }
        }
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
    /// [`Tile::Rows`]: the first lane of each tile in a phase plane, and
    /// whether tiles run on across the ends of rows; the length of one
    /// phase plane of the prepared input.
    starts: Vec<usize>,
    across_rows: bool,
    plane_len: usize,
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
        let (oh, ow) = shape.output();
        let lanes = isa.lanes();
        let (tile, lane_use) = isa.tile(&shape);
        let (block, row_len, starts, across_rows, plane_len) = match tile {
            // each input plane as its stride's column and row phases: phase
            // plane (px, py) holds inputs (y * sh + py, x * sw + px) at y * row_len + x
            Tile::Rows { vectors, filters } => {
                let span = vectors * lanes;
                let RowLayout { across_rows, row_len, starts, .. } = RowLayout::new(&shape, span);
                let reach = ((kh - 1) / sh) * row_len + (kw - 1) / sw;
                let last = starts.last().copied().unwrap_or(0);
                let plane_len = (last + span + reach).max((oh + (kh - 1) / sh) * row_len);
                (filters, row_len, starts, across_rows, plane_len)
            }
            // each input row as it is, with room for the last tile's outputs past the row's end
            Tile::Filters { columns, vectors } => {
                let row_len = sw * (ow.div_ceil(columns) * columns - 1) + kw;
                (vectors * lanes, row_len, Vec::new(), false, h * row_len)
            }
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
                        Tile::Rows { .. } => ((c * sw + kx % sw) * sh + ky % sh) * plane_len + (ky / sh) * row_len + kx / sw,
                        Tile::Filters { .. } => (c * h + ky) * row_len + kx,
                    });
                }
            }
        }
        Ok(DirectConv { shape, isa, tile, lane_use, packed, bias: padded_bias, taps, row_len, starts, across_rows, plane_len, relu: false })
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

    /// Whether its [`Tile::Rows`] tiles run on across the ends of output rows.
    pub fn across_rows(&self) -> bool {
        self.across_rows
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
                (Isa::Avx512, Tile::Filters { columns: 10, vectors: 2 }) => filters_avx512::<10, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 9, vectors: 2 }) => filters_avx512::<9, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 8, vectors: 2 }) => filters_avx512::<8, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 7, vectors: 2 }) => filters_avx512::<7, 2>(self, p, out),
                (Isa::Avx512, Tile::Filters { columns: 6, vectors: 2 }) => filters_avx512::<6, 2>(self, p, out),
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

    /// The input as the tiles read it, zero-padded: [`Tile::Rows`] as its
    /// stride's column and row phases, [channel][column phase][row
    /// phase][plane_len], row y of a phase plane at y * row_len;
    /// [`Tile::Filters`] the rows as they are, [channel][row][row_len].
    fn prepare(&self, x: &[f32]) -> Vec<f32> {
        let ConvShape { channels, kernel: (kh, _), stride: (sh, sw), input: (h, w), .. } = self.shape;
        let l = self.row_len;
        if matches!(self.tile, Tile::Filters { .. }) {
            let mut prepared = vec![0.0; channels * h * l];
            // a row may be longer than what its outputs read (stride past the last)
            let n = l.min(w);
            for (dst, src) in prepared.chunks_exact_mut(l).zip(x.chunks_exact(w)) {
                dst[..n].copy_from_slice(&src[..n]);
            }
            return prepared;
        }
        let (oh, _) = self.shape.output();
        // the rows any output reads: past them a phase plane only pads the last tile
        let rows = oh + (kh - 1) / sh;
        let mut prepared = vec![0.0; channels * sw * sh * self.plane_len];
        for c in 0..channels {
            for px in 0..sw {
                for py in 0..sh {
                    let plane = &mut prepared[((c * sw + px) * sh + py) * self.plane_len..][..self.plane_len];
                    for (r, y) in (py..h).step_by(sh).take(rows).enumerate() {
                        let src = &x[(c * h + y) * w..][..w];
                        for (d, s) in plane[r * l..][..l].iter_mut().zip(src.iter().skip(px).step_by(sw)) {
                            *d = *s;
                        }
                    }
                }
            }
        }
        prepared
    }

    /// Writes a [`Tile::Rows`] tile (`spill`: `span` lanes from `start` per
    /// filter from `o0`) into `out`, dropping the lanes that are not outputs.
    fn store_rows(&self, spill: &[f32], span: usize, o0: usize, start: usize, out: &mut [f32]) {
        let (oh, ow) = self.shape.output();
        let l = self.row_len;
        let filters = self.shape.outputs.saturating_sub(o0).min(spill.len() / span);
        let (mut lane, end) = (start, start + span);
        while lane < end {
            let (y, x) = (lane / l, lane % l);
            if y >= oh {
                break;
            }
            let n = (l - x).min(end - lane);
            if x < ow {
                let m = (ow - x).min(n);
                for q in 0..filters {
                    out[((o0 + q) * oh + y) * ow + x..][..m].copy_from_slice(&spill[q * span + lane - start..][..m]);
                }
            }
            lane += n;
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
                *d = spill[i * block + q];
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::DirectConv;
    use std::arch::x86_64::*;

    macro_rules! kernels {
        ($rows:ident, $filters:ident, $feature:literal, $lanes:literal, $vec:ty, $zero:ident, $set1:ident, $load:ident, $store:ident, $fmadd:ident, $max:ident) => {
            /// [`super::Tile::Rows`] with `V` vectors by `B` filters.
            ///
            /// # Safety
            /// The CPU must have the feature; `input` is `prepare`'s buffer
            /// and `out` the output's length (`DirectConv::run` checks).
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn $rows<const V: usize, const B: usize>(conv: &DirectConv, input: &[f32], out: &mut [f32]) {
                let taps = conv.taps.len();
                let span = V * $lanes;
                let mut spill = vec![0.0f32; B * span];
                for &start in &conv.starts {
                    // in bounds: start + span + a tap's offset within its plane <= plane_len
                    let base = input.as_ptr().add(start);
                    for (block, weights) in conv.packed.chunks_exact(taps * B).enumerate() {
                        let o0 = block * B;
                        let mut acc: [[$vec; V]; B] = [[$zero(); V]; B];
                        for (q, row) in acc.iter_mut().enumerate() {
                            row.iter_mut().for_each(|a| *a = $set1(conv.bias[o0 + q]));
                        }
                        if $lanes == 8 && V == 3 && B == 4 {
                            // same sums, the registers allocated by hand
                            taps_avx2_3x4(base, &conv.taps, weights.as_ptr(), acc.as_mut_ptr().cast());
                        } else {
                            for (tap, &offset) in conv.taps.iter().enumerate() {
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
                        }
                        for (q, row) in acc.iter().enumerate() {
                            for (v, a) in row.iter().enumerate() {
                                // max(NaN, 0) is 0, as f32::max
                                let a = if conv.relu { $max(*a, $zero()) } else { *a };
                                $store(spill.as_mut_ptr().add(q * span + v * $lanes), a);
                            }
                        }
                        conv.store_rows(&spill, span, o0, start, out);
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
                                    let a = if conv.relu { $max(*a, $zero()) } else { *a };
                                    $store(spill.as_mut_ptr().add(i * block + c * $lanes), a);
                                }
                            }
                            conv.store_filters(&spill, block, o0, y, x0, out);
                        }
                    }
                }
            }
        };
    }

    /// The taps of an AVX2 [`super::Tile::Rows`] tile of 3 vectors by 4
    /// filters: `acc` += each tap's 4 weights (from `weights`, 4 a tap) by
    /// its 3 vectors of inputs (from `base` + the tap's offset), one fused
    /// multiply-add each, in tap order — what the rows kernel's loop does,
    /// with the 16 registers laid out by hand: 12 accumulators, 3 input
    /// vectors, 1 broadcast weight. The compiler's own schedule of that loop
    /// kept a 17th value live and spilled an accumulator to the stack every
    /// tap (a store and a reload in its dependency chain: half the speed).
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; `taps` is not empty; every tap's 24 inputs
    /// and 4 weights are in bounds; `acc` points at 12 accumulators [filter][vector].
    #[target_feature(enable = "avx2,fma")]
    unsafe fn taps_avx2_3x4(base: *const f32, taps: &[usize], weights: *const f32, acc: *mut __m256) {
        let a: &mut [__m256; 12] = &mut *acc.cast();
        std::arch::asm!(
            "2:",
            "mov {off}, qword ptr [{taps}]",
            "vmovups ymm12, ymmword ptr [{base} + 4*{off}]",
            "vmovups ymm13, ymmword ptr [{base} + 4*{off} + 32]",
            "vmovups ymm14, ymmword ptr [{base} + 4*{off} + 64]",
            "vbroadcastss ymm15, dword ptr [{w}]",
            "vfmadd231ps ymm0, ymm15, ymm12",
            "vfmadd231ps ymm1, ymm15, ymm13",
            "vfmadd231ps ymm2, ymm15, ymm14",
            "vbroadcastss ymm15, dword ptr [{w} + 4]",
            "vfmadd231ps ymm3, ymm15, ymm12",
            "vfmadd231ps ymm4, ymm15, ymm13",
            "vfmadd231ps ymm5, ymm15, ymm14",
            "vbroadcastss ymm15, dword ptr [{w} + 8]",
            "vfmadd231ps ymm6, ymm15, ymm12",
            "vfmadd231ps ymm7, ymm15, ymm13",
            "vfmadd231ps ymm8, ymm15, ymm14",
            "vbroadcastss ymm15, dword ptr [{w} + 12]",
            "vfmadd231ps ymm9, ymm15, ymm12",
            "vfmadd231ps ymm10, ymm15, ymm13",
            "vfmadd231ps ymm11, ymm15, ymm14",
            "add {taps}, 8",
            "add {w}, 16",
            "dec {n}",
            "jnz 2b",
            taps = inout(reg) taps.as_ptr() => _,
            w = inout(reg) weights => _,
            n = inout(reg) taps.len() => _,
            off = out(reg) _,
            base = in(reg) base,
            inout("ymm0") a[0],
            inout("ymm1") a[1],
            inout("ymm2") a[2],
            inout("ymm3") a[3],
            inout("ymm4") a[4],
            inout("ymm5") a[5],
            inout("ymm6") a[6],
            inout("ymm7") a[7],
            inout("ymm8") a[8],
            inout("ymm9") a[9],
            inout("ymm10") a[10],
            inout("ymm11") a[11],
            out("ymm12") _,
            out("ymm13") _,
            out("ymm14") _,
            out("ymm15") _,
            options(nostack, readonly),
        );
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
        _mm512_fmadd_ps,
        _mm512_max_ps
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
        _mm256_fmadd_ps,
        _mm256_max_ps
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
            ConvShape { outputs: 30, channels: 28, kernel: (3, 3), stride: (1, 1), input: (8, 17) },
            ConvShape { outputs: 32, channels: 30, kernel: (3, 3), stride: (1, 1), input: (6, 15) },
            ConvShape { outputs: 40, channels: 5, kernel: (3, 2), stride: (2, 3), input: (9, 50) },
            // one output row of three: the filters tile
            ConvShape { outputs: 16, channels: 8, kernel: (3, 3), stride: (1, 1), input: (3, 5) },
            // rows of exactly three vectors: the rows tile, row by row
            ConvShape { outputs: 8, channels: 2, kernel: (3, 3), stride: (1, 1), input: (5, 26) },
            ConvShape { outputs: 12, channels: 3, kernel: (5, 5), stride: (2, 2), input: (13, 51) },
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
                layouts.insert((isa, std::mem::discriminant(&conv.tile()), conv.across_rows()));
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
        // rows tiles row by row and across rows, filters tiles
        assert_eq!(layouts.len(), 3 * isas.len(), "every tile layout ran on each instruction set: {layouts:?}");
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
