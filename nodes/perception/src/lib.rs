//! The perception network of OIL (paper, "Perception"): a CNN that regresses
//! the next five waypoints from one RGB camera image. The image-to-waypoint
//! mapping is unique, so the simulator labels the data for free: poses are
//! sampled along the training tracks (on the centre line and perturbed, so
//! that recovery views are covered), rendered, and stored with their
//! ground-truth waypoints as a ROS 2 bag ([`dataset`]; read back into
//! memory raw or compressed, [`view_store`]); views from drivers'
//! flights — the states a driver reaches, with the network in the loop the
//! states its errors lead to — add on-policy data ([`flights`]).
//!
//! The network is the paper's: five convolutions with {20, 24, 28, 30, 32}
//! filters, three fully connected layers {1800, 800, 100} with dropout 0.5,
//! L2 loss ([`architecture`], `net`, its weights as plain arrays `weights`),
//! trained on the CPU on training kernels of ours (`train_kernels`,
//! `backprop`) or with burn (`trainer`, its epoch loop `epochs`), exported to ONNX (`onnx`) and run with tract-onnx
//! ([`runtime`]; on CPUs with AVX-512 or AVX2 its convolutions and fully
//! connected layers by kernels of ours inside tract's plan, [`direct_conv`],
//! [`direct_dense`], [`direct_ops`]; elsewhere, on wide images, its first
//! layer one colour channel at a time, [`first_conv`]; a real camera's frames scaled to the
//! network's size, [`camera_frame`]). Labels are the waypoints' (x, y) in the heading frame for
//! the car and (x, y, z) for the UAV ([`labels`]). A traced UAV flight
//! says how far off its view was as it approached each gate ([`approach`]).
//!
//! # Example
//!
//! ```
//! use oil_perception::InputSize;
//!
//! // The sizes `--input` takes: the paper's, the fast preset, or any HxW.
//! assert_eq!(InputSize::parse("paper").unwrap(), InputSize::PAPER);
//! assert_eq!(InputSize::parse("90x160").unwrap(), InputSize { height: 90, width: 160 });
//! assert!(InputSize::parse("wide").is_err());
//! ```
#![warn(missing_docs)]

pub mod approach;
pub mod architecture;
#[cfg(feature = "train")]
pub mod backprop;
pub mod camera_frame;
pub mod dataset;
pub mod direct_conv;
pub mod direct_dense;
pub mod direct_ops;
#[cfg(feature = "train")]
pub mod epochs;
pub mod first_conv;
pub mod flights;
pub mod labels;
#[cfg(feature = "train")]
pub mod net;
#[cfg(feature = "train")]
pub mod onnx;
pub mod runtime;
#[cfg(feature = "train")]
pub mod train_kernels;
#[cfg(feature = "train")]
pub mod trainer;
pub mod view_store;
#[cfg(feature = "train")]
pub mod weights;

pub use approach::{approach_errors, approach_summary, ApproachError, APPROACH_WINDOW_S};
pub use architecture::InputSize;
pub use dataset::{announced_samples, dataset_headers, DatasetConfig, DatasetHeader, DatasetReader, DatasetWriter, Sample};
pub use flights::{fly, fly_traced, Flight, KeepViews, TraceStep};
pub use labels::LabelScale;
pub use runtime::{Kernels, PerceptionModel};
#[cfg(feature = "train")]
pub use trainer::{PerceptionTrainConfig, PerceptionTrainer, TrainKernels};
pub use view_store::ViewStorage;

/// What can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    #[error("input size: {0}")]
    /// An input size that is not `paper`, `small` or HxW.
    Input(String),
    #[error("image: {0}")]
    /// An image of the wrong size or encoding.
    Image(String),
    #[error("ONNX model: {0}")]
    /// An ONNX model that cannot be read, built or run.
    Onnx(String),
    #[error("dataset: {0}")]
    /// A dataset bag that is not one, or does not fit the others.
    Dataset(String),
    #[error(transparent)]
    /// The bag under a dataset.
    Bag(#[from] oil_bag::BagError),
}
