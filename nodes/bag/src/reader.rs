//! Reading a ROS 2 bag message by message, in file order, with each
//! message's topic, type and CDR payload. Streams through the chunks without
//! the summary, so it also reads the finished chunks of a bag whose recorder
//! was killed — it then ends with an error saying where the file stops.

use crate::writer::ChannelSpec;
use crate::BagError;
use mcap::sans_io::{LinearReaderOptions, MessageReadEvent, MessageReader};
use oil_msgs::Message;
use std::path::Path;

/// The first bytes of every MCAP file.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// How much longer than the file a record inside a compressed chunk may
/// be: a record can be no longer than the file itself, except inside a
/// compressed chunk, where 64 MiB more is allowed.
const COMPRESSED_RECORD_ALLOWANCE: usize = 64 << 20;

/// The longest record a bag of `file_len` bytes is taken to hold: longer
/// lengths read from it are damage, refused before anything is allocated.
pub fn record_length_limit(file_len: usize) -> usize {
    file_len.saturating_add(COMPRESSED_RECORD_ALLOWANCE)
}

/// One message of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    /// The topic it was recorded on.
    pub topic: String,
    /// Its ROS 2 type name.
    pub type_name: String,
    /// Receive time, ns.
    pub log_time: u64,
    /// Send time, ns.
    pub publish_time: u64,
    /// CDR with its encapsulation header.
    pub data: Vec<u8>,
}

impl BagMessage {
    /// Decodes the payload as `M`, refusing a message of another type.
    pub fn decode<M: Message>(&self) -> Result<M, BagError> {
        if self.type_name != M::SCHEMA.name {
            return Err(BagError::WrongType { topic: self.topic.clone(), expected: M::SCHEMA.name.into(), got: self.type_name.clone() });
        }
        Ok(oil_msgs::decode(&self.data)?)
    }
}

/// A bag file read into memory.
pub struct BagReader {
    path: String,
    bytes: Vec<u8>,
}

impl BagReader {
    /// Opens `path`; a missing file or one that is not MCAP is a clear error.
    pub fn open(path: &Path) -> Result<BagReader, BagError> {
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| BagError::File { path: p.clone(), reason: e.to_string() })?;
        BagReader::from_bytes(p, bytes)
    }

    /// A bag held in memory (`name` is used in errors).
    pub fn from_bytes(name: String, bytes: Vec<u8>) -> Result<BagReader, BagError> {
        if bytes.len() < MCAP_MAGIC.len() || &bytes[..MCAP_MAGIC.len()] != MCAP_MAGIC {
            return Err(BagError::File { path: name, reason: "not an MCAP file (no MCAP magic at the start)".into() });
        }
        Ok(BagReader { path: name, bytes })
    }

    /// The file's name, as given.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The raw file.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Every message in file order, each with its channel's spec. A damaged
    /// or truncated file yields the messages before the damage, then one error.
    ///
    /// No length read from the file is taken at its word: a record may be
    /// at most [`record_length_limit`]'s bytes (the file's size, plus some room
    /// for records inside compressed chunks), so a damaged length is an error,
    /// not an allocation of petabytes (the mcap crate's `MessageStream` sets
    /// no limit; regression test `a_damaged_record_length_is_an_error_not_an_abort`).
    pub fn messages(&self) -> Box<dyn Iterator<Item = Result<(BagMessage, ChannelSpec), BagError>> + '_> {
        let path = self.path.clone();
        let options = LinearReaderOptions::default().with_record_length_limit(record_length_limit(self.bytes.len()));
        let mut reader = Some(MessageReader::new_with_options(options));
        let mut rest: &[u8] = &self.bytes;
        let mut at_end = false;
        Box::new(std::iter::from_fn(move || loop {
            // A panic inside the mcap crate on damaged data is that file's error, not the process's end.
            let event =
                match oil_core::guard::catch_panic("the MCAP reader on damaged data", || reader.as_mut().map(MessageReader::next_event)) {
                    Ok(event) => event?,
                    Err(reason) => {
                        reader = None;
                        return Some(Err(BagError::File { path: path.clone(), reason }));
                    }
                };
            match event {
                None => {
                    reader = None;
                    return None;
                }
                Some(Ok(MessageReadEvent::ReadRequest(need))) => {
                    let n = need.min(rest.len());
                    if n == 0 && std::mem::replace(&mut at_end, true) {
                        // The end was already signalled and more is asked for: no reading on for ever.
                        reader = None;
                        return Some(Err(damaged(&path, mcap::McapError::UnexpectedEof)));
                    }
                    let r = reader.as_mut()?;
                    r.insert(n).copy_from_slice(&rest[..n]);
                    r.notify_read(n);
                    rest = &rest[n..];
                }
                Some(Ok(MessageReadEvent::Message(m))) => {
                    let spec = spec_of(&m.channel);
                    let msg = BagMessage {
                        topic: m.channel.topic.clone(),
                        type_name: spec.type_name.clone(),
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        data: m.data.into_owned(),
                    };
                    return Some(Ok((msg, spec)));
                }
                Some(Err(e)) => {
                    reader = None;
                    return Some(Err(damaged(&path, e)));
                }
            }
        }))
    }

    /// The key-value pairs of the metadata record `name` of a finished bag.
    /// A damaged summary is this file's error: an index whose offset and
    /// length run past the file is refused before the mcap crate adds them
    /// (it overflowed there), and any panic of the crate is caught.
    pub fn metadata(&self, name: &str) -> Result<Option<std::collections::BTreeMap<String, String>>, BagError> {
        let file_error = |reason: String| BagError::File { path: self.path.clone(), reason };
        let summary = oil_core::guard::catch_panic("the MCAP summary on damaged data", || mcap::Summary::read(&self.bytes))
            .map_err(file_error)?
            .map_err(|e| damaged(&self.path, e))?;
        let Some(summary) = summary else { return Ok(None) };
        let Some(index) = summary.metadata_indexes.iter().find(|i| i.name == name) else { return Ok(None) };
        let end = index.offset.checked_add(index.length).filter(|end| *end <= self.bytes.len() as u64);
        if end.is_none() {
            return Err(file_error(format!(
                "the metadata index of `{name}` points past the file's end (offset {}, length {}, file {} bytes)",
                index.offset,
                index.length,
                self.bytes.len()
            )));
        }
        let record = oil_core::guard::catch_panic("the MCAP metadata record on damaged data", || mcap::read::metadata(&self.bytes, index))
            .map_err(file_error)?
            .map_err(|e| damaged(&self.path, e))?;
        Ok(Some(record.metadata))
    }

    /// Every message, failing on the first damage.
    pub fn read_all(&self) -> Result<Vec<BagMessage>, BagError> {
        self.messages().map(|r| r.map(|(m, _)| m)).collect()
    }
}

fn damaged(path: &str, e: mcap::McapError) -> BagError {
    let reason = match e {
        mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc => {
            "the file ends inside a record: the recorder did not finish it (killed?); `oil bag recover` rewrites its finished chunks"
                .to_string()
        }
        other => other.to_string(),
    };
    BagError::File { path: path.to_string(), reason }
}

/// A channel as our writer wants it back.
pub(crate) fn spec_of(c: &mcap::Channel<'_>) -> ChannelSpec {
    let (type_name, definition) = match &c.schema {
        Some(s) => (s.name.clone(), String::from_utf8_lossy(&s.data).into_owned()),
        None => (String::new(), String::new()),
    };
    ChannelSpec {
        topic: c.topic.clone(),
        type_name,
        definition,
        offered_qos: c.metadata.get("offered_qos_profiles").cloned().unwrap_or_default(),
    }
}
