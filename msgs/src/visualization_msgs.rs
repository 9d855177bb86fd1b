//! `visualization_msgs`: Marker and MarkerArray, what RViz and Foxglove draw
//! in a 3D scene (lines, spheres, cubes, cylinders, text), field for field
//! as ROS 2 Humble and Jazzy define them (texture and mesh fields included,
//! so the wire layout is theirs).

use crate::builtin_interfaces::{Duration, DURATION};
use crate::geometry_msgs::{Point, Pose, Vector3, POINT, POSE, VECTOR3};
use crate::schema::message;
use crate::sensor_msgs::{CompressedImage, COMPRESSED_IMAGE};
use crate::std_msgs::{ColorRGBA, Header, COLOR_RGBA, HEADER};
use serde::{Deserialize, Serialize};

/// What a [`Marker`] draws (`Marker.type`).
pub mod marker_type {
    /// An arrow along the pose's x axis.
    pub const ARROW: i32 = 0;
    /// A box of `scale` at the pose.
    pub const CUBE: i32 = 1;
    /// A sphere (ellipsoid) of `scale`.
    pub const SPHERE: i32 = 2;
    /// A cylinder along z: diameters `scale.x`, `scale.y`, height `scale.z`.
    pub const CYLINDER: i32 = 3;
    /// A line through `points`, `scale.x` wide.
    pub const LINE_STRIP: i32 = 4;
    /// Lines between consecutive pairs of `points`.
    pub const LINE_LIST: i32 = 5;
    /// A cube at each of `points`.
    pub const CUBE_LIST: i32 = 6;
    /// A sphere at each of `points`.
    pub const SPHERE_LIST: i32 = 7;
    /// A point at each of `points`.
    pub const POINTS: i32 = 8;
    /// `text`, facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
}

/// What a [`Marker`] does (`Marker.action`).
pub mod marker_action {
    /// Adds the marker, or replaces the one of the same `ns` and `id`.
    pub const ADD: i32 = 0;
    /// Removes the marker of this `ns` and `id`.
    pub const DELETE: i32 = 2;
    /// Removes every marker (of this `ns`, or all with an empty one).
    pub const DELETEALL: i32 = 3;
}

/// A texture coordinate of a triangle-list marker's point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// Horizontal, 0..1.
    pub u: f32,
    /// Vertical, 0..1.
    pub v: f32,
}

/// A mesh carried in the message itself.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// Its file name (the extension tells the format).
    pub filename: String,
    #[serde(with = "serde_bytes")]
    /// The file's bytes.
    pub data: Vec<u8>,
}

/// One shape to draw.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and the frame the pose and points are in.
    pub header: Header,
    /// Namespace: with `id`, the marker's identity.
    pub ns: String,
    /// Identity within the namespace.
    pub id: i32,
    /// One of [`marker_type`].
    #[serde(rename = "type")]
    pub kind: i32,
    /// One of [`marker_action`].
    pub action: i32,
    /// Where the shape is, in `header.frame_id`.
    pub pose: Pose,
    /// Size, metres (what each axis means depends on the type).
    pub scale: Vector3,
    /// Colour of the whole marker.
    pub color: ColorRGBA,
    /// How long it stays; zero = until replaced or deleted.
    pub lifetime: Duration,
    /// Redrawn in the frame's newest pose as the tf tree moves.
    pub frame_locked: bool,
    /// The points of the line, list and point types, in the marker's pose.
    pub points: Vec<Point>,
    /// A colour per point (empty: `color` for all).
    pub colors: Vec<ColorRGBA>,
    /// URI of a texture image.
    pub texture_resource: String,
    /// The texture itself.
    pub texture: CompressedImage,
    /// Texture coordinates per point.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// The text of `TEXT_VIEW_FACING`.
    pub text: String,
    /// URI of a mesh.
    pub mesh_resource: String,
    /// A mesh carried in the message.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}

/// Markers published together.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// `visualization_msgs/msg/Marker` as ROS 2 Humble defines it (constants, then fields).
const MARKER_TEXT: &str = "int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
UVCoordinate[] uv_coordinates
string text
string mesh_resource
MeshFile mesh_file
bool mesh_use_embedded_materials
";

message!(UVCoordinate, UV_COORDINATE, "visualization_msgs/msg/UVCoordinate", "float32 u\nfloat32 v\n", []);
message!(MeshFile, MESH_FILE, "visualization_msgs/msg/MeshFile", "string filename\nuint8[] data\n", []);
message!(
    Marker,
    MARKER,
    "visualization_msgs/msg/Marker",
    MARKER_TEXT,
    [HEADER, POSE, VECTOR3, COLOR_RGBA, DURATION, POINT, COMPRESSED_IMAGE, UV_COORDINATE, MESH_FILE]
);
message!(MarkerArray, MARKER_ARRAY, "visualization_msgs/msg/MarkerArray", "Marker[] markers\n", [MARKER]);
