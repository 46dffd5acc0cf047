//! A light kinematic stand-in for the simulator (`world = "kinematic"`), for fast tests of
//! the search stack: the generated building's floor map, a unicycle base that executes the
//! governor's `SafeDriveCommand`, a pan-tilt unit that slews towards `ViewRequest`s, and
//! an oracle that "detects" every object whose centre is in the camera's field of view,
//! not behind a wall, and big enough in the image (the same pixel-area rule as the
//! perception oracle). No rendering and no depth image; a collision is counted when the
//! base's footprint would overlap an occupied map cell, and the base then slides.
//!
//! The real simulator (`world = "sim"`: Rapier physics and a ray-cast camera) is what the
//! suites run; this one exists so planner tests take seconds.

use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    BaseVelocity, CameraIntrinsics, CellState, DetectedObject, FloorMap, LatestFrame, MissionClock,
    MissionStatus, ObjectId, PanTiltState, RgbdFrame, Robot, RobotPose, ViewRequest,
};
use garvey_core::frames::{CameraFrames, Pose2};
use garvey_core::plugin::{Plugin, PluginRegistry};
use garvey_core::safety::{SafeDriveCommand, SensorHeartbeat};
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use garvey_core::{App, CoreError, Stage};
use garvey_maps::SegmentConfig;
use garvey_sim::map_source::{MapSource, default_defects, floor_map_from_plan};
use garvey_sim::world::SimWorld;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinematicConfig {
    /// Map resolution, metres.
    pub map_resolution_m: f32,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Objects need this many pixels to be detected.
    pub min_pixels: f32,
    /// And must be nearer than this, metres.
    pub max_range_m: f32,
    /// Footprint length, metres.
    pub length_m: f32,
    /// Footprint width, metres.
    pub width_m: f32,
    /// The floor map the robot is handed (as the simulator's `map`): `robot` (rooms
    /// segmented by garvey; the default) or `truth`. Collisions are always counted on
    /// the truth.
    pub map: MapSource,
}

impl Default for KinematicConfig {
    fn default() -> Self {
        Self {
            map_resolution_m: 0.05,
            width: 320,
            height: 240,
            min_pixels: 30.0,
            max_range_m: 8.0,
            length_m: 1.1,
            width_m: 0.7,
            map: MapSource::default(),
        }
    }
}

/// The world being simulated.
#[derive(Resource)]
pub struct KinematicTruth {
    /// The generated building.
    pub world: SimWorld,
    /// Its true floor map, which collisions are counted on.
    pub truth_map: FloorMap,
    /// Settings.
    pub config: KinematicConfig,
    /// Whether the footprint overlapped an obstacle last tick (to count collisions once).
    in_contact: bool,
    /// The pan and tilt the unit slews towards.
    pan_tilt_target: (f32, f32),
}

/// The plugin.
pub struct KinematicWorldPlugin {
    /// Settings.
    pub config: KinematicConfig,
}

/// Registers `kinematic` under the role `world`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register("world", "kinematic", |s| {
        Ok(Box::new(KinematicWorldPlugin { config: s.parse()? }) as Box<dyn Plugin>)
    });
}

impl Plugin for KinematicWorldPlugin {
    fn name(&self) -> &str {
        "kinematic-world"
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let world = crate::episode::world_for_plugin(app, "kinematic-world")?;
        let truth_map = world.floor_map(self.config.map_resolution_m);
        let seed = app
            .world
            .get_resource::<garvey_core::mission::ActiveMission>()
            .map_or(0, |m| m.seed);
        let robot_map = floor_map_from_plan(
            truth_map.clone(),
            self.config.map,
            &default_defects(),
            &SegmentConfig::default(),
            seed,
        )
        .ok_or_else(|| CoreError::Plugin {
            plugin: "kinematic-world".into(),
            message: format!(
                "map = \"{}\" builds the map from camera frames, which this world has none of: use world = \"sim\"",
                self.config.map.name()
            ),
        })?;
        let start = world.start;
        app.insert_resource(robot_map)
            .insert_resource(self.config.map.origin());
        app.world.spawn((
            Robot::default(),
            RobotPose(start),
            BaseVelocity::default(),
            PanTiltState::default(),
        ));
        app.insert_resource(KinematicTruth {
            // Generated for it alone (no simulator runs beside it): no copy.
            world: std::sync::Arc::unwrap_or_clone(world),
            truth_map,
            config: self.config,
            in_contact: false,
            pan_tilt_target: (0.0, 0.0),
        });
        app.add_systems(Stage::Sense, sense);
        app.add_systems(Stage::Act, act);
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn sense(
    mut commands: Commands,
    truth: Res<KinematicTruth>,
    taxonomy: Res<Taxonomy>,
    clock: Res<MissionClock>,
    mut heartbeat: ResMut<SensorHeartbeat>,
    mut frame: ResMut<LatestFrame>,
    robots: Query<(&Robot, &RobotPose, &PanTiltState)>,
    mut objects: Query<&mut DetectedObject>,
) {
    let Some((robot, pose, pt)) = robots.iter().next() else {
        return;
    };
    heartbeat.camera_s = Some(clock.time_s);
    heartbeat.odometry_s = Some(clock.time_s);
    let k = CameraIntrinsics::zed2_like(truth.config.width, truth.config.height);
    let frames = CameraFrames::new(pose.0, &robot.mount, pt.pan_rad, pt.tilt_rad);
    frame.0 = Some(RgbdFrame {
        stamp_s: clock.time_s,
        intrinsics: k,
        frames,
        rgb: Vec::new(),
        depth_m: Vec::new(),
    });
    let optical_from_map = frames.map_from_optical().inverse();
    let cam = frames.map_from_optical().translation;
    let mut seen = Vec::new();
    for o in &truth.world.objects {
        let c = o.bbox.center + Vec3::Z * o.bbox.half_extents.z * 0.5;
        let p = optical_from_map.transform_point(c);
        if p.z <= 0.1 {
            continue;
        }
        let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
        if u < 0.0 || v < 0.0 || u >= k.width as f32 || v >= k.height as f32 {
            continue;
        }
        let d = (c - cam).length();
        if d > truth.config.max_range_m {
            continue;
        }
        // Apparent area: the top seen at its incidence plus the side facing the camera.
        let h = o.bbox.half_extents;
        let to_cam = (cam - c).normalize_or_zero();
        let top = 4.0 * h.x * h.y * to_cam.z.max(0.0);
        let side = 4.0 * h.x.max(h.y) * h.z * (1.0 - to_cam.z * to_cam.z).max(0.0).sqrt();
        let pixels = k.fx * k.fy * (top + side) / (d * d);
        if pixels < truth.config.min_pixels {
            continue;
        }
        if blocked_by_wall(&truth.world, Vec2::new(cam.x, cam.y), Vec2::new(c.x, c.y)) {
            continue;
        }
        // Small things on a support are hidden when the camera is below the support top.
        if taxonomy.object(o.class).kind == ObjectKind::Target && cam.z < o.bbox.center.z {
            continue;
        }
        seen.push(o);
    }
    for o in seen {
        let id = ObjectId(o.id.0);
        if let Some(mut d) = objects.iter_mut().find(|d| d.id == id) {
            d.observations += 1;
            d.last_seen_s = clock.time_s;
            continue;
        }
        commands.spawn(DetectedObject {
            id,
            class: o.class,
            bbox: o.bbox,
            confidence: 0.9,
            observations: 1,
            last_seen_s: clock.time_s,
            room: Some(o.room),
        });
    }
}

fn blocked_by_wall(world: &SimWorld, a: Vec2, b: Vec2) -> bool {
    world.walls.iter().any(|w| segments_cross(a, b, w.a, w.b))
}

fn segments_cross(p: Vec2, p2: Vec2, q: Vec2, q2: Vec2) -> bool {
    let r = p2 - p;
    let s = q2 - q;
    let den = r.perp_dot(s);
    if den.abs() < 1e-9 {
        return false;
    }
    let t = (q - p).perp_dot(s) / den;
    let u = (q - p).perp_dot(r) / den;
    (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
}

#[allow(clippy::too_many_arguments)]
fn act(
    mut truth: ResMut<KinematicTruth>,
    clock: Res<MissionClock>,
    cmd: Res<SafeDriveCommand>,
    mut views: MessageReader<ViewRequest>,
    mut robots: Query<(&Robot, &mut RobotPose, &mut BaseVelocity, &mut PanTiltState)>,
    mut status: ResMut<MissionStatus>,
) {
    let dt = clock.dt_s as f32;
    let Some((robot, mut pose, mut vel, mut pt)) = robots.iter_mut().next() else {
        return;
    };
    if let Some(v) = views.read().last() {
        truth.pan_tilt_target = robot.pan_tilt_limits.clamp(v.pan_rad, v.tilt_rad);
    }
    let (tp, tt) = truth.pan_tilt_target;
    let step = robot.pan_tilt_limits.slew_rps * dt;
    pt.pan_rad += (tp - pt.pan_rad).clamp(-step, step);
    pt.tilt_rad += (tt - pt.tilt_rad).clamp(-step, step);
    let (v, w) = (cmd.linear_mps(), cmd.angular_rps());
    let yaw = pose.0.yaw + w * dt;
    let next = Pose2::new(
        pose.0.x + v * yaw.cos() * dt,
        pose.0.y + v * yaw.sin() * dt,
        garvey_nav::follower::wrap_angle(yaw),
    );
    let (len, wid) = (truth.config.length_m, truth.config.width_m);
    let contact = footprint_hits(&truth.truth_map, next, len, wid);
    if contact && !truth.in_contact {
        status.collisions += 1;
    }
    // On contact the base slides like a rigid body would: it keeps whichever part of the
    // motion (the turn or the translation) stays clear, else stays put.
    let turned = Pose2::new(pose.0.x, pose.0.y, next.yaw);
    let shifted = Pose2::new(next.x, next.y, pose.0.yaw);
    let moved = if !contact {
        Some(next)
    } else if !footprint_hits(&truth.truth_map, turned, len, wid) {
        Some(turned)
    } else if !footprint_hits(&truth.truth_map, shifted, len, wid) {
        Some(shifted)
    } else {
        None
    };
    match moved {
        Some(p) => {
            status.distance_m += Vec2::new(p.x - pose.0.x, p.y - pose.0.y).length() as f64;
            pose.0 = p;
            vel.linear_mps = if contact { 0.0 } else { v };
            vel.angular_rps = w;
        }
        None => {
            vel.linear_mps = 0.0;
            vel.angular_rps = 0.0;
        }
    }
    truth.in_contact = contact;
}

/// Whether the base's rectangle at `pose` overlaps an occupied or unknown cell.
pub fn footprint_hits(map: &FloorMap, pose: Pose2, length_m: f32, width_m: f32) -> bool {
    let g = &map.grid;
    let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
    let step = g.resolution_m * 0.5;
    let (nx, ny) = ((length_m / step) as i32, (width_m / step) as i32);
    for i in 0..=nx {
        for j in 0..=ny {
            let lx = -length_m * 0.5 + i as f32 * step;
            let ly = -width_m * 0.5 + j as f32 * step;
            // Only the perimeter matters.
            if i != 0 && i != nx && j != 0 && j != ny {
                continue;
            }
            let p = Vec2::new(pose.x + c * lx - s * ly, pose.y + s * lx + c * ly);
            match g.cell_of(p) {
                Some((x, y)) if g.get(x, y) == CellState::Free => {}
                _ => return true,
            }
        }
    }
    false
}
