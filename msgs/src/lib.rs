//! The ROS 2 interfaces of OIL: hand-written serde types for every message
//! the graph exchanges, under ROS 2's DDS type names, encoded as CDR, each
//! with its full `.msg` definition text (dependencies included, as rosbag2
//! writes MCAP schemas).
//!
//! * [`schema`]: the [`Message`] trait and [`Schema`] (type name, DDS name,
//!   definition text with dependencies).
//! * [`cdr`]: CDR encoding with the 4-byte encapsulation header (MCAP,
//!   rosbag2) or without it (the payload a DDS writer frames itself).
//! * one module per ROS package: [`builtin_interfaces`], [`std_msgs`],
//!   [`rosgraph_msgs`], [`geometry_msgs`], [`sensor_msgs`], [`nav_msgs`],
//!   [`tf2_msgs`], [`visualization_msgs`], [`diagnostic_msgs`] and
//!   our own [`oil_msgs`], whose `.msg` files live in `msgs/msg/` with a
//!   package.xml and CMakeLists.txt so a ROS install can `colcon build` them.
//! * [`services`]: the service types (the simulator's reset and step,
//!   std_srvs/SetBool).
//! * [`topics`]: the graph's topics in one catalogue (name, type, QoS class).
//!
//! # Example
//!
//! ```
//! use oil_msgs::{decode, encode, topics};
//! use oil_msgs::std_msgs::Header;
//! use oil_msgs::sensor_msgs::Image;
//!
//! let image = Image::rgb8(Header::default(), 2, 1, vec![255, 0, 0, 0, 255, 0]);
//! let cdr = encode(&image).unwrap(); // what a bag or a DDS writer carries
//! assert_eq!(decode::<Image>(&cdr).unwrap(), image);
//! assert_eq!(topics::CAMERA_IMAGE.name, "/camera/image_raw");
//! ```
#![warn(missing_docs)]

pub mod builtin_interfaces;
pub mod cdr;
pub mod covariance;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod oil_msgs;
pub mod rosgraph_msgs;
pub mod schema;
pub mod sensor_msgs;
pub mod services;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod topics;
pub mod visualization_msgs;

pub use cdr::{decode, encode};
pub use schema::{Message, Schema};

/// What can go wrong decoding or checking a message.
#[derive(Debug, thiserror::Error)]
pub enum MsgError {
    #[error("CDR data of {0} bytes is shorter than its 4-byte encapsulation header")]
    /// Fewer bytes than the encapsulation header.
    TooShort(usize),
    #[error("unsupported CDR encapsulation {0:#04x} {1:#04x} (expected CDR_LE 00 01 or CDR_BE 00 00)")]
    /// An encapsulation other than CDR (little or big endian).
    Encapsulation(u8, u8),
    #[error("{type_name}: {reason}")]
    /// The CDR does not decode as the type.
    Cdr {
        /// The type it was decoded as.
        type_name: &'static str,
        /// What went wrong.
        reason: String,
    },
    #[error("image: {0}")]
    /// An Image whose size, step or encoding do not agree.
    Image(String),
}
