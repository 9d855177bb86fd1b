//! The control network of OIL (paper, "OIL for Control"): an MLP with hidden
//! layers {64, 32, 16} and dropout 0.5 on the second, regressing the vehicle's
//! commands from waypoints plus vehicle state with an L2 loss and Adam.
//!
//! Training runs on burn (`flex` CPU backend, see `trainer`); the trained
//! weights leave burn as plain [`MlpWeights`], which run in-process for fast
//! rollouts ([`MlpPolicy`]), save as safetensors ([`store`]) and export to ONNX
//! ([`onnx`]) for deployment with tract-onnx ([`OnnxPolicy`]). All three give
//! the same outputs (tested).
//!
//! The DDPG baseline's actor and critic (`ddpg`) reuse the same network
//! shape and training backend, with a [`replay`] buffer.
//!
//! Feature `train` (default) brings burn, the trainer and DDPG; without it
//! the crate is what a vehicle needs to drive a trained network (features,
//! weights, ONNX, tract) — the lean `oil-vehicle` binary builds it so.
//!
//! # Example
//!
//! ```
//! use oil_core::{Observation, VehicleKind};
//! use oil_learn::{feature_len, features};
//!
//! // What the network sees of an observation: a fixed-length, scaled vector.
//! let f = features(VehicleKind::Uav, &Observation::default());
//! assert_eq!(f.len(), feature_len(VehicleKind::Uav));
//! assert!(f.iter().all(|x| x.is_finite()));
//! ```
#![warn(missing_docs)]

pub mod dataset;
#[cfg(feature = "train")]
pub mod ddpg;
pub mod features;
pub mod mlp;
pub mod model_dir;
pub mod onnx;
pub mod policy;
pub mod replay;
pub mod store;
#[cfg(feature = "train")]
pub mod trainer;

pub use dataset::Dataset;
#[cfg(feature = "train")]
pub use ddpg::{ActionSpace, DdpgConfig, DdpgTrainer};
pub use features::{feature_len, features, FEATURE_VERSION};
pub use mlp::MlpWeights;
pub use policy::{MlpPolicy, OnnxPolicy};
pub use replay::{Batch, ReplayBuffer};
#[cfg(feature = "train")]
pub use trainer::{ControlTrainer, TrainConfig, TrainerState};

/// Hidden layer sizes of the paper's control network.
pub const HIDDEN: [usize; 3] = [64, 32, 16];

/// What can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("ONNX model: {0}")]
    /// An ONNX model that cannot be built, read or run.
    Onnx(String),
    #[error("weights: {0}")]
    /// Weights of the wrong shape, or not finite.
    Weights(String),
    #[error("{what} {}: {source}", path.display())]
    /// A file that could not be read or written.
    Io {
        /// What was being done.
        what: String,
        /// The file.
        path: std::path::PathBuf,
        #[source]
        /// Why it failed.
        source: std::io::Error,
    },
    #[error("model directory: {0}")]
    /// A model directory that is incomplete, or for another vehicle or feature version.
    ModelDir(String),
    #[error("dataset: {0}")]
    /// A dataset whose samples do not fit the network.
    Dataset(String),
}
