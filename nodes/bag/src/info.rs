//! What a finished bag holds, like `ros2 bag info`: its topics with their
//! types and message counts, the number of messages, and the time span.

use crate::BagError;
use std::path::Path;

/// One topic of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Its name.
    pub topic: String,
    /// Its ROS 2 type name.
    pub type_name: String,
    /// Message encoding (`cdr`).
    pub encoding: String,
    /// Messages on it.
    pub count: u64,
}

/// A bag's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct BagInfo {
    /// The MCAP profile (`ros2`).
    pub profile: String,
    /// Messages in all.
    pub messages: u64,
    /// First log time, ns.
    pub start_ns: u64,
    /// Last log time, ns.
    pub end_ns: u64,
    /// Chunks in the file.
    pub chunks: u32,
    /// Every topic, by name.
    pub topics: Vec<TopicInfo>,
}

impl BagInfo {
    /// Reads the summary of the bag at `path`.
    pub fn read(path: &Path) -> Result<BagInfo, BagError> {
        let bytes = std::fs::read(path).map_err(|e| BagError::File { path: path.display().to_string(), reason: e.to_string() })?;
        BagInfo::from_bytes(&bytes).map_err(|e| match e {
            BagError::File { reason, .. } => BagError::File { path: path.display().to_string(), reason },
            other => BagError::File { path: path.display().to_string(), reason: other.to_string() },
        })
    }

    /// The summary of a bag in memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<BagInfo, BagError> {
        use crate::reader::MCAP_MAGIC as MAGIC;
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(BagError::File { path: String::new(), reason: "not an MCAP file (no MCAP magic at the start)".into() });
        }
        let unfinished = || BagError::File {
            path: String::new(),
            reason:
                "the bag was not finished (no summary or end magic: a killed recorder?); `oil bag recover` rewrites its finished chunks"
                    .into(),
        };
        if bytes.len() < 2 * MAGIC.len() || !bytes.ends_with(MAGIC) {
            return Err(unfinished());
        }
        let summary = mcap::Summary::read(bytes)?.ok_or_else(unfinished)?;
        let stats = summary.stats.clone().unwrap_or_default();
        let profile = header_profile(bytes).unwrap_or_default();
        let mut topics: Vec<TopicInfo> = summary
            .channels
            .iter()
            .map(|(id, c)| TopicInfo {
                topic: c.topic.clone(),
                type_name: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                encoding: c.message_encoding.clone(),
                count: stats.channel_message_counts.get(id).copied().unwrap_or(0),
            })
            .collect();
        topics.sort_by(|a, b| a.topic.cmp(&b.topic));
        Ok(BagInfo {
            profile,
            messages: stats.message_count,
            start_ns: stats.message_start_time,
            end_ns: stats.message_end_time,
            chunks: stats.chunk_count,
            topics,
        })
    }

    /// Seconds between the first and the last message.
    pub fn duration_s(&self) -> f64 {
        self.end_ns.saturating_sub(self.start_ns) as f64 * 1e-9
    }
}

/// The profile from the Header record right after the magic: the first
/// record only. (Reading on past an error looped for ever on a damaged
/// header, since the reader repeats its error: found by oil-fuzz, regression
/// test `a_bag_with_a_damaged_header_record_is_read_not_hung_on`.)
fn header_profile(bytes: &[u8]) -> Option<String> {
    match mcap::read::LinearReader::new(bytes).ok()?.next()? {
        Ok(mcap::records::Record::Header(h)) => Some(h.profile),
        _ => None,
    }
}
