//! `visualization_msgs`: `Marker` and `MarkerArray` for RViz (arena, robots, targets), with
//! `UVCoordinate` and `MeshFile`. ROS 2 Jazzy definitions.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Duration;
use super::geometry_msgs::{Point, Pose, Vector3};
use super::ros_message_type;
use super::sensor_msgs::CompressedImage;
use super::std_msgs::{ColorRGBA, Header};

/// `visualization_msgs/Marker`: one shape for RViz.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Frame and time of the pose.
    pub header: Header,
    /// Namespace: `(ns, id)` identifies a marker, so a later message can modify or delete it.
    pub ns: String,
    pub id: i32,
    /// Shape: [`Marker::ARROW`] .. [`Marker::ARROW_STRIP`].
    pub r#type: i32,
    /// [`Marker::ADD`] (= MODIFY), [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    pub pose: Pose,
    /// Size in metres (per axis; for lines `scale.x` is the width).
    pub scale: Vector3,
    pub color: ColorRGBA,
    /// How long the marker lasts; zero = forever.
    pub lifetime: Duration,
    /// Re-transform into the frame every update.
    pub frame_locked: bool,
    /// Points of list and strip types.
    pub points: Vec<Point>,
    /// Per-point colours (empty = `color` for all).
    pub colors: Vec<ColorRGBA>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text of `TEXT_VIEW_FACING`.
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_STRIP: i32 = 4;
    pub const LINE_LIST: i32 = 5;
    pub const CUBE_LIST: i32 = 6;
    pub const SPHERE_LIST: i32 = 7;
    pub const POINTS: i32 = 8;
    pub const TEXT_VIEW_FACING: i32 = 9;
    pub const MESH_RESOURCE: i32 = 10;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ARROW_STRIP: i32 = 12;
    pub const ADD: i32 = 0;
    pub const MODIFY: i32 = 0;
    pub const DELETE: i32 = 2;
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/MarkerArray`: markers published together.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// `visualization_msgs/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/MeshFile`: a mesh sent inline.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

ros_message_type!(
    Marker => "visualization_msgs",
    MarkerArray => "visualization_msgs",
    UVCoordinate => "visualization_msgs",
    MeshFile => "visualization_msgs",
);
