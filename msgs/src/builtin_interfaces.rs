//! `builtin_interfaces`: Time and Duration (seconds + nanoseconds).

use crate::schema::message;
use serde::{Deserialize, Serialize};

/// A point in time: seconds and nanoseconds since the epoch (or since the
/// simulation started, under `use_sim_time`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds since the epoch (or of the span).
    pub sec: i32,
    /// Nanoseconds, 0 to 999,999,999.
    pub nanosec: u32,
}

/// A span of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0 to 999,999,999.
    pub nanosec: u32,
}

fn split(nanos: i64) -> (i32, u32) {
    (nanos.div_euclid(1_000_000_000) as i32, nanos.rem_euclid(1_000_000_000) as u32)
}

impl Time {
    /// From nanoseconds.
    pub fn from_nanos(nanos: i64) -> Time {
        let (sec, nanosec) = split(nanos);
        Time { sec, nanosec }
    }

    /// From seconds (rounded to the nanosecond).
    pub fn from_secs_f64(secs: f64) -> Time {
        Time::from_nanos((secs * 1e9).round() as i64)
    }

    /// In nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }

    /// In seconds.
    pub fn as_secs_f64(&self) -> f64 {
        self.as_nanos() as f64 * 1e-9
    }
}

impl Duration {
    /// From nanoseconds.
    pub fn from_nanos(nanos: i64) -> Duration {
        let (sec, nanosec) = split(nanos);
        Duration { sec, nanosec }
    }

    /// In nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

message!(Time, TIME, "builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n", []);
message!(Duration, DURATION, "builtin_interfaces/msg/Duration", "int32 sec\nuint32 nanosec\n", []);
