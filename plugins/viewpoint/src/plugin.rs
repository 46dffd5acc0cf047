//! [`ViewpointPlugin`]: the `viewpoint` slot. `nbv` re-decides the pan-tilt view a few
//! times a second from the search's coverage and target belief (core's [`SearchView`]),
//! what the search is doing ([`SearchIntent`]) and the current room's scene belief, and sweeps the pan across its range while the planner dwells to look
//! around; `fixed` holds the camera straight ahead at a fixed tilt (the ablation:
//! the planner then turns the base to look around).

use crate::nbv::{NbvConfig, ViewContext, select_view};
use crate::sweep::PanSweep;
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    BaseVelocity, CameraControl, CameraIntrinsics, FloorMap, LatestFrame, MissionClock,
    PanTiltState, Robot, RobotPose, Room, SceneBelief, SearchIntent, SearchPhase, SearchView,
    ViewRequest,
};
use garvey_core::plugin::{Plugin, PluginRegistry, PluginSettings};
use garvey_core::{App, CoreError, ViewpointSet};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Settings of the viewpoint slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViewpointConfig {
    /// Tilt of the fixed camera, radians (negative looks down).
    pub fixed_tilt_rad: f32,
    /// While the base drives, keep |pan| below this so the depth image still sees ahead
    /// (the follower's obstacle check reads it), radians. 0.3 raised the `apartments_keys`
    /// suite from 94% to 95% but lost the remote of `sensor_dropout`, so it stays 0.9.
    pub max_pan_while_driving_rad: f32,
    /// Tilt held while sweeping the pan during a look-around, radians.
    pub sweep_tilt_rad: f32,
    /// Sweep the pan during look-arounds (else the next-best view decides then too).
    pub sweep_look_arounds: bool,
    /// Next-best-view weights and candidates.
    pub nbv: NbvConfig,
}

impl Default for ViewpointConfig {
    fn default() -> Self {
        Self {
            fixed_tilt_rad: -0.45,
            max_pan_while_driving_rad: 0.9,
            sweep_tilt_rad: -0.3,
            sweep_look_arounds: true,
            nbv: NbvConfig::default(),
        }
    }
}

/// The viewpoint plugin.
pub struct ViewpointPlugin {
    /// `true` for `nbv`, `false` for `fixed`.
    pub active: bool,
    /// Settings.
    pub config: ViewpointConfig,
}

impl ViewpointPlugin {
    /// The role this plugin fills.
    pub const ROLE: &'static str = "viewpoint";
}

/// Registers `nbv` and `fixed` under the role `viewpoint`.
pub fn register(registry: &mut PluginRegistry) {
    for (name, active) in [("nbv", true), ("fixed", false)] {
        registry.register(ViewpointPlugin::ROLE, name, move |s: &PluginSettings| {
            Ok(Box::new(ViewpointPlugin {
                active,
                config: s.parse()?,
            }) as Box<dyn Plugin>)
        });
    }
}

/// When the last decision was made.
#[derive(Resource, Default)]
struct ViewState {
    last_decision_s: Option<f64>,
    config: ViewpointConfig,
    sweep: Option<PanSweep>,
}

impl Plugin for ViewpointPlugin {
    fn name(&self) -> &str {
        if self.active { "nbv" } else { "fixed" }
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        app.insert_resource(CameraControl {
            pan_tilt: self.active,
        });
        app.insert_resource(ViewState {
            last_decision_s: None,
            config: self.config,
            sweep: None,
        });
        if self.active {
            app.add_systems_in_set(ViewpointSet, choose_view);
        } else {
            app.add_systems_in_set(ViewpointSet, hold_fixed_view);
        }
        Ok(())
    }
}

fn hold_fixed_view(state: Res<ViewState>, mut out: MessageWriter<ViewRequest>) {
    out.write(ViewRequest {
        pan_rad: 0.0,
        tilt_rad: state.config.fixed_tilt_rad,
    });
}

#[allow(clippy::too_many_arguments)]
fn choose_view(
    mut state: ResMut<ViewState>,
    clock: Res<MissionClock>,
    (intent, search): (Option<Res<SearchIntent>>, Option<Res<SearchView>>),
    map: Option<Res<FloorMap>>,
    frame: Res<LatestFrame>,
    robots: Query<(
        &Robot,
        &RobotPose,
        Option<&PanTiltState>,
        Option<&BaseVelocity>,
    )>,
    rooms: Query<(&Room, &SceneBelief)>,
    mut out: MessageWriter<ViewRequest>,
) {
    let Some((robot, pose, pt, vel)) = robots.iter().next() else {
        return;
    };
    let current = pt.map_or((0.0, 0.0), |p| (p.pan_rad, p.tilt_rad));
    let cfg = state.config;
    // The search publishes its view once it has started.
    let (Some(intent), Some(search)) = (intent, search) else {
        return;
    };
    // The target is found, or seen and being confirmed: look at it.
    if let Some(point) = intent.found.map(|f| f.position).or(intent.verifying) {
        let base_from_map = pose.0.to_transform().inverse();
        let t = base_from_map.transform_point(point) - robot.mount.position;
        let pan = t.y.atan2(t.x);
        let tilt = t.z.atan2(Vec2::new(t.x, t.y).length());
        let (pan, tilt) = robot.pan_tilt_limits.clamp(pan, tilt);
        out.write(ViewRequest {
            pan_rad: pan,
            tilt_rad: tilt,
        });
        return;
    }
    // Looking around: sweep the pan once across the range, then choose views again.
    let looking = intent
        .action
        .as_ref()
        .filter(|a| a.phase == SearchPhase::Dwell && a.candidate.kind.is_look_around());
    if let Some(action) = looking.filter(|_| cfg.sweep_look_arounds) {
        let fov = frame.0.as_ref().map_or(1.9, |f| {
            2.0 * (0.5 * f.intrinsics.width as f32).atan2(f.intrinsics.fx)
        });
        let reach = PanSweep::reach_rad(robot.pan_tilt_limits.pan_max_rad, fov);
        let mut sweep = state
            .sweep
            .filter(|s| s.key == action.started_s)
            .unwrap_or_else(|| PanSweep::new(action.started_s, current.0, reach));
        let request = sweep.request(current.0);
        state.sweep = Some(sweep);
        if let Some(pan) = request {
            let (pan, tilt) = robot.pan_tilt_limits.clamp(pan, cfg.sweep_tilt_rad);
            out.write(ViewRequest {
                pan_rad: pan,
                tilt_rad: tilt,
            });
            return;
        }
    }
    if state
        .last_decision_s
        .is_some_and(|t| clock.time_s - t < cfg.nbv.decide_every_s)
    {
        return;
    }
    state.last_decision_s = Some(clock.time_s);
    let Some(map) = map else { return };
    let p = Vec2::new(pose.0.x, pose.0.y);
    let room = map.rooms.room_at(p);
    let n_scenes = rooms
        .iter()
        .next()
        .map_or(1, |(_, b)| b.probabilities.len())
        .max(2);
    let scene_entropy = room
        .and_then(|r| rooms.iter().find(|(rm, _)| rm.id == r))
        .map_or(1.0, |(_, b)| b.entropy() / (n_scenes as f32).ln());
    let driving = vel.is_some_and(|v| v.linear_mps.abs() > 0.05)
        || intent
            .action
            .as_ref()
            .is_some_and(|a| a.phase == SearchPhase::Travel);
    let mut limits = robot.pan_tilt_limits;
    if driving {
        limits.pan_max_rad = limits.pan_max_rad.min(cfg.max_pan_while_driving_rad);
    }
    let surfaces: Vec<_> = search
        .surfaces
        .iter()
        .filter(|(_, s, _)| Vec2::new(s.bbox.center.x, s.bbox.center.y).distance(p) < 4.0)
        .map(|(_, s, prob)| (s.clone(), *prob))
        .collect();
    let intrinsics = frame
        .0
        .as_ref()
        .map_or(CameraIntrinsics::zed2_like(320, 240), |f| f.intrinsics);
    let ctx = ViewContext {
        pose: pose.0,
        mount: robot.mount,
        limits,
        current: limits.clamp(current.0, current.1),
        intrinsics,
        room,
        scene_entropy,
        coverage: &search.coverage,
        elsewhere: &search.elsewhere,
        surfaces: &surfaces,
        model: &search.detection,
    };
    let v = select_view(&ctx, &cfg.nbv);
    out.write(ViewRequest {
        pan_rad: v.pan_rad,
        tilt_rad: v.tilt_rad,
    });
}
