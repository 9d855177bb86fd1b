//! `std_msgs`: Header (stamp and frame) and ColorRGBA.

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

/// A colour, each channel 0..1 (`a` 1 = opaque).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

impl ColorRGBA {
    /// An opaque colour.
    pub const fn rgb(r: f32, g: f32, b: f32) -> ColorRGBA {
        ColorRGBA { r, g, b, a: 1.0 }
    }
}

message!(ColorRGBA, COLOR_RGBA, "std_msgs/msg/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", []);
