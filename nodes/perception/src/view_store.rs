//! How a dataset reader holds its images in memory: as they came (rgb8,
//! read back for free) or each compressed on its own with zstd, so that any
//! one can be read back without the others. Rendered views compress about
//! six times (a 180x320 UAV view: 173 kB raw, 27.5 kB at level 1), which is
//! what lets an aggregated round of ~270,000 views at the paper's input
//! size (47 GB raw) be trained on a 24 GB machine; reading one back costs
//! a fraction of a millisecond beside the ~9 ms its share of a training
//! step takes (`oil bench perception`: 1.5% more per step at 180x320).
//! Either way a view reads back as the same bytes.

use crate::PerceptionError;
use std::borrow::Cow;
use std::collections::TryReserveError;

/// The zstd level views are compressed at: the fastest, and at 6.2x within
/// a tenth of what level 6 gives on rendered views at a third of its time.
pub const ZSTD_LEVEL: i32 = 1;

/// How the views are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewStorage {
    /// As they came: rgb8, one after another.
    #[default]
    Raw,
    /// Each view compressed on its own with zstd.
    Compressed,
}

impl ViewStorage {
    /// Its name: `raw` or `compressed`.
    pub fn as_str(self) -> &'static str {
        match self {
            ViewStorage::Raw => "raw",
            ViewStorage::Compressed => "compressed",
        }
    }
}

/// Views of one size, appended one at a time and read back by index.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewStore {
    storage: ViewStorage,
    view_len: usize,
    bytes: Vec<u8>,
    /// Compressed: where each view's bytes end in `bytes`.
    ends: Vec<usize>,
    n: usize,
}

impl ViewStore {
    /// An empty store of views of `view_len` bytes each.
    pub fn new(storage: ViewStorage, view_len: usize) -> ViewStore {
        ViewStore { storage, view_len, bytes: Vec::new(), ends: Vec::new(), n: 0 }
    }

    /// How it holds them.
    pub fn storage(&self) -> ViewStorage {
        self.storage
    }

    /// Takes the memory for `views` more views up front, where their size
    /// is known (raw); compressed, only their index.
    pub fn try_reserve(&mut self, views: usize) -> Result<(), TryReserveError> {
        match self.storage {
            ViewStorage::Raw => self.bytes.try_reserve_exact(views.saturating_mul(self.view_len)),
            ViewStorage::Compressed => self.ends.try_reserve_exact(views),
        }
    }

    /// Appends one view, which must be `view_len` bytes.
    pub fn push(&mut self, view: &[u8]) -> Result<(), PerceptionError> {
        if view.len() != self.view_len {
            return Err(PerceptionError::Image(format!("a view of {} bytes in a store of {}-byte views", view.len(), self.view_len)));
        }
        match self.storage {
            ViewStorage::Raw => self.bytes.extend_from_slice(view),
            ViewStorage::Compressed => {
                let packed = zstd::bulk::compress(view, ZSTD_LEVEL)
                    .map_err(|e| PerceptionError::Dataset(format!("compressing view {}: {e}", self.n)))?;
                self.bytes.extend_from_slice(&packed);
                self.ends.push(self.bytes.len());
            }
        }
        self.n += 1;
        Ok(())
    }

    /// Number of views.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True without views.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The bytes the views take (without the index of a compressed store).
    pub fn bytes_held(&self) -> usize {
        self.bytes.len()
    }

    /// View `i`: borrowed where held raw, decompressed otherwise.
    pub fn get(&self, i: usize) -> Result<Cow<'_, [u8]>, PerceptionError> {
        if i >= self.n {
            return Err(PerceptionError::Dataset(format!("view {i} of {}", self.n)));
        }
        match self.storage {
            ViewStorage::Raw => Ok(Cow::Borrowed(&self.bytes[i * self.view_len..(i + 1) * self.view_len])),
            ViewStorage::Compressed => {
                let start = if i == 0 { 0 } else { self.ends[i - 1] };
                let mut view = vec![0u8; self.view_len];
                let n = zstd::bulk::decompress_to_buffer(&self.bytes[start..self.ends[i]], &mut view)
                    .map_err(|e| PerceptionError::Dataset(format!("decompressing view {i}: {e}")))?;
                if n != self.view_len {
                    return Err(PerceptionError::Dataset(format!("view {i} decompressed to {n} bytes, not {}", self.view_len)));
                }
                Ok(Cow::Owned(view))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Views with some structure (flat runs, gradients) and some noise, like renders.
    fn views(n: usize, len: usize) -> Vec<Vec<u8>> {
        (0..n).map(|v| (0..len).map(|i| ((i / 7 + v * 13) % 251) as u8 ^ (((i * 2_654_435_761) >> 29) as u8 & 3)).collect()).collect()
    }

    #[test]
    fn both_storages_give_back_the_same_bytes() {
        let vs = views(9, 3 * 61 * 61);
        let mut raw = ViewStore::new(ViewStorage::Raw, vs[0].len());
        let mut packed = ViewStore::new(ViewStorage::Compressed, vs[0].len());
        raw.try_reserve(vs.len()).unwrap();
        packed.try_reserve(vs.len()).unwrap();
        for v in &vs {
            raw.push(v).unwrap();
            packed.push(v).unwrap();
        }
        assert_eq!((raw.len(), packed.len(), packed.storage()), (9, 9, ViewStorage::Compressed));
        for (i, v) in vs.iter().enumerate() {
            assert!(matches!(raw.get(i).unwrap(), Cow::Borrowed(_)));
            assert_eq!(raw.get(i).unwrap(), &v[..]);
            assert_eq!(packed.get(i).unwrap(), &v[..]);
        }
        assert!(packed.bytes_held() < raw.bytes_held() / 2, "{} of {}", packed.bytes_held(), raw.bytes_held());
        assert!(raw.get(9).is_err() && packed.get(9).is_err());
    }

    #[test]
    fn a_view_of_another_size_is_refused_and_not_stored() {
        for storage in [ViewStorage::Raw, ViewStorage::Compressed] {
            let mut s = ViewStore::new(storage, 12);
            s.push(&[1; 12]).unwrap();
            let err = s.push(&[1; 11]).unwrap_err().to_string();
            assert!(err.contains("11 bytes") && err.contains("12-byte views"), "{err}");
            assert_eq!((s.len(), s.get(0).unwrap().into_owned()), (1, vec![1; 12]));
        }
    }

    #[test]
    fn damaged_compressed_bytes_are_an_error_not_a_panic() {
        let mut s = ViewStore::new(ViewStorage::Compressed, 100);
        s.push(&[7; 100]).unwrap();
        s.push(&[9; 100]).unwrap();
        let mut damaged = s.clone();
        let first_end = damaged.ends[0];
        damaged.bytes[..first_end].fill(0xff);
        assert!(damaged.get(0).unwrap_err().to_string().contains("decompressing view 0"));
        assert_eq!(damaged.get(1).unwrap(), &[9; 100][..], "the other views are untouched");
    }
}
