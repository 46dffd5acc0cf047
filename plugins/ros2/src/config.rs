//! Settings of the ROS 2 bridge (`[plugins.world] use = "ros2"` in a mission file):
//! node, domain, topic names with the ZED2 defaults, QoS per topic, pairing and safety.

use garvey_core::ecs::{CellState, FloorMap, OccupancyGrid};
use garvey_core::safety::HARD_MAX_WATCHDOG_S;
use garvey_maps::holes::{MAX_HOLE_M2, fill_small_holes};
use garvey_maps::live_map::segment_after;
use garvey_maps::{SegmentConfig, Segmentation, nav2, rooms_file};
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::net::Ipv4Addr;
use std::path::PathBuf;

/// The longest interval a setting in seconds may ask for (a day).
pub const MAX_INTERVAL_S: f64 = 86_400.0;
/// The slowest rate a setting in Hz may ask for (once a day).
pub const MIN_RATE_HZ: f64 = 1.0 / MAX_INTERVAL_S;

/// How the pan-tilt command is published.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PanTiltMessage {
    /// trajectory_msgs/JointTrajectory with one point.
    #[default]
    JointTrajectory,
    /// std_msgs/Float64MultiArray `[pan, tilt]`.
    Float64MultiArray,
}

/// Where the robot's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseSource {
    /// nav_msgs/Odometry on `topics.odom`.
    #[default]
    Odometry,
    /// A transform `tf_parent -> tf_child` on `/tf`.
    Tf,
}

/// Topic names. `~/` stands for `camera_prefix` (the ZED wrapper's node), so both ZED
/// name generations are the defaults: every name in a list is subscribed, and whichever
/// the camera publishes is used.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TopicNames {
    /// The camera node's namespace that `~/` expands to.
    pub camera_prefix: String,
    /// RGB images (bgra8, rgb8 or bgr8).
    pub rgb: Vec<String>,
    /// Depth registered to RGB (32FC1 metres, 16UC1/mono16 millimetres).
    pub depth: Vec<String>,
    /// camera_info of the RGB image.
    pub camera_info: Vec<String>,
    /// Odometry.
    pub odom: String,
    /// TF (when `pose_source = "tf"`).
    pub tf: String,
    /// Emergency stop (std_msgs/Bool: true latches, false releases).
    pub estop: String,
    /// Velocity command out.
    pub cmd_vel: String,
    /// Pan-tilt command out.
    pub pan_tilt: String,
    /// Objects and room beliefs out (visualization_msgs/MarkerArray).
    pub markers: String,
    /// JSON status out (std_msgs/String).
    pub status: String,
    /// The building's map in (nav_msgs/OccupancyGrid, when `map_topic = true`).
    pub map: String,
    /// Nav2's `NavigateToPose` action (with `navigate_to_pose = true`).
    pub navigate_to_pose: String,
    /// Nav2's velocity command in (geometry_msgs/Twist, with `navigate_to_pose = true`):
    /// remap the controller server's (or velocity smoother's) output here, so that garvey,
    /// the only publisher on `cmd_vel`, passes it on through its limits and stops.
    pub cmd_vel_nav: String,
}

impl Default for TopicNames {
    fn default() -> Self {
        Self {
            camera_prefix: "/zed/zed_node".into(),
            rgb: vec![
                "~/rgb/color/rect/image".into(),
                "~/rgb/image_rect_color".into(),
            ],
            depth: vec!["~/depth/depth_registered".into()],
            camera_info: vec![
                "~/rgb/color/rect/camera_info".into(),
                "~/rgb/camera_info".into(),
            ],
            odom: "/odom".into(),
            tf: "/tf".into(),
            estop: "/garvey/estop".into(),
            cmd_vel: "/cmd_vel".into(),
            pan_tilt: "/pan_tilt/joint_trajectory".into(),
            markers: "/garvey/markers".into(),
            status: "/garvey/status".into(),
            map: "/map".into(),
            navigate_to_pose: "/navigate_to_pose".into(),
            cmd_vel_nav: "/cmd_vel_nav".into(),
        }
    }
}

impl TopicNames {
    /// A name with `~/` expanded.
    pub fn expand(&self, name: &str) -> String {
        match name.strip_prefix("~/") {
            Some(rest) => format!("{}/{rest}", self.camera_prefix.trim_end_matches('/')),
            None => name.to_string(),
        }
    }
}

/// Reliability of a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReliabilityKind {
    /// Resent until acknowledged.
    Reliable,
    /// Sent once.
    BestEffort,
}

/// Durability of a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DurabilityKind {
    /// Only live samples.
    Volatile,
    /// Late joiners get the last samples.
    TransientLocal,
}

/// QoS of one topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TopicQos {
    /// Reliability.
    pub reliability: ReliabilityKind,
    /// Durability.
    pub durability: DurabilityKind,
    /// Keep-last depth.
    pub depth: usize,
}

impl Default for TopicQos {
    fn default() -> Self {
        // The ZED wrapper's default: reliable, volatile, keep last 10.
        Self {
            reliability: ReliabilityKind::Reliable,
            durability: DurabilityKind::Volatile,
            depth: 10,
        }
    }
}

impl TopicQos {
    /// The default of a topic key: the ZED wrapper's for every topic but `map`, which is
    /// reliable, transient-local, keep last 1, as nav2_map_server publishes it (a volatile
    /// reader would never get a map published before it started).
    pub fn default_for(key: &str) -> Self {
        match key {
            "map" => Self {
                reliability: ReliabilityKind::Reliable,
                durability: DurabilityKind::TransientLocal,
                depth: 1,
            },
            _ => Self::default(),
        }
    }

    /// As a ros2-client profile.
    pub fn profile(&self) -> QosProfile {
        let reliability = match self.reliability {
            ReliabilityKind::Reliable => Reliability::Reliable {
                when_full: WhenFull::Wait(std::time::Duration::from_millis(20)),
            },
            ReliabilityKind::BestEffort => Reliability::BestEffort,
        };
        let durability = match self.durability {
            DurabilityKind::Volatile => Durability::Volatile,
            DurabilityKind::TransientLocal => Durability::TransientLocal,
        };
        QosProfile::publisher_default()
            .reliability(reliability)
            .durability(durability)
            .history(History::KeepLast {
                depth: self.depth.max(1),
            })
    }
}

/// Every setting of the bridge.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Config {
    /// Node name.
    pub node_name: String,
    /// Node namespace.
    pub namespace: String,
    /// DDS domain id (ROS_DOMAIN_ID).
    pub domain_id: u16,
    /// Restrict DDS to these IPv4 interface addresses (e.g. `["127.0.0.1"]`); empty = all.
    pub networks: Vec<Ipv4Addr>,
    /// Topic names.
    pub topics: TopicNames,
    /// QoS per topic key (`rgb`, `depth`, `camera_info`, `odom`, `tf`, `estop`, `cmd_vel`,
    /// `pan_tilt`, `markers`, `status`); unlisted keys use the default.
    pub qos: BTreeMap<String, TopicQos>,
    /// Largest stamp difference between an RGB and a depth image of one frame, seconds.
    pub pair_tolerance_s: f64,
    /// Camera or odometry silent for longer than this stops the base, seconds.
    pub sensor_timeout_s: f64,
    /// With a value, the e-stop is a heartbeat: its publisher must send (`false`, or `true`
    /// to stop) at least this often, seconds, or the bridge stops the base as if it were
    /// pressed. Unset, only a `true` stops. At most the watchdog's ceiling (1 s).
    pub estop_heartbeat_s: Option<f64>,
    /// Where the pose comes from.
    pub pose_source: PoseSource,
    /// TF parent frame of the pose (`map` or `odom`).
    pub tf_parent: String,
    /// TF child frame of the pose.
    pub tf_child: String,
    /// Pan-tilt message type.
    pub pan_tilt_message: PanTiltMessage,
    /// Joint names for the JointTrajectory.
    pub pan_tilt_joints: [String; 2],
    /// Time to reach a pan-tilt target, seconds (JointTrajectory time_from_start).
    pub pan_tilt_move_s: f64,
    /// How often cmd_vel is repeated while the command does not change, Hz.
    pub cmd_vel_rate_hz: f64,
    /// How often markers and status are published, Hz.
    pub status_rate_hz: f64,
    /// At most one warning per kind of bad input per this many seconds.
    pub warn_interval_s: f64,
    /// Frames waiting for the main loop beyond this many are dropped (counted).
    pub frame_queue: usize,
    /// Where the pan-tilt unit holds the camera on base_link, metres.
    pub camera_mount_m: [f32; 3],
    /// Without a floor map from elsewhere, one open room of this half size is assumed,
    /// metres (20 covers a 40 x 40 m floor; every grid the planner keeps grows with its
    /// square).
    pub map_half_size_m: f32,
    /// The building's map as a Nav2 map file (the map_server YAML slam_toolbox or
    /// cartographer saved, with its PGM or PNG): garvey segments its rooms and doorways
    /// and plans on it. The pose must then be in its frame: `pose_source = "tf"` with
    /// `tf_parent = "map"`. Without one, an open room of `map_half_size_m`.
    pub map: Option<PathBuf>,
    /// Take the building's map from `topics.map` instead of a file: the map map_server
    /// (or slam_toolbox) publishes, transient-local, so the latched map arrives whenever
    /// the bridge starts. The search waits for it; garvey segments its rooms off the main
    /// loop. Like `map`, it needs the pose in the map frame. Later maps (slam_toolbox
    /// republishing as it maps) replace it, their rooms keeping the ids of the rooms they
    /// overlap most (`garvey_maps::stable::relabel`), so scene beliefs keep their evidence;
    /// while one is being segmented only the newest waiting one is kept.
    pub map_topic: bool,
    /// Rooms drawn by hand for `map` or `map_topic` (`[[room]] name, polygon`): they
    /// replace the segmentation.
    pub rooms: Option<PathBuf>,
    /// No map at all: build one from depth and the pose as the chair drives
    /// (`garvey_maps::mapping`, free along each ray, obstacles where a ray hits something
    /// at the chair's height), with the floor under the chair free. Every `map_update_s`
    /// the map so far is segmented off the main loop and replaces the floor map, its rooms
    /// keeping their ids; the search waits for the first. The pose may be odometry's: the
    /// map is made in its frame.
    pub map_from_depth: bool,
    /// How often a map built from depth replaces the floor map, seconds.
    pub map_update_s: f64,
    /// Drive routes with Nav2: a `NavigateToPose` client on `topics.navigate_to_pose` and
    /// Nav2's velocity taken from `topics.cmd_vel_nav`, for `[plugins.navigation]
    /// navigator = "nav2"`. The e-stop, a silent sensor, a stalled loop and a stop signal
    /// cancel the goal under way, as well as forcing zero on `cmd_vel`.
    pub navigate_to_pose: bool,
    /// The DDS mapping of ROS 2 services (the action's goal, cancel and result services):
    /// `enhanced` for rmw_fastrtps (ROS 2's default), `cyclone` for rmw_cyclonedds.
    pub service_mapping: ServiceMappingName,
}

/// How the action's services map onto DDS (ros2-client's `ServiceMapping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ServiceMappingName {
    /// rmw_fastrtps.
    #[default]
    Enhanced,
    /// rmw_cyclonedds.
    Cyclone,
}

impl ServiceMappingName {
    /// ros2-client's mapping.
    pub fn mapping(self) -> ros2_client::ServiceMapping {
        match self {
            Self::Enhanced => ros2_client::ServiceMapping::Enhanced,
            Self::Cyclone => ros2_client::ServiceMapping::Cyclone,
        }
    }
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            node_name: "garvey".into(),
            namespace: "/".into(),
            domain_id: 0,
            networks: Vec::new(),
            topics: TopicNames::default(),
            qos: BTreeMap::new(),
            pair_tolerance_s: 0.02,
            sensor_timeout_s: 0.5,
            estop_heartbeat_s: None,
            pose_source: PoseSource::Odometry,
            tf_parent: "odom".into(),
            tf_child: "base_link".into(),
            pan_tilt_message: PanTiltMessage::JointTrajectory,
            pan_tilt_joints: ["pan_joint".into(), "tilt_joint".into()],
            pan_tilt_move_s: 0.5,
            cmd_vel_rate_hz: 20.0,
            status_rate_hz: 2.0,
            warn_interval_s: 5.0,
            frame_queue: 4,
            camera_mount_m: [0.3, 0.0, 1.2],
            map_half_size_m: 20.0,
            map: None,
            map_topic: false,
            rooms: None,
            map_from_depth: false,
            map_update_s: 2.0,
            navigate_to_pose: false,
            service_mapping: ServiceMappingName::Enhanced,
        }
    }
}

/// QoS keys a config may name.
pub const QOS_KEYS: &[&str] = &[
    "rgb",
    "depth",
    "camera_info",
    "odom",
    "tf",
    "estop",
    "cmd_vel",
    "pan_tilt",
    "markers",
    "status",
    "map",
    "cmd_vel_nav",
];

impl Ros2Config {
    /// The floor map `map` (and `rooms`) give: the grid as map_server reads it, with the
    /// rooms garvey segments in it or those of the rooms file; `None` without `map`. The
    /// error names the field and the file.
    pub fn floor_map(&self) -> Result<Option<FloorMap>, String> {
        let Some(path) = &self.map else {
            if self.rooms.is_some() && !self.map_topic {
                return Err(
                    "rooms: a rooms file needs a `map` (or `map_topic`) to lay its rooms on".into(),
                );
            }
            return Ok(None);
        };
        let mut grid = nav2::load_map(path).map_err(|e| format!("map: {e}"))?;
        fill_small_holes(&mut grid, MAX_HOLE_M2);
        self.floor_map_of(grid, &path.display().to_string())
            .map(Some)
            .map_err(|e| format!("map: {e}"))
    }

    /// A floor map of `grid` (from the file or `/map`, named by `source`): its rooms from
    /// the rooms file, or segmented. Refused when it has no free cell or no room.
    pub fn floor_map_of(&self, grid: OccupancyGrid, source: &str) -> Result<FloorMap, String> {
        self.floor_map_after(grid, source, None).map(|(map, _)| map)
    }

    /// [`Ros2Config::floor_map_of`] for a map that replaces an earlier one: segmented
    /// rooms take the ids of `previous`'s rooms they overlap most (a rooms file's rooms
    /// are the same every time). Returns the segmentation too, for the next update.
    pub fn floor_map_after(
        &self,
        grid: OccupancyGrid,
        source: &str,
        previous: Option<&Segmentation>,
    ) -> Result<(FloorMap, Option<Segmentation>), String> {
        let Some(file) = &self.rooms else {
            return segment_after(grid, &SegmentConfig::default(), previous, source)
                .map(|(map, segmentation)| (map, Some(segmentation)));
        };
        if !grid.cells.contains(&CellState::Free) {
            return Err(format!(
                "{source}: the map has no free cell, so the chair has nowhere to drive"
            ));
        }
        let drawn = rooms_file::load_rooms(file).map_err(|e| format!("rooms: {e}"))?;
        let rooms = rooms_file::apply(&grid, &drawn);
        if rooms.rooms.is_empty() {
            return Err(format!(
                "{source}: no room found in its free space (is the map all unknown?)"
            ));
        }
        Ok((FloorMap { grid, rooms }, None))
    }

    /// QoS of a topic key: as configured, or its default (`TopicQos::default_for`).
    pub fn qos_of(&self, key: &str) -> QosProfile {
        self.qos
            .get(key)
            .copied()
            .unwrap_or_else(|| TopicQos::default_for(key))
            .profile()
    }

    /// Checks numbers and names; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.map_from_depth && (self.map.is_some() || self.map_topic || self.rooms.is_some()) {
            return Err(
                "map_from_depth: a map built from depth replaces `map`, `map_topic` and `rooms`; set one"
                    .into(),
            );
        }
        if !(self.map_update_s.is_finite() && (0.1..=MAX_INTERVAL_S).contains(&self.map_update_s)) {
            return Err(format!(
                "map_update_s: must be within 0.1 s..{MAX_INTERVAL_S} s, got {}",
                self.map_update_s
            ));
        }
        if self.map.is_some() && self.map_topic {
            return Err(
                "map_topic: the map comes either from the file `map` or from the topic; set one"
                    .into(),
            );
        }
        if (self.map.is_some() || self.map_topic)
            && !(self.pose_source == PoseSource::Tf
                && self.tf_parent.trim_start_matches('/') == "map")
        {
            return Err(
                "map: a map needs the pose in its frame: set pose_source = \"tf\" and tf_parent = \"map\" (AMCL's map -> odom -> base_link)"
                    .into(),
            );
        }
        let positive = [
            ("pair_tolerance_s", self.pair_tolerance_s),
            ("sensor_timeout_s", self.sensor_timeout_s),
            ("cmd_vel_rate_hz", self.cmd_vel_rate_hz),
            ("status_rate_hz", self.status_rate_hz),
            ("warn_interval_s", self.warn_interval_s),
            ("pan_tilt_move_s", self.pan_tilt_move_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number, got {v}"));
            }
        }
        // Upper ends: each becomes a Duration (which panics past ~5e11 years) or a period
        // (1 / rate); these bounds are far past any sensible setting.
        for (name, v, max) in [
            ("pair_tolerance_s", self.pair_tolerance_s, MAX_INTERVAL_S),
            ("warn_interval_s", self.warn_interval_s, MAX_INTERVAL_S),
            ("pan_tilt_move_s", self.pan_tilt_move_s, MAX_INTERVAL_S),
        ] {
            if v > max {
                return Err(format!("{name}: {v} s is above the limit of {max} s"));
            }
        }
        for (name, v) in [
            ("cmd_vel_rate_hz", self.cmd_vel_rate_hz),
            ("status_rate_hz", self.status_rate_hz),
        ] {
            if v < MIN_RATE_HZ {
                return Err(format!(
                    "{name}: {v} Hz is below the limit of {MIN_RATE_HZ} Hz"
                ));
            }
        }
        if !(self.map_half_size_m.is_finite()
            && self.map_half_size_m > 0.0
            && self.map_half_size_m <= FloorMap::MAX_OPEN_HALF_SIZE_M)
        {
            return Err(format!(
                "map_half_size_m: must be within 0..{} m (the open map's grid grows with its square), got {}",
                FloorMap::MAX_OPEN_HALF_SIZE_M,
                self.map_half_size_m
            ));
        }
        // The bridge's own watchdog: longer would let the base drive blind for as long.
        if self.sensor_timeout_s > HARD_MAX_WATCHDOG_S {
            return Err(format!(
                "sensor_timeout_s: {} is above the hard ceiling of {HARD_MAX_WATCHDOG_S} s",
                self.sensor_timeout_s
            ));
        }
        if let Some(h) = self.estop_heartbeat_s
            && !(h.is_finite() && h > 0.0 && h <= HARD_MAX_WATCHDOG_S)
        {
            return Err(format!(
                "estop_heartbeat_s: must be a positive number of seconds up to the hard ceiling of {HARD_MAX_WATCHDOG_S} s, got {h}"
            ));
        }
        for key in self.qos.keys() {
            if !QOS_KEYS.contains(&key.as_str()) {
                return Err(format!(
                    "qos.{key}: unknown topic key (known: {})",
                    QOS_KEYS.join(", ")
                ));
            }
        }
        let t = &self.topics;
        for (field, list) in [
            ("rgb", &t.rgb),
            ("depth", &t.depth),
            ("camera_info", &t.camera_info),
        ] {
            if list.is_empty() {
                return Err(format!("topics.{field} needs at least one topic name"));
            }
        }
        for name in t.rgb.iter().chain(&t.depth).chain(&t.camera_info).chain([
            &t.odom,
            &t.tf,
            &t.estop,
            &t.cmd_vel,
            &t.pan_tilt,
            &t.markers,
            &t.status,
            &t.map,
        ]) {
            let full = t.expand(name);
            ros2_client::Name::parse(&full).map_err(|e| {
                format!("topic `{name}` (= `{full}`) is not a valid ROS name: {e:?}")
            })?;
        }
        ros2_client::NodeName::new(&self.namespace, &self.node_name)
            .map_err(|e| format!("node `{}` in `{}`: {e:?}", self.node_name, self.namespace))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_map(dir: &std::path::Path) -> Ros2Config {
        let yaml = dir.join("home.yaml");
        nav2::save_map(&garvey_core::testing::two_rooms(), &yaml).unwrap();
        Ros2Config {
            map: Some(yaml),
            pose_source: PoseSource::Tf,
            tf_parent: "map".into(),
            ..Ros2Config::default()
        }
    }

    #[test]
    fn a_nav2_map_gives_the_floor_map_with_its_rooms() {
        let dir = tempfile::tempdir().unwrap();
        let c = with_map(dir.path());
        c.validate().unwrap();
        let map = c.floor_map().unwrap().expect("a map");
        assert_eq!(map.rooms.rooms.len(), 2);
        assert_eq!(map.rooms.doorways.len(), 1);
        assert!(Ros2Config::default().floor_map().unwrap().is_none());
    }

    #[test]
    fn a_map_needs_the_pose_in_the_map_frame_and_bad_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let odometry = Ros2Config {
            pose_source: PoseSource::Odometry,
            ..with_map(dir.path())
        };
        assert!(
            odometry
                .validate()
                .unwrap_err()
                .contains("tf_parent = \"map\"")
        );
        let missing = Ros2Config {
            map: Some(dir.path().join("nowhere.yaml")),
            ..with_map(dir.path())
        };
        let e = missing.floor_map().unwrap_err();
        assert!(e.starts_with("map: ") && e.contains("nowhere.yaml"), "{e}");
        let rooms_alone = Ros2Config {
            rooms: Some(dir.path().join("rooms.toml")),
            ..Ros2Config::default()
        };
        assert!(rooms_alone.floor_map().unwrap_err().starts_with("rooms: "));
    }

    #[test]
    fn defaults_are_the_zed2_names_of_both_generations() {
        let c = Ros2Config::default();
        let rgb: Vec<String> = c.topics.rgb.iter().map(|n| c.topics.expand(n)).collect();
        assert_eq!(
            rgb,
            [
                "/zed/zed_node/rgb/color/rect/image",
                "/zed/zed_node/rgb/image_rect_color"
            ]
        );
        assert_eq!(c.topics.expand("/odom"), "/odom");
        c.validate().unwrap();
    }

    #[test]
    fn bad_settings_name_the_field() {
        let c = Ros2Config {
            sensor_timeout_s: 0.0,
            ..Ros2Config::default()
        };
        assert!(c.validate().unwrap_err().contains("sensor_timeout_s"));
        let c = Ros2Config {
            sensor_timeout_s: 1e6,
            ..Ros2Config::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .contains("sensor_timeout_s: 1000000 is above")
        );
        for (c, want) in [
            (
                Ros2Config {
                    warn_interval_s: 1e6,
                    ..Ros2Config::default()
                },
                "warn_interval_s: 1000000 s is above",
            ),
            (
                Ros2Config {
                    cmd_vel_rate_hz: 1e-6,
                    ..Ros2Config::default()
                },
                "cmd_vel_rate_hz: 0.000001 Hz is below",
            ),
            (
                Ros2Config {
                    map_half_size_m: 1e9,
                    ..Ros2Config::default()
                },
                "map_half_size_m: must be within",
            ),
            (
                Ros2Config {
                    map_half_size_m: f32::NAN,
                    ..Ros2Config::default()
                },
                "map_half_size_m: must be within",
            ),
            (
                Ros2Config {
                    estop_heartbeat_s: Some(5.0),
                    ..Ros2Config::default()
                },
                "estop_heartbeat_s: must be a positive number of seconds up to the hard ceiling of 1 s, got 5",
            ),
            (
                Ros2Config {
                    estop_heartbeat_s: Some(0.0),
                    ..Ros2Config::default()
                },
                "estop_heartbeat_s: must be",
            ),
        ] {
            let e = c.validate().unwrap_err();
            assert!(e.starts_with(want), "{e}");
        }
        let mut c = Ros2Config::default();
        c.qos.insert("rbg".into(), TopicQos::default());
        assert!(c.validate().unwrap_err().contains("qos.rbg"));
        let mut c = Ros2Config::default();
        c.topics.cmd_vel = "/bad//name".into();
        assert!(c.validate().unwrap_err().contains("/bad//name"));
        let e = toml::from_str::<Ros2Config>("domain_idd = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("domain_idd"), "{e}");
    }
}
