//! `nav_msgs`: Odometry (the vehicle's state) and Path (the waypoints).

use crate::geometry_msgs::{
    PoseStamped, PoseWithCovariance, TwistWithCovariance, POSE_STAMPED, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE,
};
use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// Pose in `header.frame_id` and twist in `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp; frame of the pose (`odom`).
    pub header: Header,
    /// Frame of the twist (`base_link`).
    pub child_frame_id: String,
    /// Where the vehicle is.
    pub pose: PoseWithCovariance,
    /// How it moves, in the child frame.
    pub twist: TwistWithCovariance,
}

/// A sequence of poses.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Path {
    /// Stamp; frame of the poses.
    pub header: Header,
    /// The poses, nearest first.
    pub poses: Vec<PoseStamped>,
}

message!(
    Odometry,
    ODOMETRY,
    "nav_msgs/msg/Odometry",
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    [HEADER, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE]
);
message!(Path, PATH, "nav_msgs/msg/Path", "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n", [HEADER, POSE_STAMPED]);
