//! `geometry_msgs`: points, vectors, orientations, poses and twists.

use crate::covariance::Covariance;
use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// A position, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres.
    pub z: f64,
}

/// A free vector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// An orientation as a unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x (vector part).
    pub x: f64,
    /// y (vector part).
    pub y: f64,
    /// z (vector part).
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

impl Quaternion {
    /// From roll, pitch, yaw (radians, REP-103: about x, then y, then z).
    pub fn from_euler(roll: f64, pitch: f64, yaw: f64) -> Quaternion {
        let (sr, cr) = (roll * 0.5).sin_cos();
        let (sp, cp) = (pitch * 0.5).sin_cos();
        let (sy, cy) = (yaw * 0.5).sin_cos();
        Quaternion {
            x: sr * cp * cy - cr * sp * sy,
            y: cr * sp * cy + sr * cp * sy,
            z: cr * cp * sy - sr * sp * cy,
            w: cr * cp * cy + sr * sp * sy,
        }
    }

    /// Roll, pitch, yaw (radians).
    pub fn to_euler(&self) -> (f64, f64, f64) {
        let Quaternion { x, y, z, w } = *self;
        let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
        let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        (roll, pitch, yaw)
    }
}

/// Position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Where, metres.
    pub position: Point,
    /// Which way, a unit quaternion.
    pub orientation: Quaternion,
}

/// A pose with a header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// Linear and angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Metres per second (x forward in `base_link`).
    pub linear: Vector3,
    /// Radians per second.
    pub angular: Vector3,
}

/// A pose with its 6x6 covariance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 (x, y, z, roll, pitch, yaw).
    pub covariance: Covariance,
}

/// A twist with its 6x6 covariance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6x6 (vx, vy, vz, wx, wy, wz).
    pub covariance: Covariance,
}

/// A rigid transform: where a child frame's origin is and how it is turned, in its parent.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// The child's origin in the parent frame, metres.
    pub translation: Vector3,
    /// The child's orientation in the parent frame.
    pub rotation: Quaternion,
}

/// A transform from `header.frame_id` (the parent) to `child_frame_id`, at `header.stamp`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp; the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's pose in the parent.
    pub transform: Transform,
}

const XYZ: &str = "float64 x\nfloat64 y\nfloat64 z\n";
message!(Point, POINT, "geometry_msgs/msg/Point", XYZ, []);
message!(Vector3, VECTOR3, "geometry_msgs/msg/Vector3", XYZ, []);
message!(Quaternion, QUATERNION, "geometry_msgs/msg/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", []);
message!(Pose, POSE, "geometry_msgs/msg/Pose", "Point position\nQuaternion orientation\n", [POINT, QUATERNION]);
message!(PoseStamped, POSE_STAMPED, "geometry_msgs/msg/PoseStamped", "std_msgs/Header header\nPose pose\n", [HEADER, POSE]);
message!(Twist, TWIST, "geometry_msgs/msg/Twist", "Vector3 linear\nVector3 angular\n", [VECTOR3]);
message!(PoseWithCovariance, POSE_WITH_COVARIANCE, "geometry_msgs/msg/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n", [POSE]);
message!(
    TwistWithCovariance,
    TWIST_WITH_COVARIANCE,
    "geometry_msgs/msg/TwistWithCovariance",
    "Twist twist\nfloat64[36] covariance\n",
    [TWIST]
);
message!(Transform, TRANSFORM, "geometry_msgs/msg/Transform", "Vector3 translation\nQuaternion rotation\n", [VECTOR3, QUATERNION]);
message!(
    TransformStamped,
    TRANSFORM_STAMPED,
    "geometry_msgs/msg/TransformStamped",
    "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    [HEADER, TRANSFORM]
);
