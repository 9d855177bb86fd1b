//! The ROS 2 node runtime of OIL, on ros2-client / rustdds: everything a
//! node needs that ros2-client leaves to its user — `--ros-args` ([`args`]),
//! ROS 2's environment switches ([`env`](mod@env)), explicit QoS presets ([`qos`]),
//! `use_sim_time` with rosgraph_msgs/Clock ([`clock`]),
//! conversions between the library's types and the messages ([`convert`]),
//! stamp-matched pairing of waypoints and odometry ([`sync`]), our logs on
//! `/rosout` ([`rosout`]), `/diagnostics` ([`diagnostics`]), ROS 2's
//! parameter services ([`parameters`]), publishers and subscriptions ([`pubsub`]), service servers ([`service`]), DDS Security from `ROS_SECURITY_*` ([`security`]), a node with typed, remapped topics ([`node`]),
//! the stop signals taken by one thread ([`signals`]), and
//! the one executor every node waits in ([`executor`]: readiness, not
//! polling; the stop flag, idle timeouts, rate-limited warnings). The nodes
//! themselves are types in `oil-nodes`.
//!
//! # Example
//!
//! ```
//! use oil_ros::RosArgs;
//!
//! // A real camera in the simulator's place: a remap, as `ros2 run` takes it.
//! let (ros, rest) = RosArgs::parse(&["--mode", "x", "--ros-args", "-r", "/camera/image_raw:=/front/image"]).unwrap();
//! assert_eq!(rest, ["--mode", "x"]);
//! assert_eq!(ros.resolve_topic("perception", "/camera/image_raw"), "/front/image");
//! ```

#![warn(missing_docs)]

/// `impl Source for $ty` by handing the registration to its field `$field`
/// (the middleware's endpoint, a mio source itself).
macro_rules! source_through {
    ($ty:ty, $field:ident, $($bounds:tt)*) => {
        impl<$($bounds)*> rustdds::mio1::event::Source for $ty {
            fn register(&mut self, registry: &rustdds::mio1::Registry, token: rustdds::mio1::Token, interests: rustdds::mio1::Interest) -> std::io::Result<()> {
                rustdds::mio1::event::Source::register(&mut self.$field, registry, token, interests)
            }

            fn reregister(&mut self, registry: &rustdds::mio1::Registry, token: rustdds::mio1::Token, interests: rustdds::mio1::Interest) -> std::io::Result<()> {
                rustdds::mio1::event::Source::reregister(&mut self.$field, registry, token, interests)
            }

            fn deregister(&mut self, registry: &rustdds::mio1::Registry) -> std::io::Result<()> {
                rustdds::mio1::event::Source::deregister(&mut self.$field, registry)
            }
        }
    };
}

pub mod args;
pub mod clock;
pub mod convert;
pub mod diagnostics;
pub mod env;
pub mod executor;
pub mod node;
pub mod parameters;
pub mod pubsub;
pub mod qos;
pub mod qos_overrides;
pub mod rosout;
pub mod security;
pub mod service;
pub mod signals;
pub mod sync;

pub use args::RosArgs;
pub use clock::NodeClock;
pub use diagnostics::Health;
pub use env::DdsEnv;
pub use executor::{Executor, Throttle, Wake};
pub use node::{RosNode, Srv};
pub use parameters::{ParameterServices, ParameterTable};
pub use pubsub::{Publisher, Subscription};
pub use qos_overrides::QosOverrides;
pub use service::{RequestId, Server};
pub use sync::ObservationSync;

/// What can go wrong setting up or running a node.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// `--ros-args`, a remap, a node or topic name, a log filter.
    #[error("ROS arguments: {0}")]
    Args(String),
    /// `ROS_DOMAIN_ID` and the localhost switches.
    #[error("environment: {0}")]
    Env(String),
    /// rustdds or ros2-client refused (participant, topic, reader, writer).
    #[error("DDS: {0}")]
    Dds(String),
    /// The poll the executor waits in.
    #[error("executor: {0}")]
    Executor(String),
    /// DDS Security: an enclave that cannot be used under `ROS_SECURITY_STRATEGY=Enforce`.
    #[error("DDS Security: {0}")]
    Security(String),
    /// A message that could not be sent.
    #[error("publishing on {topic}: {reason}")]
    Publish {
        /// The topic's resolved name.
        topic: String,
        /// What the middleware said.
        reason: String,
    },
    /// A service response that could not be sent.
    #[error("answering on {service}: {reason}")]
    Respond {
        /// The service's resolved name.
        service: String,
        /// What the middleware said.
        reason: String,
    },
    /// A sample that could not be taken (or decoded).
    #[error("taking from {topic}: {reason}")]
    Take {
        /// The topic's resolved name.
        topic: String,
        /// What the middleware said.
        reason: String,
    },
}
