//! [`Ros2Plugin`]: the bridge as garvey's `Sense` provider and `Act` consumer.
//!
//! `Sense` moves the oldest waiting frame into `LatestFrame` (with `FrameCaptured`), the
//! newest pose into the robot's `RobotPose`, sensor freshness into the governor's
//! `SensorHeartbeat`, and the e-stop (pressed, or its heartbeat silent) into
//! `EmergencyStop`; it also drives `MissionClock` from the wall clock (`external = true`),
//! and ends the mission as `Aborted` if the bridge's I/O thread has died. Just before the governor, `Act` tells it
//! whether the bridge is forcing zero (`ActuatorStopped`); after it, `Act` hands the governor's `SafeDriveCommand`
//! — never a planner's request — to the bridge, with pan-tilt targets, markers and the
//! JSON status.

use crate::bridge::{Bridge, BridgeError, Shared};
use crate::config::Ros2Config;
use bevy_ecs::prelude::*;
use garvey_core::app::ActuatorFeedbackSet;
use garvey_core::ecs::{
    BaseVelocity, DetectedObject, FrameCaptured, LatestFrame, MissionClock, MissionEnded,
    MissionOutcome, MissionStatus, PanTiltState, RgbdFrame, Robot, RobotPose, Room, SceneBelief,
    ViewRequest,
};
use garvey_core::ecs::{
    ExternalNavGoal, ExternalNavProgress, ExternalVelocity, FloorMap, MapOrigin,
};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::mission::ActiveMission;
use garvey_core::safety::{
    ActuatorStopped, EmergencyStop, RequireOdometry, SafeDriveCommand, SafetyLimits,
    SensorHeartbeat,
};
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, CoreError, Plugin, PluginRegistry, Stage};
use garvey_maps::Segmentation;
use garvey_maps::holes::{MAX_HOLE_M2, fill_small_holes};
use garvey_maps::live_map::LiveMap;
use garvey_maps::mapping::MappingConfig;
use garvey_ros_msgs::msgs::Time;
use garvey_ros_msgs::scene;
use garvey_ros_msgs::scene::world_views;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The running bridge, as a world resource.
#[derive(Resource)]
pub struct BridgeLink {
    /// Shared with the bridge's threads.
    pub shared: Arc<Shared>,
    /// Keeps the bridge alive; dropping the App stops it.
    _bridge: Arc<Mutex<Bridge>>,
    config: Ros2Config,
    last_status: Option<Instant>,
    last_frame_stamp_s: Option<f64>,
    /// A `/map` being segmented off the main loop (with `map_topic`).
    map_job: Option<std::thread::JoinHandle<MapJobResult>>,
    /// The segmentation of the map in the world, whose room ids the next one keeps.
    segmentation: Option<Segmentation>,
    /// Whether a map from `/map` (or built from depth) is in the world.
    map_taken: bool,
    /// The map being built from depth (`map_from_depth`).
    live_map: Option<LiveMap>,
}

/// What segmenting a `/map` gives: the floor map and its segmentation (none with a rooms
/// file).
type MapJobResult = Result<(FloorMap, Option<Segmentation>), String>;

impl BridgeLink {
    /// Mission seconds of an instant (since the bridge started).
    pub fn mission_s(&self, t: Instant) -> f64 {
        t.saturating_duration_since(self.shared.start).as_secs_f64()
    }

    /// Blocks until a frame is waiting or `timeout` passes; true if one is.
    pub fn wait_for_frame(&self, timeout: Duration) -> bool {
        self.shared.wait_for_frame(timeout)
    }

    /// The bridge's settings.
    pub fn config(&self) -> &Ros2Config {
        &self.config
    }
}

/// The `Aborted` reason when the bridge's I/O thread has died; `garvey ros2` then publishes
/// zero from a fresh node and exits non-zero.
pub const IO_THREAD_DIED: &str =
    "the ROS 2 bridge's I/O thread died: nothing publishes cmd_vel any more";

/// The ROS 2 bridge plugin.
pub struct Ros2Plugin {
    config: Ros2Config,
    /// The floor map `config.map` gave, read and segmented when the plugin was made.
    map: Option<FloorMap>,
}

impl Ros2Plugin {
    /// The name in mission files (`[plugins.world] use = "ros2"`).
    pub const NAME: &'static str = "ros2";
    /// The role it fills.
    pub const ROLE: &'static str = "world";

    /// A bridge with these settings (the map file, if any, is not read: see
    /// [`Ros2Config::floor_map`]).
    pub fn new(config: Ros2Config) -> Self {
        Self { config, map: None }
    }
}

/// Registers `bridge = "ros2"`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register(Ros2Plugin::ROLE, Ros2Plugin::NAME, |s| {
        let config: Ros2Config = s.parse()?;
        let invalid = |message| CoreError::Invalid {
            origin: format!("{} [plugins.{}]", s.origin, s.role),
            message,
        };
        config.validate().map_err(invalid)?;
        let map = config.floor_map().map_err(invalid)?;
        Ok(Box::new(Ros2Plugin { config, map }))
    });
}

impl Plugin for Ros2Plugin {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let limits = app
            .world
            .get_resource::<SafetyLimits>()
            .copied()
            .unwrap_or_default();
        let bridge =
            Bridge::start(&self.config, &limits).map_err(|e: BridgeError| CoreError::Plugin {
                plugin: Self::NAME.into(),
                message: e.to_string(),
            })?;
        let link = BridgeLink {
            shared: bridge.shared.clone(),
            _bridge: Arc::new(Mutex::new(bridge)),
            config: self.config.clone(),
            last_status: None,
            last_frame_stamp_s: None,
            map_job: None,
            segmentation: None,
            map_taken: false,
            live_map: self
                .config
                .map_from_depth
                .then(|| LiveMap::new(MappingConfig::default(), self.config.map_update_s)),
        };
        // The robot entity and, unless some other plugin brings a floor plan, one open room.
        let pan_tilt_limits = app
            .world
            .get_resource::<ActiveMission>()
            .map(|m| m.file.robot.pan_tilt)
            .unwrap_or_default();
        let [x, y, z] = self.config.camera_mount_m;
        app.world.spawn((
            Robot {
                mount: CameraMount {
                    position: glam::Vec3::new(x, y, z),
                },
                pan_tilt_limits,
            },
            RobotPose::default(),
            BaseVelocity::default(),
            PanTiltState::default(),
        ));
        match &self.map {
            Some(map) => {
                tracing::info!(
                    rooms = map.rooms.rooms.len(),
                    doorways = map.rooms.doorways.len(),
                    "floor map from {}",
                    self.config
                        .map
                        .as_deref()
                        .unwrap_or(std::path::Path::new("?"))
                        .display()
                );
                let rooms = if self.config.rooms.is_some() {
                    "rooms from the rooms file"
                } else {
                    "rooms segmented by garvey"
                };
                app.insert_resource(map.clone()).insert_resource(MapOrigin {
                    description: format!(
                        "Nav2 map {}, {rooms}",
                        self.config
                            .map
                            .as_deref()
                            .unwrap_or(std::path::Path::new("?"))
                            .display()
                    ),
                    simulator_truth: false,
                    grows: false,
                });
            }
            // The search waits for the map `/map` brings (`ros2_map_system`).
            None if self.config.map_topic => {
                tracing::info!("waiting for the map on {}", self.config.topics.map);
            }
            None if self.config.map_from_depth => {
                tracing::info!("no map: building one from depth as the chair drives");
            }
            None if !app.world.contains_resource::<FloorMap>() => {
                app.insert_resource(FloorMap::open(self.config.map_half_size_m))
                    .insert_resource(MapOrigin {
                        description: "no map: one open room".into(),
                        simulator_truth: false,
                        grows: false,
                    });
            }
            None => {}
        }
        {
            let mut clock = app.world.resource_mut::<MissionClock>();
            clock.external = true;
            clock.time_s = 0.0;
        }
        app.insert_resource(link)
            .insert_resource(RequireOdometry(true))
            .add_systems(Stage::Sense, (ros2_sense_system, ros2_map_system).chain())
            .add_systems_in_set(ActuatorFeedbackSet, ros2_forced_stop_system)
            .add_systems(Stage::Act, ros2_act_system);
        Ok(())
    }
}

type RobotQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Robot,
        &'static mut RobotPose,
        Option<&'static mut BaseVelocity>,
        Option<&'static PanTiltState>,
    ),
>;

/// Sense: frame, pose, heartbeat, e-stop and the clock from the bridge.
#[allow(clippy::too_many_arguments)]
pub fn ros2_sense_system(
    mut link: ResMut<BridgeLink>,
    mut clock: ResMut<MissionClock>,
    mut latest: ResMut<LatestFrame>,
    mut captured: MessageWriter<FrameCaptured>,
    mut heartbeat: ResMut<SensorHeartbeat>,
    mut estop: ResMut<EmergencyStop>,
    mut robots: RobotQuery,
    mut commands: Commands,
    (mut status, mut ended): (ResMut<MissionStatus>, MessageWriter<MissionEnded>),
    nav2: (
        Option<ResMut<ExternalNavProgress>>,
        Option<ResMut<ExternalVelocity>>,
    ),
) {
    let now = Instant::now();
    let now_s = link.mission_s(now);
    clock.dt_s = (now_s - clock.time_s).max(0.0);
    clock.time_s = now_s;
    if link.shared.io_dead() && status.outcome.is_none() {
        let outcome = MissionOutcome::Aborted {
            reason: IO_THREAD_DIED.into(),
        };
        tracing::error!(?outcome, "mission ended");
        status.outcome = Some(outcome.clone());
        ended.write(MissionEnded { outcome });
    }
    let (frame, pose, last_camera, last_odometry, estop_latched, nav2_progress, nav2_velocity) = {
        let mut inbox = link.shared.lock_inbox();
        (
            inbox.frames.pop_front(),
            inbox.pose,
            inbox.last_camera,
            inbox.last_odometry,
            inbox.estop || inbox.estop_heartbeat_silent,
            inbox.nav2,
            inbox.nav2_velocity,
        )
    };
    // Nav2's word on its goal and its velocity, for the navigation plugin (`nav2`).
    let (progress_out, velocity_out) = nav2;
    if let (Some(mut out), Some(p)) = (progress_out, nav2_progress) {
        *out = p;
    }
    if let (Some(mut out), Some(((linear_mps, angular_rps), t))) = (velocity_out, nav2_velocity) {
        *out = ExternalVelocity {
            linear_mps,
            angular_rps,
            stamp_s: link.mission_s(t),
        };
    }
    heartbeat.camera_s = last_camera.map(|t| link.mission_s(t));
    heartbeat.odometry_s = last_odometry.map(|t| link.mission_s(t));
    estop.0 = estop_latched;

    let Some(mut robot) = robots.iter_mut().next() else {
        // No robot entity yet (a real robot has no simulator to spawn one): make it.
        commands.spawn((
            Robot::default(),
            RobotPose(pose.map(|p| p.pose).unwrap_or_default()),
            BaseVelocity::default(),
            PanTiltState::default(),
        ));
        return;
    };
    if let Some(p) = pose {
        robot.1.0 = p.pose;
        if let Some(v) = robot.2.as_mut() {
            v.linear_mps = p.velocity.0;
            v.angular_rps = p.velocity.1;
        }
    }
    if let Some(rf) = frame {
        let (pan, tilt) = robot.3.map(|s| (s.pan_rad, s.tilt_rad)).unwrap_or_default();
        // ROS stamps to mission time; a camera on another clock falls back to receive time.
        let received_s = link.mission_s(rf.received);
        let mut stamp_s = rf.frame.stamp_s - link.shared.epoch_s;
        if !(stamp_s.is_finite() && (stamp_s - received_s).abs() < 5.0) {
            stamp_s = received_s;
        }
        if link.last_frame_stamp_s.is_some_and(|t| stamp_s <= t) {
            stamp_s = received_s.max(link.last_frame_stamp_s.unwrap_or(0.0) + 1e-6);
        }
        link.last_frame_stamp_s = Some(stamp_s);
        let frames = CameraFrames::new(robot.1.0, &robot.0.mount, pan, tilt);
        latest.0 = Some(RgbdFrame {
            stamp_s,
            intrinsics: rf.frame.intrinsics,
            frames,
            rgb: rf.frame.rgb,
            depth_m: rf.frame.depth_m,
        });
        captured.write(FrameCaptured { stamp_s });
    }
}

/// Sense, after the bridge's data: each `/map` is segmented on a thread of its own (a large
/// map takes seconds, and the main loop must keep ticking), then becomes the world's
/// `FloorMap`; the search and the scene plugins start from the first and take every later
/// one as an update (slam_toolbox republishes as it maps). An update's rooms keep the ids
/// of the rooms they overlap most. While one is being segmented, only the newest map
/// waits (the bridge keeps the latest). A map that yields no room is reported, and the
/// next one waited for.
pub fn ros2_map_system(
    mut link: ResMut<BridgeLink>,
    mut commands: Commands,
    (latest, clock): (Res<LatestFrame>, Res<MissionClock>),
    robots: Query<&RobotPose, With<Robot>>,
) {
    if let Some(f) = &latest.0 {
        let pose = robots.iter().next().map(|p| p.0);
        map_from_depth(&mut link, f, pose, clock.time_s);
    }
    if link.map_job.as_ref().is_some_and(|j| j.is_finished())
        && let Some(job) = link.map_job.take()
    {
        match job.join() {
            Ok(Ok((map, segmentation))) => take_map(&mut link, &mut commands, map, segmentation),
            Ok(Err(e)) => tracing::error!("{e}; waiting for the next map"),
            Err(_) => tracing::error!("segmenting the map panicked; waiting for the next map"),
        }
    }
    if link.map_job.is_some() {
        return;
    }
    let (mut grid, source, whole) = match link.live_map.as_mut() {
        Some(live) => match live.take_due(clock.time_s) {
            Some(grid) => (grid, "the map built from depth".to_string(), false),
            None => return,
        },
        None => match link.shared.lock_inbox().map.take() {
            Some(grid) => (grid, link.config.topics.map.clone(), true),
            None => return,
        },
    };
    let config = link.config.clone();
    let previous = link.segmentation.clone();
    link.map_job = Some(std::thread::spawn(move || {
        if whole {
            // A map handed over whole: its unknown specks are floor (`garvey_maps::holes`).
            fill_small_holes(&mut grid, MAX_HOLE_M2);
        }
        config.floor_map_after(grid, &source, previous.as_ref())
    }));
}

/// `map_from_depth`: folds a new frame into the map being built. A frame the mapper
/// refuses (bad intrinsics, a pose gone wrong) is skipped and reported.
fn map_from_depth(link: &mut BridgeLink, frame: &RgbdFrame, pose: Option<Pose2>, now_s: f64) {
    let Some(live) = link.live_map.as_mut() else {
        return;
    };
    if let Err(e) = live.fold(frame, pose) {
        tracing::warn!(
            t = now_s,
            "a frame not folded into the map built from depth: {e}"
        );
    }
}

/// A segmented `/map` into the world: the first as the floor map, later ones replacing it.
fn take_map(
    link: &mut BridgeLink,
    commands: &mut Commands,
    map: FloorMap,
    segmentation: Option<Segmentation>,
) {
    let update = link.map_taken;
    let built = link.live_map.is_some();
    tracing::info!(
        rooms = map.rooms.rooms.len(),
        doorways = map.rooms.doorways.len(),
        "{} from {}",
        if update {
            "floor map update"
        } else {
            "floor map"
        },
        link.config.topics.map
    );
    if update {
        link.shared.lock_inbox().counters.map_updates_applied += 1;
    }
    let description = if built {
        "a map built from depth by garvey, rooms segmented by garvey".to_string()
    } else {
        format!(
            "ROS 2 {}, {}",
            link.config.topics.map,
            if link.config.rooms.is_some() {
                "rooms from the rooms file"
            } else {
                "rooms segmented by garvey"
            }
        )
    };
    commands.insert_resource(MapOrigin {
        description,
        simulator_truth: false,
        grows: built,
    });
    commands.insert_resource(map);
    link.segmentation = segmentation;
    link.map_taken = true;
}

/// Act, just before the governor: whether the I/O thread is forcing zero (main loop silent
/// past `sensor_timeout_s`, e-stop, silent sensors), so the governor ramps up from rest and
/// not from a command the base never got. Read here rather than in `Sense` because a stall
/// of this tick (ONNX in `Perceive`) comes after `Sense`.
pub fn ros2_forced_stop_system(link: Res<BridgeLink>, mut stopped: ResMut<ActuatorStopped>) {
    stopped.0 = link.shared.lock_inbox().forced_stop.is_some();
}

/// Act: the governor's command, pan-tilt, markers and status to the bridge.
#[allow(clippy::too_many_arguments)]
pub fn ros2_act_system(
    mut link: ResMut<BridgeLink>,
    command: Res<SafeDriveCommand>,
    mut views: MessageReader<ViewRequest>,
    mut pan_tilt: Query<(&Robot, &mut PanTiltState)>,
    objects: Query<&DetectedObject>,
    rooms: Query<(&Room, &SceneBelief)>,
    taxonomy: Res<Taxonomy>,
    clock: Res<MissionClock>,
    nav_goal: Option<Res<ExternalNavGoal>>,
) {
    let now = Instant::now();
    let view = views.read().last().copied();
    let mut target = None;
    if let Some(v) = view
        && let Some((robot, mut state)) = pan_tilt.iter_mut().next()
    {
        let (pan, tilt) = robot.pan_tilt_limits.clamp(v.pan_rad, v.tilt_rad);
        // Without joint feedback the commanded position is taken as reached.
        state.pan_rad = pan;
        state.tilt_rad = tilt;
        target = Some((pan, tilt));
    }
    let status_due = link
        .last_status
        .is_none_or(|t| now.duration_since(t).as_secs_f64() >= 1.0 / link.config.status_rate_hz);
    let (markers, status) = if status_due {
        link.last_status = Some(now);
        let (objects, rooms) = world_views(
            &taxonomy,
            objects.iter().cloned(),
            rooms.iter().map(|(r, b)| (r.clone(), b.clone())),
        );
        let stamp = Time::from_secs_f64(link.shared.epoch_s + clock.time_s);
        let markers = scene::marker_array(stamp, "map", &objects, &rooms);
        let (counters, forced) = {
            let inbox = link.shared.lock_inbox();
            (inbox.counters.clone(), inbox.forced_stop)
        };
        let status = serde_json::json!({
            "t": clock.time_s,
            "tick": clock.tick,
            "cmd": [command.linear_mps(), command.angular_rps()],
            "governor_stop": command.stop_reason(),
            "bridge_stop": forced,
            "objects": objects.len(),
            "rooms": rooms.iter().map(|r| serde_json::json!({
                "room": r.room,
                "top": r.top.first().map(|t| &t.0),
                "p": r.top.first().map(|t| t.1),
            })).collect::<Vec<_>>(),
            "frames": counters.frames,
            "dropped": counters.frames_dropped_queue,
            "images_stale": counters.images_stale,
            "bad_input": counters.bad_input,
        });
        (Some(markers), Some(status.to_string()))
    } else {
        (None, None)
    };
    let mut out = link.shared.lock_outbox();
    out.command = Some(((command.linear_mps(), command.angular_rps()), now));
    out.nav_goal = nav_goal.and_then(|g| g.goal);
    if target.is_some() {
        out.pan_tilt = target;
    }
    if markers.is_some() {
        out.markers = markers;
    }
    if status.is_some() {
        out.status = status;
    }
}
