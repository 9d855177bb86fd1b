//! `diagnostic_msgs`: DiagnosticArray, what every node reports on
//! `/diagnostics` (one DiagnosticStatus per node: a level, a message and
//! key/value pairs), as `rqt_robot_monitor` and Foxglove's diagnostics
//! panel read it.

use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// A status's level (`DiagnosticStatus.level`, a `byte`).
pub mod level {
    /// Working as it should.
    pub const OK: u8 = 0;
    /// Working, but something is off.
    pub const WARN: u8 = 1;
    /// Not working.
    pub const ERROR: u8 = 2;
    /// No recent information.
    pub const STALE: u8 = 3;
}

/// One named value of a status.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// What is measured.
    pub key: String,
    /// Its value, as text.
    pub value: String,
}

/// The state of one component.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`level`].
    pub level: u8,
    /// The component (`node_name: what`).
    pub name: String,
    /// What is wrong, or `OK`.
    pub message: String,
    /// The hardware (or vehicle) it runs for.
    pub hardware_id: String,
    /// The measurements.
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    /// The value of `key`, if reported.
    pub fn value(&self, key: &str) -> Option<&str> {
        self.values.iter().find(|kv| kv.key == key).map(|kv| kv.value.as_str())
    }
}

/// The statuses published together.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// When they were taken.
    pub header: Header,
    /// One per component.
    pub status: Vec<DiagnosticStatus>,
}

message!(KeyValue, KEY_VALUE, "diagnostic_msgs/msg/KeyValue", "string key\nstring value\n", []);
message!(
    DiagnosticStatus,
    DIAGNOSTIC_STATUS,
    "diagnostic_msgs/msg/DiagnosticStatus",
    "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\nstring hardware_id\nKeyValue[] values\n",
    [KEY_VALUE]
);
message!(
    DiagnosticArray,
    DIAGNOSTIC_ARRAY,
    "diagnostic_msgs/msg/DiagnosticArray",
    "std_msgs/Header header\nDiagnosticStatus[] status\n",
    [HEADER, DIAGNOSTIC_STATUS]
);
