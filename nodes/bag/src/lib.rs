//! ROS 2 bags in MCAP, as rosbag2 writes them: profile `ros2`, one
//! `ros2msg` schema per type holding the full definition text, `cdr`
//! messages, `offered_qos_profiles` channel metadata with rosbag2's integer
//! enums, chunked and indexed, zstd / lz4 / no compression, a `rosbag2`
//! metadata record ([`writer`], [`metadata`]); recordings split over files
//! ([`split`]); reading back in file order ([`reader`]); rescuing a killed
//! recorder's file ([`recover`]); a finished bag's summary ([`info`]); the
//! timing of a replay ([`playback`]). No DDS here: the `oil bag` commands
//! put these types on the graph.
//!
//! # Example
//!
//! ```
//! use oil_bag::{BagOptions, BagReader, BagWriter, QosDescription};
//! use oil_msgs::rosgraph_msgs::Clock;
//! use oil_msgs::builtin_interfaces::Time;
//! use oil_msgs::topics::{QosClass, CLOCK};
//!
//! let path = std::env::temp_dir().join(format!("oil_bag_doc_{}.mcap", std::process::id()));
//! let mut bag = BagWriter::create(&path, &BagOptions::default()).unwrap();
//! let ch = bag.add_topic::<Clock>(CLOCK.name, &QosDescription::of(QosClass::Clock)).unwrap();
//! bag.write(ch, &Clock { clock: Time::from_secs_f64(1.5) }, 1, 1).unwrap();
//! bag.finish().unwrap();
//! let read = BagReader::open(&path).unwrap().read_all().unwrap();
//! assert_eq!(read[0].decode::<Clock>().unwrap().clock.as_secs_f64(), 1.5);
//! std::fs::remove_file(path).unwrap();
//! ```
#![warn(missing_docs)]

pub mod info;
pub mod metadata;
pub mod playback;
pub mod qos;
pub mod reader;
pub mod recover;
pub mod split;
pub mod writer;

pub use info::{BagInfo, TopicInfo};
pub use playback::Playback;
pub use qos::QosDescription;
pub use reader::{BagMessage, BagReader};
pub use recover::{recover, RecoverReport};
pub use split::{SplitPolicy, SplitRecorder};
pub use writer::{BagOptions, BagWriter, ChannelSpec, Compression};

/// The distribution named in the bags we write.
pub const ROS_DISTRO: &str = "jazzy";

/// What can go wrong with a bag.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A file that cannot be opened, read or written, or is not a bag.
    #[error("{path}: {reason}")]
    File {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The MCAP library refused (a damaged record, a full disk).
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message that does not decode or encode.
    #[error("message: {0}")]
    Message(#[from] oil_msgs::MsgError),
    /// A channel id this writer never added.
    #[error("unknown channel {0}")]
    UnknownChannel(u16),
    /// A message decoded as a type its topic does not carry.
    #[error("{topic} carries {got}, not {expected}")]
    WrongType {
        /// The topic.
        topic: String,
        /// The type asked for.
        expected: String,
        /// The type it carries.
        got: String,
    },
}
