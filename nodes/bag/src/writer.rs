//! Writing a ROS 2 bag: schemas and channels from [`oil_msgs::Message`]
//! types (or from another bag's records), CDR payloads, a chunk flush on a
//! timer (so that a low-rate topic is not held in an open chunk, and a killed
//! recorder loses at most that much), and at the end the `rosbag2` metadata
//! record that `ros2 bag` writes (`serialized_metadata`, `ROS_DISTRO`).

use crate::metadata::{serialized_metadata, TopicCount};
use crate::qos::QosDescription;
use crate::BagError;
use oil_msgs::Message;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::time::{Duration, Instant};

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// zstd (rosbag2's default).
    Zstd,
    /// lz4: faster, larger.
    Lz4,
    /// Uncompressed chunks.
    None,
}

impl Compression {
    /// The name rosbag2 and MCAP use for it ("" for none).
    pub fn mcap_name(&self) -> &'static str {
        match self {
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "",
        }
    }
}

impl std::str::FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zstd" => Ok(Compression::Zstd),
            "lz4" => Ok(Compression::Lz4),
            "none" => Ok(Compression::None),
            other => Err(format!("unknown compression `{other}`: zstd, lz4 or none")),
        }
    }
}

/// How to write.
#[derive(Debug, Clone)]
pub struct BagOptions {
    /// How chunks are compressed.
    pub compression: Compression,
    /// A chunk is closed when it reaches this size ...
    pub chunk_size: u64,
    /// ... or when it has been open this long.
    pub flush_every: Duration,
}

impl Default for BagOptions {
    fn default() -> Self {
        BagOptions { compression: Compression::Zstd, chunk_size: 4 << 20, flush_every: Duration::from_secs(1) }
    }
}

/// A topic as a bag stores it: name, ROS 2 type, the type's full
/// `ros2msg` definition text and the QoS it was offered with (rosbag2 YAML).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// The topic's name.
    pub topic: String,
    /// Its ROS 2 type name.
    pub type_name: String,
    /// The message definition (ros2msg text, with its dependencies).
    pub definition: String,
    /// rosbag2's `offered_qos_profiles` YAML.
    pub offered_qos: String,
}

impl ChannelSpec {
    /// The spec of a topic carrying our message type `M`.
    pub fn of<M: Message>(topic: &str, qos: &QosDescription) -> ChannelSpec {
        ChannelSpec {
            topic: topic.to_string(),
            type_name: M::SCHEMA.name.to_string(),
            definition: M::SCHEMA.full_text(),
            offered_qos: qos.to_rosbag2_yaml(),
        }
    }
}

/// A bag being written.
pub struct BagWriter<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schemas: HashMap<String, u16>,
    channels: HashMap<u16, ChannelSpec>,
    counts: BTreeMap<u16, u64>,
    sequence: u32,
    messages: u64,
    time_span: Option<(u64, u64)>,
    compression: Compression,
    file_name: String,
    flush_every: Duration,
    last_flush: Instant,
}

impl BagWriter<BufWriter<File>> {
    /// Creates `path`.
    pub fn create(path: &Path, opts: &BagOptions) -> Result<Self, BagError> {
        let file = File::create(path).map_err(|e| BagError::File { path: path.display().to_string(), reason: e.to_string() })?;
        let mut w = BagWriter::new(BufWriter::new(file), opts)?;
        w.file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        Ok(w)
    }
}

impl<W: Write + Seek> BagWriter<W> {
    /// The file name the bag's embedded rosbag2 metadata gives for it (a bag
    /// written under a temporary name and renamed when done names the final one).
    pub fn with_file_name(mut self, name: &str) -> Self {
        self.file_name = name.to_string();
        self
    }

    /// A bag on `w`.
    pub fn new(w: W, opts: &BagOptions) -> Result<Self, BagError> {
        let compression = match opts.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library("oil-bag")
            .compression(compression)
            .chunk_size(Some(opts.chunk_size))
            .create(w)?;
        Ok(BagWriter {
            writer,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            counts: BTreeMap::new(),
            sequence: 0,
            messages: 0,
            time_span: None,
            compression: opts.compression,
            file_name: String::new(),
            flush_every: opts.flush_every,
            last_flush: Instant::now(),
        })
    }

    /// Adds a channel for messages of type `M` on `topic`, offered with `qos`.
    pub fn add_topic<M: Message>(&mut self, topic: &str, qos: &QosDescription) -> Result<u16, BagError> {
        self.add_channel(&ChannelSpec::of::<M>(topic, qos))
    }

    /// Adds a channel (its schema once per type).
    pub fn add_channel(&mut self, spec: &ChannelSpec) -> Result<u16, BagError> {
        let schema = match self.schemas.get(&spec.type_name) {
            Some(id) => *id,
            None => {
                let id = self.writer.add_schema(&spec.type_name, "ros2msg", spec.definition.as_bytes())?;
                self.schemas.insert(spec.type_name.clone(), id);
                id
            }
        };
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), spec.offered_qos.clone())]);
        let channel = self.writer.add_channel(schema, &spec.topic, "cdr", &metadata)?;
        self.channels.insert(channel, spec.clone());
        self.counts.insert(channel, 0);
        Ok(channel)
    }

    /// Writes `msg` on `channel`; times in nanoseconds (log = received, publish = sent).
    pub fn write<M: Message>(&mut self, channel: u16, msg: &M, log_time: u64, publish_time: u64) -> Result<(), BagError> {
        match self.channels.get(&channel) {
            Some(spec) if spec.type_name != M::SCHEMA.name => {
                return Err(BagError::WrongType { topic: spec.topic.clone(), expected: spec.type_name.clone(), got: M::SCHEMA.name.into() })
            }
            _ => {}
        }
        let data = oil_msgs::encode(msg)?;
        self.write_cdr(channel, &data, log_time, publish_time)
    }

    /// Writes an already encoded CDR message (with its encapsulation header).
    pub fn write_cdr(&mut self, channel: u16, data: &[u8], log_time: u64, publish_time: u64) -> Result<(), BagError> {
        let Some(count) = self.counts.get_mut(&channel) else {
            return Err(BagError::UnknownChannel(channel));
        };
        *count += 1;
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader { channel_id: channel, sequence: self.sequence, log_time, publish_time };
        self.writer.write_to_known_channel(&header, data)?;
        self.messages += 1;
        self.time_span = Some(match self.time_span {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        self.flush_if_due()
    }

    /// Closes the open chunk now.
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.writer.flush()?;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Closes the open chunk if it has been open longer than the flush period.
    pub fn flush_if_due(&mut self) -> Result<(), BagError> {
        if self.last_flush.elapsed() >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// First and last log time written, ns.
    pub fn time_span(&self) -> Option<(u64, u64)> {
        self.time_span
    }

    /// The channels added so far, by id.
    pub fn channels(&self) -> &HashMap<u16, ChannelSpec> {
        &self.channels
    }

    /// Writes a metadata record (key-value pairs under `name`, indexed in the summary).
    pub fn write_metadata(&mut self, name: &str, pairs: BTreeMap<String, String>) -> Result<(), BagError> {
        if name == "rosbag2" {
            return Err(BagError::File {
                path: self.file_name.clone(),
                reason: "the `rosbag2` metadata record is written by finish".into(),
            });
        }
        self.writer.write_metadata(&mcap::records::Metadata { name: name.into(), metadata: pairs })?;
        Ok(())
    }

    /// Writes the `rosbag2` metadata record, the summary and the footer;
    /// returns the number of messages.
    pub fn finish(mut self) -> Result<u64, BagError> {
        let topics: Vec<TopicCount> = self
            .counts
            .iter()
            .filter_map(|(id, n)| self.channels.get(id).map(|spec| TopicCount { spec: spec.clone(), count: *n }))
            .collect();
        let yaml = serialized_metadata(&topics, self.time_span, self.compression, &self.file_name);
        let metadata =
            BTreeMap::from([("serialized_metadata".to_string(), yaml), ("ROS_DISTRO".to_string(), crate::ROS_DISTRO.to_string())]);
        self.writer.write_metadata(&mcap::records::Metadata { name: "rosbag2".into(), metadata })?;
        self.writer.finish()?;
        Ok(self.messages)
    }
}
