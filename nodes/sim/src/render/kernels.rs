//! Which kernels draw the camera's frames: the portable ones, or the AVX2
//! ones (`avx2`) where the CPU has them, found at run time.

/// Which instructions draw the frames. Both draw the same pixels (tested):
/// the AVX2 kernels carry out the portable code's operations, in its order,
/// eight pixels at a time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernels {
    /// Any CPU.
    Portable,
    /// x86-64 with AVX2.
    Avx2,
}

impl Kernels {
    /// The fastest this CPU runs.
    pub fn detect() -> Kernels {
        if Kernels::Avx2.available() {
            Kernels::Avx2
        } else {
            Kernels::Portable
        }
    }

    /// Whether this CPU runs them.
    pub fn available(self) -> bool {
        match self {
            Kernels::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernels::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Kernels::Avx2 => false,
        }
    }

    /// Whether a scene asking for these kernels runs the AVX2 ones here:
    /// asked for them, on a CPU that has them.
    pub(crate) fn avx2_here(self) -> bool {
        self == Kernels::Avx2 && Kernels::Avx2.available()
    }

    /// The name `oil bench sim` prints.
    pub fn name(self) -> &'static str {
        match self {
            Kernels::Portable => "portable",
            Kernels::Avx2 => "avx2",
        }
    }
}
