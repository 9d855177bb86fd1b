//! `std_msgs`: Header (stamp and frame).

use crate::builtin_interfaces::{Time, TIME};
use crate::schema::message;
use serde::{Deserialize, Serialize};

/// Time stamp and coordinate frame of a message's data.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// In which coordinate frame.
    pub frame_id: String,
}

impl Header {
    /// A header stamped `stamp` in `frame_id`.
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Header {
        Header { stamp, frame_id: frame_id.into() }
    }
}

message!(Header, HEADER, "std_msgs/msg/Header", "builtin_interfaces/Time stamp\nstring frame_id\n", [TIME]);
