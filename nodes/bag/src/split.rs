//! A recording that may span several files: like `ros2 bag record
//! --max-bag-size / --max-bag-duration`, a new file `<stem>_<n>.mcap` is
//! started when the current one reaches a size or covers a duration; every
//! file is a complete bag with all channels.

use crate::writer::{BagOptions, BagWriter, ChannelSpec};
use crate::BagError;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// When to start a new file (none set: one file).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SplitPolicy {
    /// Start a new file past this many bytes.
    pub max_bytes: Option<u64>,
    /// Start a new file past this long, ns of log time.
    pub max_duration_ns: Option<u64>,
}

impl SplitPolicy {
    fn splits(&self) -> bool {
        self.max_bytes.is_some() || self.max_duration_ns.is_some()
    }
}

/// The smallest chunk a size limit makes.
const MIN_CHUNK: u64 = 16 << 10;

/// Messages between two looks at the current file's size.
const SIZE_CHECK_EVERY: u64 = 32;

/// A recording into one or more bag files.
pub struct SplitRecorder {
    base: PathBuf,
    opts: BagOptions,
    policy: SplitPolicy,
    specs: Vec<ChannelSpec>,
    ids: Vec<u16>,
    writer: Option<BagWriter<BufWriter<File>>>,
    files: Vec<PathBuf>,
    file_start_ns: Option<u64>,
    since_size_check: u64,
    messages: u64,
}

impl SplitRecorder {
    /// Starts recording at `path` (split: `<stem>_0.mcap` beside it).
    /// With a size limit, chunks are kept to an eighth of it, since a file
    /// only grows on disk when a chunk is closed.
    pub fn create(path: &Path, mut opts: BagOptions, policy: SplitPolicy) -> Result<SplitRecorder, BagError> {
        if let Some(max) = policy.max_bytes {
            opts.chunk_size = opts.chunk_size.min((max / 8).max(MIN_CHUNK));
        }
        let mut r = SplitRecorder {
            base: path.to_path_buf(),
            opts,
            policy,
            specs: Vec::new(),
            ids: Vec::new(),
            writer: None,
            files: Vec::new(),
            file_start_ns: None,
            since_size_check: 0,
            messages: 0,
        };
        r.open_next()?;
        Ok(r)
    }

    fn file_name(&self, n: usize) -> PathBuf {
        if !self.policy.splits() {
            return self.base.clone();
        }
        let stem = self.base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "bag".into());
        self.base.with_file_name(format!("{stem}_{n}.mcap"))
    }

    fn open_next(&mut self) -> Result<(), BagError> {
        if let Some(w) = self.writer.take() {
            w.finish()?;
        }
        let path = self.file_name(self.files.len());
        let mut w = BagWriter::create(&path, &self.opts)?;
        self.ids = self.specs.iter().map(|s| w.add_channel(s)).collect::<Result<_, _>>()?;
        self.writer = Some(w);
        self.files.push(path);
        self.file_start_ns = None;
        self.since_size_check = 0;
        Ok(())
    }

    fn writer(&mut self) -> &mut BagWriter<BufWriter<File>> {
        self.writer.as_mut().expect("a recorder always has an open file until finish")
    }

    /// Adds a channel to this and every later file; returns its index.
    pub fn add_channel(&mut self, spec: ChannelSpec) -> Result<usize, BagError> {
        let id = self.writer().add_channel(&spec)?;
        self.specs.push(spec);
        self.ids.push(id);
        Ok(self.specs.len() - 1)
    }

    /// Writes a CDR message on channel `index` (from [`Self::add_channel`]).
    pub fn write_cdr(&mut self, index: usize, data: &[u8], log_time: u64, publish_time: u64) -> Result<(), BagError> {
        let Some(&id) = self.ids.get(index) else {
            return Err(BagError::UnknownChannel(index as u16));
        };
        let start = *self.file_start_ns.get_or_insert(log_time);
        let too_long = self.policy.max_duration_ns.is_some_and(|d| log_time.saturating_sub(start) >= d);
        let too_big = match self.policy.max_bytes {
            Some(max) if self.since_size_check >= SIZE_CHECK_EVERY => {
                self.since_size_check = 0;
                let path = self.files.last().cloned().unwrap_or_default();
                std::fs::metadata(&path).map(|m| m.len() >= max).unwrap_or(false)
            }
            _ => false,
        };
        if too_long || too_big {
            self.open_next()?;
            self.file_start_ns = Some(log_time);
        }
        let id = if too_long || too_big { self.ids[index] } else { id };
        self.writer().write_cdr(id, data, log_time, publish_time)?;
        self.since_size_check += 1;
        self.messages += 1;
        Ok(())
    }

    /// Closes the open chunk if the flush period has passed.
    pub fn flush_if_due(&mut self) -> Result<(), BagError> {
        self.writer().flush_if_due()
    }

    /// Messages written so far, over all files.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Finishes the last file; returns every file written.
    pub fn finish(mut self) -> Result<Vec<PathBuf>, BagError> {
        if let Some(w) = self.writer.take() {
            w.finish()?;
        }
        Ok(self.files)
    }
}
