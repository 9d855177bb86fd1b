//! Matrix products for training, on the `gemm` crate (runtime-dispatched
//! AVX-512 / AVX2+FMA / portable kernels, packing both operands, so a
//! transposed operand costs nothing). [`Mat`] is a checked view — rows,
//! columns and the strides of a row-major or column-major array — so the
//! one `unsafe` call into `gemm` only ever sees ranges that fit the slices.

/// How a matrix lies in its slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Element (i, j) at `i * ld + j`.
    Rows,
    /// Element (i, j) at `j * ld + i` (the transpose of a row-major array).
    Cols,
}

/// A read-only matrix view.
#[derive(Debug, Clone, Copy)]
pub struct Mat<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    order: Order,
    ld: usize,
}

/// The number of values a `rows` x `cols` matrix in `order` with leading
/// dimension `ld` reaches; `None` if `ld` is too small for it.
fn extent(rows: usize, cols: usize, order: Order, ld: usize) -> Option<usize> {
    let (outer, inner) = match order {
        Order::Rows => (rows, cols),
        Order::Cols => (cols, rows),
    };
    if outer == 0 || inner == 0 {
        return Some(0);
    }
    (ld >= inner).then(|| (outer - 1) * ld + inner)
}

impl<'a> Mat<'a> {
    /// A `rows` x `cols` matrix in `data`, laid out as `order` says with
    /// leading dimension `ld`. Panics if it does not fit (a bug of ours:
    /// every caller builds its views from the layer's own shapes).
    pub fn new(data: &'a [f32], rows: usize, cols: usize, order: Order, ld: usize) -> Mat<'a> {
        let need = extent(rows, cols, order, ld).expect("leading dimension too small");
        assert!(need <= data.len(), "a {rows}x{cols} view needs {need} values, the slice has {}", data.len());
        Mat { data, rows, cols, order, ld }
    }

    /// A dense row-major `rows` x `cols` matrix.
    pub fn rows(data: &'a [f32], rows: usize, cols: usize) -> Mat<'a> {
        Mat::new(data, rows, cols, Order::Rows, cols)
    }

    /// The transpose of a dense row-major `cols` x `rows` matrix, as a
    /// `rows` x `cols` matrix.
    pub fn transposed(data: &'a [f32], rows: usize, cols: usize) -> Mat<'a> {
        Mat::new(data, rows, cols, Order::Cols, rows)
    }

    fn strides(&self) -> (isize, isize) {
        match self.order {
            Order::Rows => (self.ld as isize, 1),
            Order::Cols => (1, self.ld as isize),
        }
    }
}

/// Threads for one product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Threads {
    /// The calling thread only (the caller already runs in parallel).
    One,
    /// rayon's pool, as many threads as it has.
    All,
}

/// `dst = a b` (or `dst += a b` with `accumulate`), `dst` a dense
/// row-major `a.rows` x `b.cols` matrix.
pub fn matmul(dst: &mut [f32], a: Mat<'_>, b: Mat<'_>, accumulate: bool, threads: Threads) {
    assert_eq!(a.cols, b.rows, "inner dimensions {}x{} times {}x{}", a.rows, a.cols, b.rows, b.cols);
    let (m, n, k) = (a.rows, b.cols, a.cols);
    assert!(dst.len() >= m * n, "a {m}x{n} product into {} values", dst.len());
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            dst[..m * n].fill(0.0);
        }
        return;
    }
    let (a_rs, a_cs) = a.strides();
    let (b_rs, b_cs) = b.strides();
    let parallelism = match threads {
        Threads::One => gemm::Parallelism::None,
        Threads::All => gemm::Parallelism::Rayon(0),
    };
    // SAFETY: the three views were checked against their slices (Mat::new
    // and the assert above), gemm reads a and b and writes dst only inside
    // those ranges, and dst is a unique borrow that neither a nor b alias.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.data.as_ptr(),
            a_cs,
            a_rs,
            b.data.as_ptr(),
            b_cs,
            b_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(a: &[f32], b: &[f32], m: usize, n: usize, k: usize) -> Vec<f32> {
        (0..m * n).map(|ij| (0..k).map(|p| a[(ij / n) * k + p] * b[p * n + ij % n]).sum()).collect()
    }

    #[test]
    fn products_of_every_layout_equal_the_textbook_sum() {
        for (m, n, k) in [(1, 1, 1), (3, 5, 7), (17, 9, 33), (24, 500, 64), (2, 3, 0)] {
            let a: Vec<f32> = (0..m * k).map(|i| ((i * 37 % 19) as f32 - 9.0) / 7.0).collect();
            let b: Vec<f32> = (0..k * n).map(|i| ((i * 11 % 23) as f32 - 11.0) / 5.0).collect();
            let want = reference(&a, &b, m, n, k);
            let at: Vec<f32> = (0..k * m).map(|i| a[(i % m) * k + i / m]).collect(); // [k, m]
            let bt: Vec<f32> = (0..n * k).map(|i| b[(i % k) * n + i / k]).collect(); // [n, k]
            for threads in [Threads::One, Threads::All] {
                for (x, y) in [
                    (Mat::rows(&a, m, k), Mat::rows(&b, k, n)),
                    (Mat::transposed(&at, m, k), Mat::rows(&b, k, n)),
                    (Mat::rows(&a, m, k), Mat::transposed(&bt, k, n)),
                    (Mat::transposed(&at, m, k), Mat::transposed(&bt, k, n)),
                ] {
                    let mut got = vec![f32::NAN; m * n];
                    matmul(&mut got, x, y, false, threads);
                    for (g, w) in got.iter().zip(&want) {
                        assert!((g - w).abs() <= 1e-4 * (1.0 + w.abs()), "{m}x{n}x{k}: {g} vs {w}");
                    }
                    matmul(&mut got, x, y, true, threads);
                    for (g, w) in got.iter().zip(&want) {
                        assert!((g - 2.0 * w).abs() <= 2e-4 * (1.0 + w.abs()), "accumulated {m}x{n}x{k}: {g} vs {}", 2.0 * w);
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "needs")]
    fn a_view_larger_than_its_slice_is_refused() {
        let v = [0.0f32; 5];
        let _ = Mat::rows(&v, 2, 3);
    }
}
