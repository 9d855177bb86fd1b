//! `rosgraph_msgs`: Clock, the simulated time on `/clock` under `use_sim_time`.

use crate::builtin_interfaces::{Time, TIME};
use crate::schema::message;
use serde::{Deserialize, Serialize};

/// The current simulated time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The simulated time now.
    pub clock: Time,
}

message!(Clock, CLOCK, "rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\n", [TIME]);
