//! Next-best view for the pan-tilt unit, as a pure function.
//!
//! Candidates are a grid over the pan-tilt range. Each view's utility is
//! - the expected information gain on the current room's scene belief while the room
//!   class is uncertain: the belief's entropy times the share of the room's floor that the
//!   view shows for the first time (unseen parts hold the objects that tell the class);
//! - plus the expected probability of detecting the target with this view: for every floor
//!   cell and known surface in view, P(target there) × P(detect from here | not yet
//!   detected), from the search's detection model;
//! - minus a cost per second of slewing from the current pan and tilt.

use garvey_core::coverage::CoverageGrid;
use garvey_core::detection_model::{CameraView, DetectionModel};
use garvey_core::ecs::SurfaceHypothesis;
use garvey_core::ecs::{CameraIntrinsics, PanTiltLimits, RoomId};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// NBV settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NbvConfig {
    /// Pan candidates over the range.
    pub pan_steps: usize,
    /// Tilt candidates, radians.
    pub tilts_rad: [f32; 3],
    /// Weight of the scene information gain (nats, normalised to 0..1).
    pub scene_weight: f32,
    /// Weight of the expected target detection.
    pub target_weight: f32,
    /// Utility lost per second of slewing.
    pub slew_cost_per_s: f32,
    /// The scene belief counts as uncertain while its normalised entropy exceeds this.
    pub uncertain_entropy: f32,
    /// Re-decide at most this often, seconds.
    pub decide_every_s: f64,
    /// Keep the current view unless another beats it by this much.
    pub hysteresis: f32,
}

impl Default for NbvConfig {
    fn default() -> Self {
        Self {
            pan_steps: 15,
            tilts_rad: [-0.55, -0.3, -0.05],
            scene_weight: 0.05,
            target_weight: 1.0,
            slew_cost_per_s: 0.004,
            uncertain_entropy: 0.3,
            decide_every_s: 0.4,
            hysteresis: 0.002,
        }
    }
}

/// Everything one decision looks at.
pub struct ViewContext<'a> {
    /// Base pose.
    pub pose: Pose2,
    /// Camera mount.
    pub mount: CameraMount,
    /// Pan-tilt limits and slew rate.
    pub limits: PanTiltLimits,
    /// Current pan and tilt, radians.
    pub current: (f32, f32),
    /// Camera intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// The room the robot is in.
    pub room: Option<RoomId>,
    /// Its scene belief's entropy divided by ln(number of classes), 0..1.
    pub scene_entropy: f32,
    /// Floor coverage.
    pub coverage: &'a CoverageGrid,
    /// P(target elsewhere in room) per room.
    pub elsewhere: &'a BTreeMap<RoomId, f32>,
    /// Known surfaces with P(target on it).
    pub surfaces: &'a [(SurfaceHypothesis, f32)],
    /// Detection model.
    pub model: &'a DetectionModel,
}

/// A chosen view with its parts of utility.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewChoice {
    /// Pan, radians.
    pub pan_rad: f32,
    /// Tilt, radians.
    pub tilt_rad: f32,
    /// Total utility.
    pub utility: f32,
    /// Scene information-gain part.
    pub scene_gain: f32,
    /// Expected target-detection part.
    pub target_gain: f32,
    /// Slew time, seconds.
    pub slew_s: f32,
}

/// Floor cells farther than this from the robot are out of view for every candidate,
/// metres (the ZED2's depth is unreliable beyond about 10 m).
pub const VIEW_RANGE_M: f32 = 10.0;

/// Utility of one view.
pub fn evaluate(ctx: &ViewContext, cfg: &NbvConfig, pan: f32, tilt: f32) -> ViewChoice {
    let cam = CameraView {
        intrinsics: ctx.intrinsics,
        map_from_optical: CameraFrames::new(ctx.pose, &ctx.mount, pan, tilt).map_from_optical(),
    };
    let mut scene_new = 0.0f32;
    let mut target = 0.0f32;
    if let Some(room) = ctx.room {
        let (mut n, mut new) = (0usize, 0.0f32);
        let p_else = ctx.elsewhere.get(&room).copied().unwrap_or(0.0);
        let mut cells_target = 0.0f32;
        let eye = glam::Vec2::new(ctx.pose.x, ctx.pose.y);
        for (p, best) in ctx.coverage.room_cells(room) {
            n += 1;
            // Beyond the camera's useful range a cell adds nothing to either part; skipping
            // it before projecting keeps a large open room (the ROS bridge's default map)
            // from costing seconds per tick.
            if p.distance_squared(eye) > VIEW_RANGE_M * VIEW_RANGE_M {
                continue;
            }
            let pd = ctx.model.probability(&cam, p.extend(0.03), Vec3::Z, 1.0);
            if pd <= 0.0 {
                // Not in view at a usable size; still counts for the scene if in the image.
                if let Some((uv, _)) = cam.project(p.extend(0.0))
                    && cam.in_image(uv)
                    && best < 0.05
                {
                    new += 0.5;
                }
                continue;
            }
            if best < 0.05 {
                new += 1.0;
            }
            cells_target += (pd - best).max(0.0) / (1.0 - best).max(0.05);
        }
        if n > 0 {
            scene_new = new / n as f32;
            target += p_else * cells_target / n as f32;
        }
    }
    for (s, p) in ctx.surfaces {
        if *p <= 0.0 {
            continue;
        }
        let pd = s.detection_probability(&cam, None, ctx.model);
        target += p * (pd - s.best_pd).max(0.0) / (1.0 - s.best_pd).max(0.05);
    }
    let scene_gain = if ctx.scene_entropy > cfg.uncertain_entropy {
        ctx.scene_entropy * scene_new
    } else {
        0.0
    };
    let slew_s = (pan - ctx.current.0)
        .abs()
        .max((tilt - ctx.current.1).abs())
        / ctx.limits.slew_rps.max(1e-3);
    ViewChoice {
        pan_rad: pan,
        tilt_rad: tilt,
        utility: cfg.scene_weight * scene_gain + cfg.target_weight * target
            - cfg.slew_cost_per_s * slew_s,
        scene_gain,
        target_gain: target,
        slew_s,
    }
}

/// The candidate pan and tilt pairs.
pub fn candidates(limits: &PanTiltLimits, cfg: &NbvConfig) -> Vec<(f32, f32)> {
    let n = cfg.pan_steps.max(2);
    let mut out = Vec::with_capacity(n * cfg.tilts_rad.len());
    for i in 0..n {
        let pan = -limits.pan_max_rad + 2.0 * limits.pan_max_rad * i as f32 / (n - 1) as f32;
        for &t in &cfg.tilts_rad {
            let (p, t) = limits.clamp(pan, t);
            out.push((p, t));
        }
    }
    out
}

/// The best view among the candidates (and the current one, so standing still competes).
pub fn select_view(ctx: &ViewContext, cfg: &NbvConfig) -> ViewChoice {
    let here = evaluate(ctx, cfg, ctx.current.0, ctx.current.1);
    let mut best = here;
    for (pan, tilt) in candidates(&ctx.limits, cfg) {
        let v = evaluate(ctx, cfg, pan, tilt);
        if v.utility > best.utility {
            best = v;
        }
    }
    if best.utility < here.utility + cfg.hysteresis {
        here
    } else {
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{CellState, FloorMap, OccupancyGrid, RoomGraph, RoomRegion};
    use garvey_core::geometry::OrientedBox;
    use garvey_core::taxonomy::ObjectClassId;
    use glam::Vec2;

    fn room_map() -> FloorMap {
        FloorMap {
            grid: OccupancyGrid::filled(Vec2::ZERO, 0.05, 120, 120, CellState::Free),
            rooms: RoomGraph {
                rooms: vec![RoomRegion {
                    id: RoomId(0),
                    polygon: vec![
                        Vec2::ZERO,
                        Vec2::new(6.0, 0.0),
                        Vec2::new(6.0, 6.0),
                        Vec2::new(0.0, 6.0),
                    ],
                }],
                doorways: vec![],
                floor_only: false,
            },
        }
    }

    #[test]
    fn points_at_the_likely_surface_and_prefers_short_slews() {
        let map = room_map();
        let coverage = CoverageGrid::new(&map, 0.2);
        let model = DetectionModel::default();
        // A small table to the left of the camera (which sits at (3.3, 3.0)).
        let table = SurfaceHypothesis {
            room: RoomId(0),
            class: ObjectClassId(8),
            bbox: OrientedBox::new(Vec3::new(3.3, 3.75, 0.37), Vec3::new(0.6, 0.6, 0.75), 0.0),
            best_pd: 0.0,
            surface_max_m: None,
        };
        let surfaces = vec![(table, 0.9)];
        let elsewhere = BTreeMap::from([(RoomId(0), 0.1)]);
        let ctx = ViewContext {
            pose: Pose2::new(3.0, 3.0, 0.0),
            mount: CameraMount::default(),
            limits: PanTiltLimits::default(),
            current: (0.0, 0.0),
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            room: Some(RoomId(0)),
            scene_entropy: 0.0,
            coverage: &coverage,
            elsewhere: &elsewhere,
            surfaces: &surfaces,
            model: &model,
        };
        let v = select_view(&ctx, &NbvConfig::default());
        // The table is at pan 1.57; with a 110 degree field of view any pan in about
        // 0.6..2.5 sees it, and the slew cost picks the nearest such view.
        assert!(v.pan_rad > 0.6 && v.pan_rad < 2.4, "{v:?}");
        assert!(v.target_gain > 0.2, "{v:?}");
        // Once the table has been seen well, it no longer pulls the camera.
        let seen = vec![(
            SurfaceHypothesis {
                best_pd: 0.9,
                ..surfaces[0].0.clone()
            },
            0.9,
        )];
        let ctx2 = ViewContext {
            surfaces: &seen,
            ..ctx
        };
        let v2 = select_view(&ctx2, &NbvConfig::default());
        assert!(v2.target_gain < v.target_gain);
    }

    #[test]
    fn uncertain_scene_values_unseen_floor() {
        let map = room_map();
        let coverage = CoverageGrid::new(&map, 0.2);
        let model = DetectionModel::default();
        let elsewhere = BTreeMap::new();
        let ctx = ViewContext {
            pose: Pose2::new(1.0, 3.0, 0.0),
            mount: CameraMount::default(),
            limits: PanTiltLimits::default(),
            current: (2.5, 0.0),
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            room: Some(RoomId(0)),
            scene_entropy: 1.0,
            coverage: &coverage,
            elsewhere: &elsewhere,
            surfaces: &[],
            model: &model,
        };
        let v = select_view(&ctx, &NbvConfig::default());
        // Most of the room lies ahead (+x): the view swings there.
        assert!(v.pan_rad.abs() < 1.0, "{v:?}");
        assert!(v.scene_gain > 0.0);
        assert_eq!(
            candidates(&PanTiltLimits::default(), &NbvConfig::default()).len(),
            45
        );
    }
}
