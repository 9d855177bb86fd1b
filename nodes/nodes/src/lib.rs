//! The ROS 2 nodes of OIL as types. Each node is built from its typed
//! parameters ([`params`]) and the libraries' objects (a teacher, a
//! network, a perception model); its logic is a handler per input that
//! returns what to publish — testable without DDS (each module's tests:
//! given these messages, it publishes these). Each module's `spin` wires the
//! node to its topics (the catalogue in `oil_msgs::topics`) and runs it on
//! the one executor of `oil-ros`, which sleeps until an input arrives.
//!
//! Nodes here: [`simulator`], [`teacher`] (`teacher_pid`), [`control`],
//! [`perception`], [`publish_model`], the bag [`recorder`] and [`player`];
//! with the `supervisor` feature (it trains: burn and oil-train come with
//! it) the OIL `supervisor`, the `graph_world` it rolls out in over the
//! graph, and the `rollout_worker` it sends rollouts to with
//! `rollouts:=workers` (`rollout_messages`: the jobs as messages;
//! `worker_transport`: the supervisor's side over DDS); with the `foxglove` feature the `foxglove_bridge` (the graph live
//! in the Foxglove app, over its WebSocket protocol). The committed [`tracks`] are compiled in; [`markers`] draws the
//! track and the waypoints for a 3D view.
//!
//! # Example
//!
//! ```
//! use oil_nodes::params::NodeParams;
//! use oil_nodes::teacher::TeacherParams;
//!
//! let mut p = oil_params::Params::new("demo");
//! p.apply_override("teacher_id:=4").unwrap();
//! assert_eq!(TeacherParams::from_params(&p).unwrap().teacher_id, 4);
//! ```

#![warn(missing_docs)]

pub mod bag_types;
pub mod command_topics;
pub mod config;
pub mod control;
#[cfg(feature = "foxglove")]
pub mod foxglove_bridge;
#[cfg(feature = "supervisor")]
pub mod graph_world;
pub mod markers;
pub mod observation_inputs;
pub mod out_path;
pub mod params;
pub mod perception;
pub mod player;
pub mod publish_model;
pub mod recorder;
#[cfg(feature = "supervisor")]
pub mod rollout_messages;
#[cfg(feature = "supervisor")]
pub mod rollout_worker;
pub mod sim_services;
pub mod simulator;
pub mod simulator_params;
#[cfg(feature = "supervisor")]
pub mod supervisor;
pub mod teacher;
#[cfg(test)]
mod testing;
pub mod tracks;
#[cfg(feature = "supervisor")]
pub mod worker_transport;

use oil_msgs::builtin_interfaces::Time;

/// What stops a node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// DDS, `--ros-args` or the ROS environment.
    #[error(transparent)]
    Ros(#[from] oil_ros::RosError),
    /// A parameter file or a `-p` value.
    #[error(transparent)]
    Params(#[from] oil_params::ParamError),
    /// A message that could not go out.
    #[error("publishing {0}")]
    Publish(String),
    /// A configuration the node cannot run with (the message says which and why).
    #[error("{0}")]
    Config(String),
    /// A file that could not be read or written.
    #[error("{what} {}: {source}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// Why it failed.
        #[source]
        source: std::io::Error,
    },
    /// A control model (directory, ONNX) that does not load.
    #[error(transparent)]
    Model(#[from] oil_learn::LearnError),
    /// A bag that cannot be written.
    #[error(transparent)]
    Bag(#[from] oil_bag::BagError),
    /// A perception model that does not load.
    #[error(transparent)]
    Perception(#[from] oil_perception::PerceptionError),
    /// OIL's training could not go on (a world that failed, a node that did not answer).
    #[error("{0}")]
    Training(String),
    /// A track file that does not load.
    #[error(transparent)]
    Track(#[from] oil_sim::track::TrackError),
}

/// Wall-clock time in nanoseconds since the Unix epoch: a bag's log time.
pub fn wall_clock_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// The system clock as a message stamp (a ModelStatus's time).
pub fn wall_clock() -> Time {
    Time::from_nanos(wall_clock_ns().min(i64::MAX as u64) as i64)
}
