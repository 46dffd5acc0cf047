//! ROS 2 message types as serde structs, in ROS 2's exact field order, with their type
//! names and `.msg` definitions.
//!
//! One place for both users: the MCAP recorder and replay (CDR through `cdr-encoding`)
//! and the DDS bridge in `garvey-ros2` (CDR through RustDDS). Field order *is* the wire
//! layout in CDR, so the structs must list fields exactly as the `.msg` files do; the
//! tests below check that against the definitions in [`crate::msg_defs`].
//!
//! Names follow ROS (`nanosec`, `frame_id`, `k`, `d`) rather than our style guide,
//! because serde field names are the message's field names.

use serde::{Deserialize, Serialize};

/// A ROS 2 message type: its full type name and its `.msg` definition.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> + Default {
    /// `package/msg/Name`, as ROS 2 and MCAP schemas spell it.
    const TYPE_NAME: &'static str;

    /// The package, e.g. `sensor_msgs`.
    fn package() -> &'static str {
        Self::TYPE_NAME.split('/').next().unwrap_or_default()
    }

    /// The bare name, e.g. `Image`.
    fn short_name() -> &'static str {
        Self::TYPE_NAME.rsplit('/').next().unwrap_or_default()
    }

    /// The definition as `ros2 bag` writes it into an MCAP `ros2msg` schema: this type's
    /// text, then one `MSG: pkg/Name` section per type it depends on.
    fn schema_text() -> String {
        crate::msg_defs::schema_text(Self::TYPE_NAME)
            .expect("every RosMessage has a definition in msg_defs (checked by tests)")
    }
}

macro_rules! ros_message {
    ($t:ty, $name:literal) => {
        impl RosMessage for $t {
            const TYPE_NAME: &'static str = $name;
        }
    };
}

/// Fixed-size arrays over 32 elements (covariances): serde derives stop at 32.
mod fixed_36 {
    use serde::de::{Error, SeqAccess, Visitor};
    use serde::ser::SerializeTuple;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64; 36], s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for x in v {
            t.serialize_element(x)?;
        }
        t.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 36], D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = [f64; 36];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| Error::invalid_length(i, &self))?;
                }
                Ok(out)
            }
        }
        d.deserialize_tuple(36, V)
    }
}

// ---------------------------------------------------------------- builtin_interfaces

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces/msg/Time");

impl Time {
    /// From seconds (non-negative, finite; otherwise zero).
    pub fn from_secs_f64(t_s: f64) -> Self {
        if !(t_s.is_finite() && t_s >= 0.0) {
            return Self::default();
        }
        let sec = t_s.floor();
        let nanosec = ((t_s - sec) * 1e9).round().min(999_999_999.0) as u32;
        Self {
            sec: sec.min(i32::MAX as f64) as i32,
            nanosec,
        }
    }

    /// From nanoseconds since the epoch.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Seconds as a float.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }

    /// Nanoseconds (negative times clamp to zero).
    pub fn as_nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }
}

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces/msg/Duration");

// ---------------------------------------------------------------- std_msgs

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Coordinate frame.
    pub frame_id: String,
}
ros_message!(Header, "std_msgs/msg/Header");

/// std_msgs/String.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
ros_message!(StringMsg, "std_msgs/msg/String");

/// std_msgs/Bool (the e-stop topic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Bool {
    /// The flag.
    pub data: bool,
}
ros_message!(Bool, "std_msgs/msg/Bool");

/// std_msgs/ColorRGBA.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red 0..1.
    pub r: f32,
    /// Green 0..1.
    pub g: f32,
    /// Blue 0..1.
    pub b: f32,
    /// Alpha 0..1.
    pub a: f32,
}
ros_message!(ColorRGBA, "std_msgs/msg/ColorRGBA");

/// std_msgs/MultiArrayDimension.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label of the dimension.
    pub label: String,
    /// Size in type units.
    pub size: u32,
    /// Stride.
    pub stride: u32,
}
ros_message!(MultiArrayDimension, "std_msgs/msg/MultiArrayDimension");

/// std_msgs/MultiArrayLayout.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// Dimensions.
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front of data.
    pub data_offset: u32,
}
ros_message!(MultiArrayLayout, "std_msgs/msg/MultiArrayLayout");

/// std_msgs/Float64MultiArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Layout.
    pub layout: MultiArrayLayout,
    /// Values.
    pub data: Vec<f64>,
}
ros_message!(Float64MultiArray, "std_msgs/msg/Float64MultiArray");

// ---------------------------------------------------------------- geometry_msgs

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}
ros_message!(Vector3, "geometry_msgs/msg/Vector3");

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}
ros_message!(Point, "geometry_msgs/msg/Point");

/// geometry_msgs/Quaternion (defaults to the identity, as the .msg says).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}
ros_message!(Quaternion, "geometry_msgs/msg/Quaternion");

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

impl Quaternion {
    /// A rotation about z by `yaw` radians.
    pub fn from_yaw(yaw: f64) -> Self {
        let h = yaw * 0.5;
        Self {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }
    }

    /// The heading (rotation about z) of this rotation, radians.
    pub fn yaw(&self) -> f64 {
        let (x, y, z, w) = (self.x, self.y, self.z, self.w);
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }

    /// From a glam quaternion.
    pub fn from_glam(q: glam::Quat) -> Self {
        Self {
            x: q.x as f64,
            y: q.y as f64,
            z: q.z as f64,
            w: q.w as f64,
        }
    }

    /// To a glam quaternion (normalised; identity if degenerate).
    pub fn to_glam(&self) -> glam::Quat {
        let q = glam::Quat::from_xyzw(self.x as f32, self.y as f32, self.z as f32, self.w as f32);
        if q.length_squared() > 1e-12 && q.is_finite() {
            q.normalize()
        } else {
            glam::Quat::IDENTITY
        }
    }
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}
ros_message!(Pose, "geometry_msgs/msg/Pose");

/// geometry_msgs/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}
ros_message!(Twist, "geometry_msgs/msg/Twist");

impl Twist {
    /// A planar command: forward speed and turn rate.
    pub fn planar(linear_mps: f64, angular_rps: f64) -> Self {
        Self {
            linear: Vector3 {
                x: linear_mps,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: angular_rps,
                ..Vector3::default()
            },
        }
    }
}

/// geometry_msgs/PoseWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// Pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance.
    #[serde(with = "fixed_36")]
    pub covariance: [f64; 36],
}
ros_message!(PoseWithCovariance, "geometry_msgs/msg/PoseWithCovariance");

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

/// geometry_msgs/TwistWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// Twist.
    pub twist: Twist,
    /// Row-major 6x6 covariance.
    #[serde(with = "fixed_36")]
    pub covariance: [f64; 36],
}
ros_message!(TwistWithCovariance, "geometry_msgs/msg/TwistWithCovariance");

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}
ros_message!(Transform, "geometry_msgs/msg/Transform");

/// geometry_msgs/TransformStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// parent_from_child.
    pub transform: Transform,
}
ros_message!(TransformStamped, "geometry_msgs/msg/TransformStamped");

// ---------------------------------------------------------------- tf2_msgs, nav_msgs

/// tf2_msgs/TFMessage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    /// Transforms.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs/msg/TFMessage");

/// nav_msgs/Odometry.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame (odom or map).
    pub header: Header,
    /// The twist's frame (base_link).
    pub child_frame_id: String,
    /// Pose in header.frame_id.
    pub pose: PoseWithCovariance,
    /// Twist in child_frame_id.
    pub twist: TwistWithCovariance,
}
ros_message!(Odometry, "nav_msgs/msg/Odometry");

/// nav_msgs/MapMetaData.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Cell edge, metres.
    pub resolution: f32,
    /// Cells along x.
    pub width: u32,
    /// Cells along y.
    pub height: u32,
    /// Pose of cell (0, 0)'s corner in the map frame.
    pub origin: Pose,
}
ros_message!(MapMetaData, "nav_msgs/msg/MapMetaData");

/// nav_msgs/OccupancyGrid, as map_server and slam_toolbox publish `/map`: row-major from
/// the origin, -1 unknown, 0 free to 100 occupied.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and frame (`map`).
    pub header: Header,
    /// Size, resolution, origin.
    pub info: MapMetaData,
    /// Occupancy per cell.
    pub data: Vec<i8>,
}
ros_message!(OccupancyGrid, "nav_msgs/msg/OccupancyGrid");

// ---------------------------------------------------------------- sensor_msgs

/// sensor_msgs/Image.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding (`rgb8`, `bgra8`, `32FC1`, `16UC1`, ...).
    pub encoding: String,
    /// 1 when multi-byte pixels are big-endian.
    pub is_bigendian: u8,
    /// Row length in bytes.
    pub step: u32,
    /// Pixels, `step * height` bytes.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(Image, "sensor_msgs/msg/Image");

/// sensor_msgs/CompressedImage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// `jpeg`, `png`.
    pub format: String,
    /// The compressed buffer.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs/msg/CompressedImage");

/// sensor_msgs/RegionOfInterest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Leftmost pixel.
    pub x_offset: u32,
    /// Topmost pixel.
    pub y_offset: u32,
    /// Height.
    pub height: u32,
    /// Width.
    pub width: u32,
    /// Whether to rectify.
    pub do_rectify: bool,
}
ros_message!(RegionOfInterest, "sensor_msgs/msg/RegionOfInterest");

/// sensor_msgs/CameraInfo.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, ...
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Intrinsics, 3x3 row-major.
    pub k: [f64; 9],
    /// Rectification, 3x3 row-major.
    pub r: [f64; 9],
    /// Projection, 3x4 row-major.
    pub p: [f64; 12],
    /// Horizontal binning.
    pub binning_x: u32,
    /// Vertical binning.
    pub binning_y: u32,
    /// Region of interest.
    pub roi: RegionOfInterest,
}
ros_message!(CameraInfo, "sensor_msgs/msg/CameraInfo");

/// sensor_msgs/PointField.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointField {
    /// Field name (`x`, `rgb`).
    pub name: String,
    /// Byte offset in the point.
    pub offset: u32,
    /// Datatype enumeration (7 = FLOAT32).
    pub datatype: u8,
    /// Elements.
    pub count: u32,
}
ros_message!(PointField, "sensor_msgs/msg/PointField");

/// sensor_msgs/PointCloud2.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointCloud2 {
    /// Stamp and frame.
    pub header: Header,
    /// Rows (1 for unordered clouds).
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Layout of a point.
    pub fields: Vec<PointField>,
    /// Byte order.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// Points.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
    /// True if no point is invalid.
    pub is_dense: bool,
}
ros_message!(PointCloud2, "sensor_msgs/msg/PointCloud2");

// ---------------------------------------------------------------- trajectory_msgs

/// trajectory_msgs/JointTrajectoryPoint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint positions, radians.
    pub positions: Vec<f64>,
    /// Joint velocities.
    pub velocities: Vec<f64>,
    /// Joint accelerations.
    pub accelerations: Vec<f64>,
    /// Joint efforts.
    pub effort: Vec<f64>,
    /// When to reach this point.
    pub time_from_start: Duration,
}
ros_message!(
    JointTrajectoryPoint,
    "trajectory_msgs/msg/JointTrajectoryPoint"
);

/// trajectory_msgs/JointTrajectory.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Points.
    pub points: Vec<JointTrajectoryPoint>,
}
ros_message!(JointTrajectory, "trajectory_msgs/msg/JointTrajectory");

// ---------------------------------------------------------------- visualization_msgs

/// visualization_msgs/UVCoordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}
ros_message!(UVCoordinate, "visualization_msgs/msg/UVCoordinate");

/// visualization_msgs/MeshFile.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// File contents.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(MeshFile, "visualization_msgs/msg/MeshFile");

/// visualization_msgs/Marker (Humble and later layout, with textures and mesh files).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape ([`Marker::CUBE`], [`Marker::TEXT_VIEW_FACING`], ...).
    #[serde(rename = "type")]
    pub type_: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`], [`Marker::DELETEALL`].
    pub action: i32,
    /// Pose in header.frame_id.
    pub pose: Pose,
    /// Size, metres.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// How long it stays (0 = forever).
    pub lifetime: Duration,
    /// Follows its frame.
    pub frame_locked: bool,
    /// Points (line and list types).
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRGBA>,
    /// Texture URI.
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text for TEXT_VIEW_FACING.
    pub text: String,
    /// Mesh URI.
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}
ros_message!(Marker, "visualization_msgs/msg/Marker");

impl Marker {
    /// Shape: box.
    pub const CUBE: i32 = 1;
    /// Shape: camera-facing text.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Add or modify.
    pub const ADD: i32 = 0;
    /// Delete this id.
    pub const DELETE: i32 = 2;
    /// Delete every marker of this topic.
    pub const DELETEALL: i32 = 3;
}

/// visualization_msgs/MarkerArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// Markers.
    pub markers: Vec<Marker>,
}
ros_message!(MarkerArray, "visualization_msgs/msg/MarkerArray");

// ---------------------------------------------------------------- foxglove_msgs

/// foxglove_msgs/Color (float64 channels, unlike std_msgs/ColorRGBA).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Color {
    /// Red 0..1.
    pub r: f64,
    /// Green 0..1.
    pub g: f64,
    /// Blue 0..1.
    pub b: f64,
    /// Alpha 0..1.
    pub a: f64,
}
ros_message!(Color, "foxglove_msgs/msg/Color");

impl Color {
    /// From f32 channels (garvey's class colours).
    pub fn rgba(r: f32, g: f32, b: f32, a: f32) -> Self {
        Self {
            r: r as f64,
            g: g as f64,
            b: b as f64,
            a: a as f64,
        }
    }
}

/// foxglove_msgs/KeyValuePair.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}
ros_message!(KeyValuePair, "foxglove_msgs/msg/KeyValuePair");

/// foxglove_msgs/ArrowPrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    /// Tail position and direction (+x at identity).
    pub pose: Pose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}
ros_message!(ArrowPrimitive, "foxglove_msgs/msg/ArrowPrimitive");

/// foxglove_msgs/CubePrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Size along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}
ros_message!(CubePrimitive, "foxglove_msgs/msg/CubePrimitive");

/// foxglove_msgs/SpherePrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameter along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}
ros_message!(SpherePrimitive, "foxglove_msgs/msg/SpherePrimitive");

/// foxglove_msgs/CylinderPrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    /// Centre and orientation (flat faces perpendicular to z).
    pub pose: Pose,
    /// Bounding box size.
    pub size: Vector3,
    /// Bottom face diameter over the box's, 0..1.
    pub bottom_scale: f64,
    /// Top face diameter over the box's, 0..1.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}
ros_message!(CylinderPrimitive, "foxglove_msgs/msg/CylinderPrimitive");

/// foxglove_msgs/LinePrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LinePrimitive {
    /// [`LinePrimitive::LINE_STRIP`], [`LinePrimitive::LINE_LOOP`] or
    /// [`LinePrimitive::LINE_LIST`].
    #[serde(rename = "type")]
    pub type_: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Line thickness.
    pub thickness: f64,
    /// Thickness in screen pixels (true) or metres (false).
    pub scale_invariant: bool,
    /// Points.
    pub points: Vec<Point>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours.
    pub colors: Vec<Color>,
    /// Indices into points and colours (empty: all in order).
    pub indices: Vec<u32>,
}
ros_message!(LinePrimitive, "foxglove_msgs/msg/LinePrimitive");

impl LinePrimitive {
    /// 0-1, 1-2, ...
    pub const LINE_STRIP: u8 = 0;
    /// A strip closed back to the first point.
    pub const LINE_LOOP: u8 = 1;
    /// 0-1, 2-3, ...
    pub const LINE_LIST: u8 = 2;
}

/// foxglove_msgs/TriangleListPrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    /// Origin of the vertices.
    pub pose: Pose,
    /// Vertices, as triples.
    pub points: Vec<Point>,
    /// Colour of the whole shape.
    pub color: Color,
    /// Per-vertex colours.
    pub colors: Vec<Color>,
    /// Indices into points and colours (empty: all in order).
    pub indices: Vec<u32>,
}
ros_message!(
    TriangleListPrimitive,
    "foxglove_msgs/msg/TriangleListPrimitive"
);

/// foxglove_msgs/TextPrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TextPrimitive {
    /// Centre of the text box.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Height of a line.
    pub font_size: f64,
    /// Font size in screen pixels (true) or metres (false).
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}
ros_message!(TextPrimitive, "foxglove_msgs/msg/TextPrimitive");

/// foxglove_msgs/ModelPrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelPrimitive {
    /// Origin of the model.
    pub pose: Pose,
    /// Scale along each axis.
    pub scale: Vector3,
    /// Colour, used when `override_color`.
    pub color: Color,
    /// Use `color` instead of the model's materials.
    pub override_color: bool,
    /// Model URL.
    pub url: String,
    /// Media type of `data`.
    pub media_type: String,
    /// Embedded model.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(ModelPrimitive, "foxglove_msgs/msg/ModelPrimitive");

/// foxglove_msgs/SceneEntity: primitives sharing one frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneEntity {
    /// Stamp.
    pub timestamp: Time,
    /// Frame of reference.
    pub frame_id: String,
    /// Replaces an earlier entity of the same id on the topic.
    pub id: String,
    /// Removed this long after `timestamp` (0 = never).
    pub lifetime: Duration,
    /// Follows `frame_id` as it moves.
    pub frame_locked: bool,
    /// User metadata (unique keys).
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cubes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists.
    pub triangles: Vec<TriangleListPrimitive>,
    /// Texts.
    pub texts: Vec<TextPrimitive>,
    /// Models.
    pub models: Vec<ModelPrimitive>,
}
ros_message!(SceneEntity, "foxglove_msgs/msg/SceneEntity");

/// foxglove_msgs/SceneEntityDeletion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    /// Only entities older than this are deleted.
    pub timestamp: Time,
    /// [`SceneEntityDeletion::MATCHING_ID`] or [`SceneEntityDeletion::ALL`].
    #[serde(rename = "type")]
    pub type_: u8,
    /// The id for `MATCHING_ID`.
    pub id: String,
}
ros_message!(SceneEntityDeletion, "foxglove_msgs/msg/SceneEntityDeletion");

impl SceneEntityDeletion {
    /// Delete the entity with `id`.
    pub const MATCHING_ID: u8 = 0;
    /// Delete every entity of the topic.
    pub const ALL: u8 = 1;
}

/// foxglove_msgs/SceneUpdate.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneUpdate {
    /// Entities to delete (applied first).
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}
ros_message!(SceneUpdate, "foxglove_msgs/msg/SceneUpdate");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg_defs;
    use serde::de::{Deserializer, IgnoredAny, MapAccess, Visitor};

    /// The top-level field names of a value, in serialisation order.
    fn field_names<T: Serialize>(v: &T) -> Vec<String> {
        struct Keys;
        impl<'de> Visitor<'de> for Keys {
            type Value = Vec<String>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a struct")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Vec<String>, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = m.next_key::<String>()? {
                    m.next_value::<IgnoredAny>()?;
                    out.push(k);
                }
                Ok(out)
            }
        }
        let text = serde_json::to_string(v).unwrap();
        let mut de = serde_json::Deserializer::from_str(&text);
        de.deserialize_map(Keys).unwrap()
    }

    fn check<T: RosMessage>() {
        let fields = msg_defs::fields(T::TYPE_NAME).unwrap();
        let expected: Vec<String> = fields.iter().map(|f| f.name.clone()).collect();
        assert_eq!(
            field_names(&T::default()),
            expected,
            "{} field order differs from its .msg definition",
            T::TYPE_NAME
        );
        // The schema names every dependency exactly once.
        let schema = T::schema_text();
        for dep in msg_defs::dependencies(T::TYPE_NAME).unwrap() {
            let section = format!("MSG: {}\n", dep.replace("/msg/", "/"));
            assert_eq!(schema.matches(&section).count(), 1, "{section} in {schema}");
        }
    }

    #[test]
    fn every_struct_matches_its_definition() {
        check::<Time>();
        check::<Duration>();
        check::<Header>();
        check::<StringMsg>();
        check::<Bool>();
        check::<ColorRGBA>();
        check::<MultiArrayDimension>();
        check::<MultiArrayLayout>();
        check::<Float64MultiArray>();
        check::<Vector3>();
        check::<Point>();
        check::<Quaternion>();
        check::<Pose>();
        check::<MapMetaData>();
        check::<OccupancyGrid>();
        check::<Twist>();
        check::<PoseWithCovariance>();
        check::<TwistWithCovariance>();
        check::<Transform>();
        check::<TransformStamped>();
        check::<TFMessage>();
        check::<Odometry>();
        check::<Image>();
        check::<CompressedImage>();
        check::<RegionOfInterest>();
        check::<CameraInfo>();
        check::<PointField>();
        check::<PointCloud2>();
        check::<JointTrajectoryPoint>();
        check::<JointTrajectory>();
        check::<UVCoordinate>();
        check::<MeshFile>();
        check::<Marker>();
        check::<MarkerArray>();
        check::<Color>();
        check::<KeyValuePair>();
        check::<ArrowPrimitive>();
        check::<CubePrimitive>();
        check::<SpherePrimitive>();
        check::<CylinderPrimitive>();
        check::<LinePrimitive>();
        check::<TriangleListPrimitive>();
        check::<TextPrimitive>();
        check::<ModelPrimitive>();
        check::<SceneEntity>();
        check::<SceneEntityDeletion>();
        check::<SceneUpdate>();
    }

    #[test]
    fn quaternion_yaw_round_trip() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 2.9] {
            assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-9);
        }
        assert_eq!(Quaternion::default().w, 1.0);
    }

    #[test]
    fn time_conversions() {
        let t = Time::from_secs_f64(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        assert_eq!(Time::from_nanos(t.as_nanos()), t);
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
    }
}
