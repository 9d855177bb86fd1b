//! `tf2_msgs`: TFMessage, the transforms of `/tf` and `/tf_static`.

use crate::geometry_msgs::{TransformStamped, TRANSFORM_STAMPED};
use crate::schema::message;
use serde::{Deserialize, Serialize};

/// A batch of transforms (REP 105's tree: `map` -> `odom` -> `base_link` -> sensors).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    /// Each parent -> child transform.
    pub transforms: Vec<TransformStamped>,
}

message!(TFMessage, TF_MESSAGE, "tf2_msgs/msg/TFMessage", "geometry_msgs/TransformStamped[] transforms\n", [TRANSFORM_STAMPED]);
