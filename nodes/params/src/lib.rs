//! ROS 2 parameter files, read the way `ros2 run --ros-args --params-file` reads
//! them: a top-level key per node (`simulator:`, `/ns/node:` or the wildcard
//! `/**:`), each with a `ros__parameters:` mapping whose nested keys flatten to
//! dotted parameter names (`camera.width`). Later sources override earlier
//! ones: wildcard, then the node's own section, then `-p name:=value`.
//!
//! The typed configuration of every layer is obtained with
//! [`Params::deserialize`], so a wrong value names the parameter and the file.
//! This crate parses text; reading files is the caller's business.
//!
//! # Example
//!
//! ```
//! use oil_params::ParamFile;
//!
//! let file = ParamFile::parse("simulator:\n  ros__parameters:\n    rate_hz: 60.0\n    camera:\n      width: 320\n", "demo.yaml").unwrap();
//! let mut p = file.params_for("/simulator");
//! p.apply_override("camera.width:=160").unwrap();
//! assert_eq!(p.get("camera.width").and_then(|v| v.as_i64()), Some(160));
//! ```

#![warn(missing_docs)]

mod file;
mod params;

pub use file::ParamFile;
pub use params::Params;

/// What went wrong reading parameters. Every variant names where the text came from.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// The text is not YAML.
    #[error("{origin}: not valid YAML: {message}")]
    Yaml {
        /// Where the text came from.
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// YAML, but not a ROS 2 parameter file (`node: ros__parameters: ...`).
    #[error("{origin}: {message}")]
    Layout {
        /// Where the text came from.
        origin: String,
        /// What is wrong with its layout.
        message: String,
    },
    /// A parameter with a value its configuration does not take.
    #[error("{origin}: parameter `{name}`: {message}")]
    Value {
        /// Where the value came from (a file, `command line (-p)`, `defaults`).
        origin: String,
        /// The parameter's dotted name.
        name: String,
        /// Why the value does not fit.
        message: String,
    },
    /// A `-p` that is not `name:=value`.
    #[error("override `{0}` is not of the form name:=value")]
    Override(String),
}
