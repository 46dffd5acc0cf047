//! [`SimPlugin`]: the simulator as garvey-core's world provider. In `Sense` it delivers
//! the robot's pose and, at the camera rate, a rendered RGB-D frame; in `Act` it executes
//! the governor's [`SafeDriveCommand`] (never a raw `DriveRequest`) and the latest
//! [`ViewRequest`] by stepping the physics in fixed sub-steps.
//!
//! Ground truth is core's [`WorldTruth`] resource (the building as it really is and the
//! truth of the latest frame), so an oracle detector and reports read it without the
//! simulator. The generator's options (`clutter`, `target_scene`, `closed_scenes`) are this
//! plugin's settings: `world = { use = "sim", clutter = 3.0 }`.
//!
//! Scripted events of the mission: a `camera_dropout` delivers no frames while active (the
//! watchdog then stops the base), an `emergency_stop` latches [`EmergencyStop`] while
//! active and releases it afterwards.

use crate::camera::{RayScene, RenderSettings, RenderedFrame};
use crate::generate::{BuildingSpec, StartPlace, TargetPlacement, TargetScene, generate};
use crate::ground_truth::{TruthSettings, frame_truth_with};
use crate::map_source::{MapSource, robot_floor_map};
use crate::physics::{PanTiltUnit, SimPhysics, WheelchairConfig};
use crate::unmapped::{UnmappedObstacle, with_unmapped};
use crate::world::SimWorld;
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    BaseVelocity, CameraIntrinsics, FloorMap, FrameCaptured, LatestFrame, MissionClock,
    MissionStatus, PanTiltState, Robot, RobotPose, ViewRequest, WorldTruth,
};
use garvey_core::frames::CameraFrames;
use garvey_core::mission::{ActiveMission, CameraSection, MissionEvent};
use garvey_core::plugin::PluginSettings;
use garvey_core::safety::{EmergencyStop, SafeDriveCommand, SensorHeartbeat};
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, CoreError, Plugin, PluginRegistry, Stage};
use garvey_maps::live_map::{LiveMap, segment_after};
use garvey_maps::mapping::MappingConfig;
use garvey_maps::robot_map::RobotMapDefects;
use garvey_maps::{SegmentConfig, Segmentation};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Cell edge of the floor map the simulator hands the robot, metres.
pub const MAP_RESOLUTION_M: f32 = 0.05;

/// Settings of the `world = "sim"` plugin (`[plugins.world]` in a mission file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimPluginConfig {
    /// Fixed physics step, seconds; each tick runs as many sub-steps as fit.
    pub physics_dt_s: f32,
    /// Camera resolution, rate and range; when absent, the mission's `[robot.camera]`.
    pub camera: Option<CameraSection>,
    /// Sensor noise and lighting (`max_range_m` is taken from the camera section).
    pub render: RenderSettings,
    /// The wheelchair (its pan-tilt limits come from the mission's `[robot.pan_tilt]`).
    pub wheelchair: WheelchairConfig,
    /// Ground-truth settings.
    pub truth: TruthSettings,
    /// Render and keep ground truth for every frame (an oracle detector needs it).
    pub ground_truth: bool,
    /// Generator: scales the counts of optional small things (0 none, 1 the default and
    /// bit-identical to not setting it, 3 very cluttered; within 0..5); furniture stays.
    pub clutter: f32,
    /// Generator: puts the mission's target in a room of this scene class (added when
    /// missing) instead of where the placement table would.
    pub target_scene: Option<String>,
    /// Generator: shuts every doorway of rooms of these scene classes (for unreachable
    /// targets).
    pub closed_scenes: Vec<String>,
    /// Generator: `table` (the placement table's odds, the default) or `lost` (never on
    /// the support, in the room, the table makes most likely).
    pub placement: TargetPlacement,
    /// Generator: `entrance` (the default) or `random_room` (a random spot, with room to
    /// turn, of a random room the chair can reach).
    pub start: StartPlace,
    /// The floor map the robot is handed: `robot` (the map a robot would have, with
    /// `map_defects`, rooms segmented by garvey; the default) or `truth` (the generator's
    /// plan, named "simulator truth" in reports, an ablation; see [`MapSource`]).
    pub map: MapSource,
    /// SLAM-like defects of the `robot` map (see [`crate::map_source::default_defects`]).
    pub map_defects: RobotMapDefects,
    /// How rooms are segmented from the `robot` map.
    pub rooms: SegmentConfig,
    /// Obstacles in the world that the robot's map does not hold (a box in the way, a
    /// moved armchair), placed relative to the start pose.
    pub unmapped: Vec<UnmappedObstacle>,
}

impl Default for SimPluginConfig {
    fn default() -> Self {
        Self {
            physics_dt_s: 1.0 / 60.0,
            camera: None,
            render: RenderSettings::default(),
            wheelchair: WheelchairConfig::default(),
            truth: TruthSettings::default(),
            ground_truth: true,
            clutter: 1.0,
            target_scene: None,
            closed_scenes: Vec::new(),
            placement: TargetPlacement::default(),
            start: StartPlace::default(),
            map: MapSource::default(),
            map_defects: crate::map_source::default_defects(),
            rooms: SegmentConfig::default(),
            unmapped: Vec::new(),
        }
    }
}

impl SimPluginConfig {
    /// The settings of a mission's `world` slot when the simulator fills it (the
    /// generator's options are among them), else the defaults: what any plugin that
    /// generates the mission's building must generate it with.
    pub fn of_mission(mission: &ActiveMission) -> Result<Self, CoreError> {
        match mission.file.plugins.get(SimPlugin::ROLE) {
            Some(choice) if choice.get_ref().name == SimPlugin::NAME => PluginSettings {
                role: SimPlugin::ROLE.into(),
                name: SimPlugin::NAME.into(),
                table: choice.get_ref().settings.clone(),
                origin: mission.origin.clone(),
            }
            .parse(),
            _ => Ok(Self::default()),
        }
    }

    /// The floor map these settings hand the robot in `world` (mission seed `seed`); none
    /// with `map = "depth"`.
    pub fn robot_floor_map(
        &self,
        world: &SimWorld,
        resolution_m: f32,
        seed: u64,
    ) -> Option<FloorMap> {
        robot_floor_map(
            world,
            self.map,
            &self.map_defects,
            &self.rooms,
            resolution_m,
            seed,
        )
    }

    /// Checks what parsing cannot: the clutter range and the generator's scene names
    /// (against the embedded taxonomy, as other plugins check class names); the error
    /// names the field.
    pub fn validate(&self, settings: &PluginSettings) -> Result<(), CoreError> {
        let err = |field: &str, message: String| CoreError::Invalid {
            origin: format!("{} [plugins.{}] {field}", settings.origin, settings.role),
            message,
        };
        if !(self.clutter.is_finite() && (0.0..=5.0).contains(&self.clutter)) {
            return Err(err(
                "clutter",
                format!("must be within 0..5, got {}", self.clutter),
            ));
        }
        for (i, o) in self.unmapped.iter().enumerate() {
            o.check()
                .map_err(|why| err(&format!("unmapped[{i}]"), why))?;
        }
        let taxonomy = Taxonomy::embedded();
        for (field, scene) in self
            .closed_scenes
            .iter()
            .map(|s| ("closed_scenes", s))
            .chain(self.target_scene.iter().map(|s| ("target_scene", s)))
        {
            taxonomy
                .scene_id(scene)
                .map_err(|e| err(field, e.to_string()))?;
        }
        Ok(())
    }
}

/// The simulator plugin. Built from a mission (the world is generated from the mission's
/// building and seed) or around a given world.
pub struct SimPlugin {
    config: SimPluginConfig,
    world: Option<Arc<SimWorld>>,
}

impl SimPlugin {
    /// The name it registers under, in the role [`SimPlugin::ROLE`].
    pub const NAME: &'static str = "sim";
    /// The plugin slot it fills.
    pub const ROLE: &'static str = "world";

    /// A plugin that generates its world from the app's [`ActiveMission`].
    pub fn new(config: SimPluginConfig) -> Self {
        Self {
            config,
            world: None,
        }
    }

    /// A plugin around a given world (tests, hand-made worlds).
    pub fn with_world(world: SimWorld, config: SimPluginConfig) -> Self {
        Self {
            config,
            world: Some(Arc::new(world)),
        }
    }
}

/// The simulator's running state.
#[derive(Resource)]
pub struct SimState {
    /// The simulated building (its truth is core's [`WorldTruth`]).
    pub world: Arc<SimWorld>,
    /// The building as generated for the mission: `world` without the obstacles the
    /// robot's map does not hold (`unmapped`). What an evaluation measures against,
    /// without generating it again (a fifth of a short episode's cost).
    pub generated: Arc<SimWorld>,
    /// The Rapier world with the chair.
    pub physics: SimPhysics,
    /// The pan-tilt unit.
    pub pan_tilt: PanTiltUnit,
    /// The ray-cast scene.
    pub scene: Arc<RayScene>,
    /// Camera intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// Seconds between frames.
    pub frame_period_s: f64,
    /// Mission time the next frame is due.
    pub next_frame_s: f64,
    /// Frames delivered.
    pub frames_delivered: u64,
    /// Frames withheld by scripted camera dropouts.
    pub frames_dropped: u64,
    /// Scripted events of the mission.
    pub events: Vec<MissionEvent>,
    /// Noise seed (the mission's).
    pub seed: u64,
    /// Settings.
    pub config: SimPluginConfig,
    /// Whether the simulator latched the e-stop (so it releases only its own).
    pub estop_latched: bool,
    /// The newest rendered frame; each frame is rendered into the same buffers.
    pub frame: RenderedFrame,
}

/// The robot entity the simulator drives.
#[derive(Resource, Clone, Copy)]
pub struct SimRobot(pub Entity);

/// Generates the world a mission asks for, with the generator's options of the
/// mission's `world = "sim"` settings ([`SimPluginConfig::of_mission`]).
pub fn world_for_mission(
    mission: &ActiveMission,
    taxonomy: &Taxonomy,
) -> Result<SimWorld, CoreError> {
    world_for_mission_with(mission, &SimPluginConfig::of_mission(mission)?, taxonomy)
}

/// Generates the world a mission asks for, with the generator's options of `config`.
pub fn world_for_mission_with(
    mission: &ActiveMission,
    config: &SimPluginConfig,
    taxonomy: &Taxonomy,
) -> Result<SimWorld, CoreError> {
    let w = &mission.file.world;
    let scene = |s: &String| taxonomy.scene_id(s);
    let scenes = w
        .scenes
        .iter()
        .map(|s| scene(s.get_ref()))
        .collect::<Result<Vec<_>, _>>()?;
    let closed_scenes = config
        .closed_scenes
        .iter()
        .map(scene)
        .collect::<Result<Vec<_>, _>>()?;
    let target_scene = match &config.target_scene {
        Some(s) => Some(TargetScene {
            target: taxonomy.object_id(mission.file.target.class.get_ref())?,
            scene: scene(s)?,
        }),
        None => None,
    };
    let spec = BuildingSpec {
        kind: w.building,
        seed: mission.seed,
        rooms: w.rooms,
        scenes,
        target_scene,
        closed_scenes,
        clutter: config.clutter,
        placement: config.placement,
        start: config.start,
        target: taxonomy.object_id(mission.file.target.class.get_ref()).ok(),
    };
    generate(&spec, taxonomy).map_err(|e| CoreError::Plugin {
        plugin: SimPlugin::NAME.into(),
        message: format!("{}: world generation failed: {e}", mission.origin),
    })
}

impl Plugin for SimPlugin {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let err = |message: String| CoreError::Plugin {
            plugin: Self::NAME.into(),
            message,
        };
        let mission = app.world.get_resource::<ActiveMission>().cloned();
        let world = match (&self.world, &mission) {
            (Some(w), _) => w.clone(),
            (None, Some(m)) => {
                let taxonomy = app.world.resource::<Taxonomy>().clone();
                Arc::new(world_for_mission_with(m, &self.config, &taxonomy)?)
            }
            (None, None) => {
                return Err(err(
                    "no world: run it from a mission (ActiveMission) or build it with SimPlugin::with_world"
                        .into(),
                ));
            }
        };
        // The robot's map is made of the world as generated; what it does not hold
        // (`unmapped`) stands in the world all the same.
        let mapped = world.clone();
        let world = if self.config.unmapped.is_empty() {
            world
        } else {
            Arc::new(with_unmapped(&world, &self.config.unmapped))
        };
        let camera = self
            .config
            .camera
            .or(mission.as_ref().map(|m| m.file.robot.camera))
            .unwrap_or_default();
        if camera.width == 0
            || camera.height == 0
            || !(camera.rate_hz.is_finite() && camera.rate_hz > 0.0)
        {
            return Err(err(format!(
                "camera {}x{} at {} Hz: width, height and rate must be positive",
                camera.width, camera.height, camera.rate_hz
            )));
        }
        if !(self.config.physics_dt_s.is_finite() && self.config.physics_dt_s > 0.0) {
            return Err(err(format!(
                "physics_dt_s must be a positive number of seconds, got {}",
                self.config.physics_dt_s
            )));
        }
        if !world.start.is_finite() {
            return Err(err(format!(
                "the world's start pose is not finite: {:?}",
                world.start
            )));
        }
        let mut wheelchair = self.config.wheelchair;
        if let Some(m) = &mission {
            wheelchair.pan_tilt = m.file.robot.pan_tilt;
        }
        let mut config = self.config.clone();
        config.render.max_range_m = camera.max_range_m;
        let physics = SimPhysics::new(&world, &wheelchair);
        let pan_tilt = PanTiltUnit::new(wheelchair.pan_tilt);
        let robot = app
            .world
            .spawn((
                Robot {
                    mount: wheelchair.mount,
                    pan_tilt_limits: wheelchair.pan_tilt,
                },
                RobotPose(physics.pose()),
                BaseVelocity::default(),
                PanTiltState::default(),
            ))
            .id();
        // 5 cm cells: a 0.7 m chair in a 1.0 m doorway has 15 cm to spare each side,
        // which 10 cm cells quantise away.
        let seed = mission.as_ref().map_or(0, |m| m.seed);
        match self.config.robot_floor_map(&mapped, MAP_RESOLUTION_M, seed) {
            Some(map) => {
                app.insert_resource(map);
            }
            // The search waits for the first map built from the frames.
            None => {
                app.insert_resource(SimLiveMap {
                    live: LiveMap::new(MappingConfig::default(), DEPTH_MAP_EVERY_S),
                    segmentation: None,
                    rooms: self.config.rooms.clone(),
                });
            }
        }
        app.insert_resource(self.config.map.origin());
        let state = SimState {
            world: world.clone(),
            generated: mapped.clone(),
            physics,
            pan_tilt,
            scene: Arc::new(RayScene::new(&world)),
            intrinsics: CameraIntrinsics::zed2_like(camera.width, camera.height),
            frame_period_s: 1.0 / camera.rate_hz as f64,
            next_frame_s: 0.0,
            frames_delivered: 0,
            frames_dropped: 0,
            events: mission
                .as_ref()
                .map(|m| m.file.events.clone())
                .unwrap_or_default(),
            seed: mission.as_ref().map_or(0, |m| m.seed),
            config,
            estop_latched: false,
            frame: RenderedFrame::default(),
        };
        app.insert_resource(WorldTruth {
            building: Arc::new(world.truth()),
            latest: None,
            latest_stamp_s: None,
        })
        .insert_resource(state)
        .insert_resource(SimRobot(robot))
        .add_systems(Stage::Sense, (Self::sense, build_map_from_depth).chain())
        .add_systems(Stage::Act, Self::act);
        Ok(())
    }
}

impl SimPlugin {
    /// `Sense`: pose and pan-tilt state always; a frame when one is due and no dropout holds it.
    #[allow(clippy::too_many_arguments)]
    pub fn sense(
        clock: Res<MissionClock>,
        mut state: ResMut<SimState>,
        mut truth: ResMut<WorldTruth>,
        robot: Res<SimRobot>,
        mut robots: Query<(&Robot, &mut RobotPose, &mut BaseVelocity, &mut PanTiltState)>,
        mut latest: ResMut<LatestFrame>,
        mut heartbeat: ResMut<SensorHeartbeat>,
        mut estop: ResMut<EmergencyStop>,
        mut captured: MessageWriter<FrameCaptured>,
    ) {
        let now = clock.time_s;
        let Ok((robot, mut pose, mut velocity, mut pan_tilt)) = robots.get_mut(robot.0) else {
            return;
        };
        pose.0 = state.physics.pose();
        *velocity = state.physics.velocity();
        *pan_tilt = state.pan_tilt.state;
        heartbeat.odometry_s = Some(now);
        let estop_now = state
            .events
            .iter()
            .any(|e| matches!(e, MissionEvent::EmergencyStop { .. }) && e.active_at(now));
        if estop_now && !estop.0 {
            estop.0 = true;
            state.estop_latched = true;
        } else if !estop_now && state.estop_latched {
            estop.0 = false;
            state.estop_latched = false;
        }
        if now + 1e-6 < state.next_frame_s {
            return;
        }
        // Keep the frame grid: the next frame is due one period after this one was.
        while state.next_frame_s <= now + 1e-6 {
            state.next_frame_s += state.frame_period_s;
        }
        let dropout = state
            .events
            .iter()
            .any(|e| matches!(e, MissionEvent::CameraDropout { .. }) && e.active_at(now));
        if dropout {
            state.frames_dropped += 1;
            return;
        }
        let frames = CameraFrames::new(pose.0, &robot.mount, pan_tilt.pan_rad, pan_tilt.tilt_rad);
        let k = state.intrinsics;
        let seed = state.seed ^ state.frames_delivered.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let state = &mut *state;
        state
            .scene
            .render_into(&frames, &k, &state.config.render, seed, &mut state.frame);
        if state.config.ground_truth {
            truth.latest = Some(frame_truth_with(
                &state.world,
                &state.frame,
                &frames,
                &k,
                &state.config.truth,
            ));
            truth.latest_stamp_s = Some(now);
        }
        let previous = latest.0.take();
        latest.0 = Some(state.frame.to_rgbd_reusing(now, &k, &frames, previous));
        captured.write(FrameCaptured { stamp_s: now });
        heartbeat.camera_s = Some(now);
        state.frames_delivered += 1;
    }

    /// `Act` (after the governor): drive the base with the safe command and the pan-tilt
    /// unit towards the newest view request, in fixed physics sub-steps.
    pub fn act(
        clock: Res<MissionClock>,
        command: Res<SafeDriveCommand>,
        mut views: MessageReader<ViewRequest>,
        mut state: ResMut<SimState>,
        mut status: ResMut<MissionStatus>,
    ) {
        if let Some(v) = views.read().last() {
            state.pan_tilt.set_target(v.pan_rad, v.tilt_rad);
        }
        let dt = clock.dt_s as f32;
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let steps = (dt / state.config.physics_dt_s).ceil().max(1.0) as u32;
        let h = dt / steps as f32;
        let (lin, ang) = (command.linear_mps(), command.angular_rps());
        let before = state.physics.collisions();
        for _ in 0..steps {
            state.pan_tilt.step(h);
            state.physics.step(h, lin, ang);
        }
        let new = state.physics.collisions() - before;
        if new > 0 {
            let p = state.physics.pose();
            tracing::debug!(x = p.x, y = p.y, yaw = p.yaw, lin, ang, "collision");
        }
        status.collisions += new;
        status.distance_m = state.physics.distance_m();
    }
}

/// Registers the simulator under role `world`, name `sim`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register(SimPlugin::ROLE, SimPlugin::NAME, |settings| {
        let config: SimPluginConfig = settings.parse()?;
        config.validate(settings)?;
        Ok(Box::new(SimPlugin::new(config)))
    });
}

/// How often the map built from depth (`map = "depth"`) is cut into rooms and handed
/// over, mission seconds.
const DEPTH_MAP_EVERY_S: f64 = 2.0;

/// `map = "depth"`: the map the robot builds from the frames, and its last segmentation.
#[derive(Resource)]
struct SimLiveMap {
    live: LiveMap,
    segmentation: Option<Segmentation>,
    rooms: SegmentConfig,
}

/// Sense, after the frame: folds it into the map being built and, every
/// [`DEPTH_MAP_EVERY_S`], hands the map over as the floor map (in step, so runs stay
/// deterministic; the ROS 2 bridge does this off its main loop).
fn build_map_from_depth(
    mut commands: Commands,
    live: Option<ResMut<SimLiveMap>>,
    clock: Res<MissionClock>,
    latest: Res<LatestFrame>,
    robots: Query<&RobotPose, With<Robot>>,
) {
    let Some(mut live) = live else { return };
    let live = &mut *live;
    if let Some(f) = &latest.0 {
        let robot = robots.iter().next().map(|p| p.0);
        if let Err(e) = live.live.fold(f, robot) {
            tracing::warn!("a frame not folded into the map built from depth: {e}");
        }
    }
    let Some(grid) = live.live.take_due(clock.time_s) else {
        return;
    };
    match segment_after(
        grid,
        &live.rooms,
        live.segmentation.as_ref(),
        "the map built from depth",
    ) {
        Ok((map, segmentation)) => {
            live.segmentation = Some(segmentation);
            commands.insert_resource(map);
        }
        Err(e) => tracing::debug!("{e}; the next one in {DEPTH_MAP_EVERY_S} s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::walled_room;
    use garvey_core::safety::DriveRequest;
    use glam::Vec2;

    fn app_with(world: SimWorld, events: Vec<MissionEvent>) -> App {
        let mut app = App::new();
        let config = SimPluginConfig {
            camera: Some(CameraSection {
                width: 64,
                height: 48,
                rate_hz: 5.0,
                max_range_m: 10.0,
            }),
            ..SimPluginConfig::default()
        };
        app.add_plugin(SimPlugin::with_world(world, config))
            .unwrap();
        app.world.resource_mut::<SimState>().events = events;
        app
    }

    fn drive(app: &mut App, linear_mps: f32) {
        let now = app.time_s();
        app.insert_resource(DriveRequest {
            linear_mps,
            angular_rps: 0.0,
            stamp_s: now,
        });
    }

    #[test]
    fn senses_frames_and_drives_on_the_safe_command() {
        let mut app = app_with(walled_room(Vec2::new(10.0, 5.0)), Vec::new());
        // Ticks of 0.1 s, camera 5 Hz: frames on ticks 0, 2, 4, ...
        for _ in 0..30 {
            drive(&mut app, 5.0);
            app.update();
        }
        let state = app.world.resource::<SimState>();
        assert_eq!(state.frames_delivered, 15);
        let frame = app.world.resource::<LatestFrame>().0.clone().unwrap();
        assert_eq!(frame.rgb.len(), 64 * 48 * 3);
        let pose = state.physics.pose();
        // The governor caps the command at 0.8 m/s with 0.5 m/s² ramps: after 3 s the
        // chair has covered well under what 5 m/s would give.
        assert!(pose.x > 5.0 + 0.5 && pose.x < 5.0 + 1.8, "{pose:?}");
        let status = app.world.resource::<MissionStatus>();
        assert!((status.distance_m - (pose.x - 5.0) as f64).abs() < 1e-3);
        assert!(app.world.resource::<WorldTruth>().latest.is_some());
        // Sense runs before Act: the entity shows the pose at the start of the last tick,
        // a little behind the physics.
        let robot = app.world.resource::<SimRobot>().0;
        let seen = app.world.get::<RobotPose>(robot).unwrap().0;
        let now = app.world.resource::<SimState>().physics.pose();
        assert!(seen.x > 5.0 && seen.x < now.x, "{seen:?} vs {now:?}");
    }

    #[test]
    fn camera_dropout_withholds_frames_and_the_watchdog_stops_the_base() {
        let events = vec![MissionEvent::CameraDropout {
            at_s: 1.0,
            duration_s: 2.0,
        }];
        let mut app = app_with(walled_room(Vec2::new(30.0, 5.0)), events);
        let mut speeds = Vec::new();
        for _ in 0..40 {
            drive(&mut app, 0.8);
            app.update();
            speeds.push(
                app.world
                    .resource::<SimState>()
                    .physics
                    .velocity()
                    .linear_mps,
            );
        }
        let state = app.world.resource::<SimState>();
        // Frames at 1.0, 1.2, ..., 2.8 s fall in the dropout; float mission time may move the
        // boundary frames by one.
        assert!(
            (9..=10).contains(&state.frames_dropped),
            "{}",
            state.frames_dropped
        );
        // Stopped during the dropout (after the 0.5 s watchdog and braking) ...
        assert!(speeds[27].abs() < 0.05, "{speeds:?}");
        // ... and moving again afterwards.
        assert!(speeds[39] > 0.2, "{speeds:?}");
    }

    #[test]
    fn view_requests_turn_the_pan_tilt_unit_at_its_slew_rate() {
        let mut app = app_with(walled_room(Vec2::new(6.0, 5.0)), Vec::new());
        app.world
            .resource_mut::<bevy_ecs::message::Messages<ViewRequest>>()
            .write(ViewRequest {
                pan_rad: 1.0,
                tilt_rad: -0.3,
            });
        app.update();
        let s = app.world.resource::<SimState>().pan_tilt;
        let slew = s.limits.slew_rps * 0.1;
        assert!((s.state.pan_rad - slew).abs() < 1e-4, "{s:?}");
        for _ in 0..10 {
            app.update();
        }
        let s = app.world.resource::<SimState>().pan_tilt;
        assert!((s.state.pan_rad - 1.0).abs() < 1e-4 && (s.state.tilt_rad + 0.3).abs() < 1e-4);
    }

    /// An app with the simulator on apartment seed 4 (the keys, a 60 s budget) and a
    /// `width` x `height` camera at 10 Hz.
    fn apartment_4_app(width: u32, height: u32, config: SimPluginConfig) -> App {
        let text = format!(
            "[mission]\nname = \"t\"\nseed = 4\n[world]\nbuilding = \"apartment\"\n\
             [robot.camera]\nwidth = {width}\nheight = {height}\nrate_hz = 10.0\n\
             [target]\nclass = \"keys\"\n[budget]\ntime_s = 60\n"
        );
        let m = garvey_core::mission::Mission::from_toml_str(&text, "t.toml").unwrap();
        let mut app = App::new();
        app.insert_resource(ActiveMission {
            file: m.file.clone(),
            seed: 4,
            origin: "t.toml".into(),
        });
        app.add_plugin(SimPlugin::new(config)).unwrap();
        app
    }

    #[test]
    fn builds_the_mission_building_with_its_camera_and_floor_map() {
        let mut app = apartment_4_app(96, 72, SimPluginConfig::default());
        assert!(app.world.contains_resource::<garvey_core::ecs::FloorMap>());
        app.update();
        let truth = app.world.resource::<WorldTruth>();
        let start = truth.building.start;
        assert!(truth.building.rooms.len() >= 4);
        let frame = app.world.resource::<LatestFrame>().0.clone().unwrap();
        assert_eq!((frame.intrinsics.width, frame.intrinsics.height), (96, 72));
        let robot = app.world.resource::<SimRobot>().0;
        assert_eq!(app.world.get::<RobotPose>(robot).unwrap().0, start);
    }

    /// `map = "depth"`: no floor map at first; the first frame's depth gives one, with
    /// the floor under the chair free and a room in it, named as built from depth.
    #[test]
    fn with_map_depth_the_floor_map_comes_from_the_frames() {
        let mut app = apartment_4_app(
            160,
            120,
            SimPluginConfig {
                map: MapSource::Depth,
                ..SimPluginConfig::default()
            },
        );
        assert!(!app.world.contains_resource::<FloorMap>());
        assert!(
            !app.world
                .resource::<garvey_core::ecs::MapOrigin>()
                .simulator_truth
        );
        app.update();
        let map = app
            .world
            .get_resource::<FloorMap>()
            .expect("a map from the first frame");
        let start = app.world.resource::<WorldTruth>().building.start;
        let (x, y) = map.grid.cell_of(Vec2::new(start.x, start.y)).unwrap();
        assert_eq!(map.grid.get(x, y), garvey_core::ecs::CellState::Free);
        assert!(!map.rooms.rooms.is_empty());
    }

    /// The scenario files' world options reach the generator.
    #[test]
    fn scenario_world_options_shape_the_building() {
        let t = Taxonomy::embedded();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let load = |name: &str| {
            let m = garvey_core::mission::Mission::load(&dir.join(name)).unwrap();
            let seed = m.file.mission.seed;
            ActiveMission {
                file: m.file,
                seed,
                origin: name.into(),
            }
        };
        let scene_of = |w: &SimWorld, class: &str| {
            let id = t.object_id(class).unwrap();
            let o = w.objects.iter().find(|o| o.class == id).unwrap();
            (
                o.room,
                t.scene_name(w.rooms[o.room.0 as usize].scene).to_string(),
            )
        };
        // The wallet lies in the bathroom, whose doors are shut.
        let w = world_for_mission(&load("unreachable_target.toml"), &t).unwrap();
        let (room, scene) = scene_of(&w, "wallet");
        assert_eq!(scene, "bathroom");
        assert!(w.doorways.iter().all(|d| d.a != room && d.b != room));
        // The glasses lie in the classroom.
        let w = world_for_mission(&load("layout_ambiguous.toml"), &t).unwrap();
        assert_eq!(scene_of(&w, "glasses").1, "classroom");
        // A cluttered kitchen has more small things than the same world at clutter 1.
        let m = load("cluttered_kitchen.toml");
        let busy = world_for_mission(&m, &t).unwrap();
        let config = SimPluginConfig::of_mission(&m).unwrap();
        assert_eq!(config.clutter, 3.0);
        let plain = SimPluginConfig {
            clutter: 1.0,
            ..config
        };
        let plain = world_for_mission_with(&m, &plain, &t).unwrap();
        assert!(busy.objects.len() > plain.objects.len() + 5);
    }

    #[test]
    fn registers_as_world_sim_and_refuses_bad_settings() {
        let mut r = PluginRegistry::new();
        register(&mut r);
        assert!(r.contains("world", "sim"));
        let mut s = garvey_core::plugin::PluginSettings::empty("world", "sim");
        s.table
            .insert("physics_dt".into(), toml::Value::Float(0.01));
        let e = r.build(&s).err().unwrap().to_string();
        assert!(e.contains("physics_dt"), "{e}");
        // The generator's options are checked here, naming the field.
        let mut s = garvey_core::plugin::PluginSettings::empty("world", "sim");
        s.table.insert("clutter".into(), toml::Value::Float(9.0));
        let e = r.build(&s).err().unwrap().to_string();
        assert!(e.contains("clutter") && e.contains("0..5"), "{e}");
        let mut s = garvey_core::plugin::PluginSettings::empty("world", "sim");
        s.table
            .insert("target_scene".into(), toml::Value::String("bathrom".into()));
        let e = r.build(&s).err().unwrap().to_string();
        assert!(e.contains("target_scene") && e.contains("bathroom"), "{e}");
        // Without a mission or a world, building says why.
        let p = r
            .build(&garvey_core::plugin::PluginSettings::empty("world", "sim"))
            .unwrap();
        let e = App::new().add_boxed_plugin(p).err().unwrap().to_string();
        assert!(e.contains("no world"), "{e}");
    }
}
