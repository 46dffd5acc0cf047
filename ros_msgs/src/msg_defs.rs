//! The `.msg` definitions of the ROS 2 types in [`crate::msgs`], and the `ros2msg` schema
//! text MCAP files carry for them.
//!
//! The texts are the field and constant lines of the Jazzy definitions in
//! `ros2/common_interfaces`, `ros2/rcl_interfaces` and `ros2/geometry2`, and of
//! `foxglove_msgs` from `foxglove/schemas` (`ros_foxglove_msgs/ros2/*.msg`, 3.1.0, MIT)
//! (comments left out: readers only need the fields). A schema is the type's own text followed, for every type
//! it uses, by a line of 80 `=`, `MSG: pkg/Name` and that type's text — the layout
//! `ros2 bag record -s mcap` writes and `mcap-ros2-support`/Foxglove parse.

/// (full type name, definition text).
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "builtin_interfaces/msg/Duration",
        "int32 sec\nuint32 nanosec\n",
    ),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("std_msgs/msg/String", "string data\n"),
    ("std_msgs/msg/Bool", "bool data\n"),
    (
        "std_msgs/msg/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    ),
    (
        "std_msgs/msg/MultiArrayDimension",
        "string label\nuint32 size\nuint32 stride\n",
    ),
    (
        "std_msgs/msg/MultiArrayLayout",
        "MultiArrayDimension[] dim\nuint32 data_offset\n",
    ),
    (
        "std_msgs/msg/Float64MultiArray",
        "MultiArrayLayout layout\nfloat64[] data\n",
    ),
    (
        "geometry_msgs/msg/Vector3",
        "float64 x\nfloat64 y\nfloat64 z\n",
    ),
    (
        "geometry_msgs/msg/Point",
        "float64 x\nfloat64 y\nfloat64 z\n",
    ),
    (
        "geometry_msgs/msg/Quaternion",
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    ),
    (
        "geometry_msgs/msg/Pose",
        "Point position\nQuaternion orientation\n",
    ),
    (
        "geometry_msgs/msg/Twist",
        "Vector3 linear\nVector3 angular\n",
    ),
    (
        "geometry_msgs/msg/PoseWithCovariance",
        "Pose pose\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/msg/TwistWithCovariance",
        "Twist twist\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/msg/Transform",
        "Vector3 translation\nQuaternion rotation\n",
    ),
    (
        "geometry_msgs/msg/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    ),
    (
        "tf2_msgs/msg/TFMessage",
        "geometry_msgs/TransformStamped[] transforms\n",
    ),
    (
        "nav_msgs/msg/Odometry",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n\
         geometry_msgs/TwistWithCovariance twist\n",
    ),
    (
        "nav_msgs/msg/MapMetaData",
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\n\
         geometry_msgs/Pose origin\n",
    ),
    (
        "nav_msgs/msg/OccupancyGrid",
        "std_msgs/Header header\nMapMetaData info\nint8[] data\n",
    ),
    (
        "sensor_msgs/msg/Image",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n\
         uint32 step\nuint8[] data\n",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
    ),
    (
        "sensor_msgs/msg/RegionOfInterest",
        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
    ),
    (
        "sensor_msgs/msg/CameraInfo",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n\
         float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n\
         uint32 binning_y\nRegionOfInterest roi\n",
    ),
    (
        "sensor_msgs/msg/PointField",
        "uint8 INT8    = 1\nuint8 UINT8   = 2\nuint8 INT16   = 3\nuint8 UINT16  = 4\n\
         uint8 INT32   = 5\nuint8 UINT32  = 6\nuint8 FLOAT32 = 7\nuint8 FLOAT64 = 8\n\
         string name\nuint32 offset\nuint8 datatype\nuint32 count\n",
    ),
    (
        "sensor_msgs/msg/PointCloud2",
        "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n\
         bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n",
    ),
    (
        "trajectory_msgs/msg/JointTrajectoryPoint",
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\
         builtin_interfaces/Duration time_from_start\n",
    ),
    (
        "trajectory_msgs/msg/JointTrajectory",
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
    ),
    (
        "visualization_msgs/msg/UVCoordinate",
        "float32 u\nfloat32 v\n",
    ),
    (
        "visualization_msgs/msg/MeshFile",
        "string filename\nuint8[] data\n",
    ),
    (
        "visualization_msgs/msg/Marker",
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
         int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
         int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n\
         int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
         std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
         geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
         std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
         UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\n\
         bool mesh_use_embedded_materials\n",
    ),
    ("visualization_msgs/msg/MarkerArray", "Marker[] markers\n"),
    (
        "foxglove_msgs/msg/Color",
        "float64 r\nfloat64 g\nfloat64 b\nfloat64 a\n",
    ),
    (
        "foxglove_msgs/msg/KeyValuePair",
        "string key\nstring value\n",
    ),
    (
        "foxglove_msgs/msg/ArrowPrimitive",
        "geometry_msgs/Pose pose\nfloat64 shaft_length\nfloat64 shaft_diameter\n\
         float64 head_length\nfloat64 head_diameter\nfoxglove_msgs/Color color\n",
    ),
    (
        "foxglove_msgs/msg/CubePrimitive",
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color\n",
    ),
    (
        "foxglove_msgs/msg/SpherePrimitive",
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color\n",
    ),
    (
        "foxglove_msgs/msg/CylinderPrimitive",
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfloat64 bottom_scale\n\
         float64 top_scale\nfoxglove_msgs/Color color\n",
    ),
    (
        "foxglove_msgs/msg/LinePrimitive",
        "uint8 LINE_STRIP=0\nuint8 LINE_LOOP=1\nuint8 LINE_LIST=2\nuint8 type\n\
         geometry_msgs/Pose pose\nfloat64 thickness\nbool scale_invariant\n\
         geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n\
         uint32[] indices\n",
    ),
    (
        "foxglove_msgs/msg/TriangleListPrimitive",
        "geometry_msgs/Pose pose\ngeometry_msgs/Point[] points\nfoxglove_msgs/Color color\n\
         foxglove_msgs/Color[] colors\nuint32[] indices\n",
    ),
    (
        "foxglove_msgs/msg/TextPrimitive",
        "geometry_msgs/Pose pose\nbool billboard\nfloat64 font_size\nbool scale_invariant\n\
         foxglove_msgs/Color color\nstring text\n",
    ),
    (
        "foxglove_msgs/msg/ModelPrimitive",
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nfoxglove_msgs/Color color\n\
         bool override_color\nstring url\nstring media_type\nuint8[] data\n",
    ),
    (
        "foxglove_msgs/msg/SceneEntity",
        "builtin_interfaces/Time timestamp\nstring frame_id\nstring id\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\n\
         foxglove_msgs/KeyValuePair[] metadata\nfoxglove_msgs/ArrowPrimitive[] arrows\n\
         foxglove_msgs/CubePrimitive[] cubes\nfoxglove_msgs/SpherePrimitive[] spheres\n\
         foxglove_msgs/CylinderPrimitive[] cylinders\nfoxglove_msgs/LinePrimitive[] lines\n\
         foxglove_msgs/TriangleListPrimitive[] triangles\nfoxglove_msgs/TextPrimitive[] texts\n\
         foxglove_msgs/ModelPrimitive[] models\n",
    ),
    (
        "foxglove_msgs/msg/SceneEntityDeletion",
        "builtin_interfaces/Time timestamp\nuint8 MATCHING_ID=0\nuint8 ALL=1\nuint8 type\n\
         string id\n",
    ),
    (
        "foxglove_msgs/msg/SceneUpdate",
        "foxglove_msgs/SceneEntityDeletion[] deletions\nfoxglove_msgs/SceneEntity[] entities\n",
    ),
];

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// One field line of a definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldDef {
    /// Type as written, array suffix included (`float64[36]`, `Point`).
    pub type_text: String,
    /// Field name.
    pub name: String,
}

/// The definition text of a type (`pkg/msg/Name`), if we have it.
pub fn definition(type_name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == type_name)
        .map(|(_, d)| *d)
}

/// Every type with a definition here.
pub fn known_types() -> impl Iterator<Item = &'static str> {
    DEFINITIONS.iter().map(|(n, _)| *n)
}

/// The field lines (not constants) of a definition, in order.
pub fn fields(type_name: &str) -> Option<Vec<FieldDef>> {
    let text = definition(type_name)?;
    Some(parse_fields(text))
}

/// Parses field lines: `type name [default]`; comment, blank and constant lines are skipped.
pub fn parse_fields(text: &str) -> Vec<FieldDef> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .filter_map(|l| {
            let mut parts = l.split_whitespace();
            let type_text = parts.next()?;
            let name = parts.next()?;
            // Constants: `TYPE NAME=VALUE` or `TYPE NAME = VALUE`.
            if name.contains('=') || parts.next() == Some("=") {
                return None;
            }
            Some(FieldDef {
                type_text: type_text.to_string(),
                name: name.to_string(),
            })
        })
        .collect()
}

/// The full name a field type refers to, or None for primitives.
fn resolve(field_type: &str, package: &str) -> Option<String> {
    let base = field_type.split('[').next().unwrap_or(field_type);
    let base = base.split("<=").next().unwrap_or(base);
    if PRIMITIVES.contains(&base) {
        return None;
    }
    Some(match base.split_once('/') {
        Some((pkg, name)) => format!("{pkg}/msg/{}", name.rsplit('/').next().unwrap_or(name)),
        None => format!("{package}/msg/{base}"),
    })
}

/// Every type a type depends on, transitively, in order of first use (depth first, as
/// `ros2 bag` lists them).
pub fn dependencies(type_name: &str) -> Option<Vec<String>> {
    fn walk(name: &str, seen: &mut Vec<String>) -> Option<()> {
        let package = name.split('/').next().unwrap_or_default();
        for f in fields(name)? {
            if let Some(dep) = resolve(&f.type_text, package)
                && !seen.contains(&dep)
            {
                seen.push(dep.clone());
                walk(&dep, seen)?;
            }
        }
        Some(())
    }
    let mut seen = Vec::new();
    walk(type_name, &mut seen)?;
    Some(seen)
}

/// The `ros2msg` schema text for a type, with `MSG:` sections for its dependencies.
pub fn schema_text(type_name: &str) -> Option<String> {
    let mut out = definition(type_name)?.to_string();
    for dep in dependencies(type_name)? {
        out.push_str(&"=".repeat(80));
        out.push_str("\nMSG: ");
        out.push_str(&dep.replace("/msg/", "/"));
        out.push('\n');
        out.push_str(definition(&dep)?);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dependency_has_a_definition() {
        for t in known_types() {
            assert!(dependencies(t).is_some(), "{t} has an unknown dependency");
            assert!(schema_text(t).is_some(), "{t}");
        }
    }

    #[test]
    fn constants_and_defaults_are_not_fields() {
        let f = fields("sensor_msgs/msg/PointField").unwrap();
        assert_eq!(
            f.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(),
            ["name", "offset", "datatype", "count"]
        );
        let q = fields("geometry_msgs/msg/Quaternion").unwrap();
        assert_eq!(q.len(), 4);
        assert_eq!(q[3].name, "w");
    }

    #[test]
    fn scene_update_schema_lists_every_foxglove_type_once() {
        let s = schema_text("foxglove_msgs/msg/SceneUpdate").unwrap();
        let sections: Vec<&str> = s.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(
            sections,
            [
                "foxglove_msgs/SceneEntityDeletion",
                "builtin_interfaces/Time",
                "foxglove_msgs/SceneEntity",
                "builtin_interfaces/Duration",
                "foxglove_msgs/KeyValuePair",
                "foxglove_msgs/ArrowPrimitive",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "foxglove_msgs/Color",
                "foxglove_msgs/CubePrimitive",
                "geometry_msgs/Vector3",
                "foxglove_msgs/SpherePrimitive",
                "foxglove_msgs/CylinderPrimitive",
                "foxglove_msgs/LinePrimitive",
                "foxglove_msgs/TriangleListPrimitive",
                "foxglove_msgs/TextPrimitive",
                "foxglove_msgs/ModelPrimitive",
            ]
        );
    }

    #[test]
    fn odometry_schema_lists_dependencies_like_ros2_bag() {
        let s = schema_text("nav_msgs/msg/Odometry").unwrap();
        let sections: Vec<&str> = s.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(
            sections,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
            ]
        );
    }
}
