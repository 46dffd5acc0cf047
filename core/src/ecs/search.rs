//! What the robot is looking for, where it believes the target is, and what the search
//! is doing: the contracts between the search planner and the plugins that read it (the
//! viewpoint selector, reports). The planner writes them; everyone else only reads.

use super::objects::ObjectId;
use super::rooms::RoomId;
use crate::coverage::CoverageGrid;
use crate::detection_model::{CameraView, DetectionModel};
use crate::frames::Pose2;
use crate::geometry::OrientedBox;
use crate::taxonomy::ObjectClassId;
use bevy_ecs::prelude::Resource;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The search target of the mission.
#[derive(Debug, Clone, PartialEq, Resource, Serialize, Deserialize)]
pub struct SearchGoal {
    /// Class of the lost thing.
    pub target: ObjectClassId,
    /// Fused confidence at which the target counts as found...
    pub confirm_confidence: f32,
    /// ...once fused from at least this many frames.
    pub confirm_frames: u32,
}

/// How near a true instance of the target a found target must be to be the target, in
/// the simulator's judgement (episodes, mission pass criteria), metres. A detector's
/// target is placed from depth within a few centimetres; one further off is something
/// else (a false target the chair stopped at).
pub const FOUND_RADIUS_M: f32 = 0.5;

/// Probability that the target lies on one support surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceBelief {
    /// The fused object that is the surface.
    pub surface: ObjectId,
    /// Its room.
    pub room: RoomId,
    /// Probability the target is there.
    pub probability: f32,
}

/// Where the target is believed to be: per room and per support surface.
#[derive(Debug, Clone, PartialEq, Resource, Default, Serialize, Deserialize)]
pub struct TargetBelief {
    /// Probability the target is in each room (sums to at most 1; the rest is "elsewhere").
    pub rooms: BTreeMap<RoomId, f32>,
    /// Probabilities on known surfaces.
    pub surfaces: Vec<SurfaceBelief>,
}

impl TargetBelief {
    /// The room with the highest probability.
    pub fn best_room(&self) -> Option<(RoomId, f32)> {
        self.rooms
            .iter()
            .map(|(r, p)| (*r, *p))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    }
}

/// A support surface the target might lie on.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceHypothesis {
    /// Its room.
    pub room: RoomId,
    /// Its class.
    pub class: ObjectClassId,
    /// Its box, map frame.
    pub bbox: OrientedBox,
    /// Best detection probability any look at its top achieved.
    pub best_pd: f32,
    /// Where its class's top that things lie on stands at most (the taxonomy's
    /// `surface_max_m`: a carrel's work surface below its panels); `None`: the box's top.
    pub surface_max_m: Option<f32>,
}

impl SurfaceHypothesis {
    /// Height of the top a target would lie on: the box's, or its class's surface height
    /// where that is lower.
    pub fn top_z(&self) -> f32 {
        let top = self.bbox.center.z + self.bbox.half_extents.z;
        self.surface_max_m.map_or(top, |m| top.min(m))
    }

    /// Points on the top a target would lie on ([`Self::top_z`]; a 3 x 3 grid, slightly
    /// inset).
    pub fn top_points(&self) -> [Vec3; 9] {
        let (ax, ay) = self.bbox.axes_2d();
        let h = self.bbox.half_extents;
        let z = self.top_z() + 0.03;
        let c = Vec2::new(self.bbox.center.x, self.bbox.center.y);
        let mut out = [Vec3::ZERO; 9];
        let mut i = 0;
        for sx in [-0.6f32, 0.0, 0.6] {
            for sy in [-0.6f32, 0.0, 0.6] {
                out[i] = (c + ax * h.x * sx + ay * h.y * sy).extend(z);
                i += 1;
            }
        }
        out
    }

    /// Detection probability of a target on the top from `camera`, averaged over the top
    /// (the target is equally likely anywhere on it), with occlusion from `depth_m`.
    pub fn detection_probability(
        &self,
        camera: &CameraView,
        depth_m: Option<&[f32]>,
        model: &DetectionModel,
    ) -> f32 {
        let pts = self.top_points();
        pts.iter()
            .map(|p| {
                let visible = depth_m.map_or(1.0, |d| model.visible_fraction(camera, d, &[*p]));
                model.probability(camera, *p, Vec3::Z, visible)
            })
            .sum::<f32>()
            / pts.len() as f32
    }
}

/// Whether the camera can pan (a viewpoint plugin inserts it); without one, a
/// look-around turns the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Resource, Default)]
pub struct CameraControl {
    /// True when a pan-tilt view selector is running.
    pub pan_tilt: bool,
}

/// The target once seen with confidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoundTarget {
    /// Where, map frame.
    pub position: Vec3,
    /// Detection confidence.
    pub confidence: f32,
    /// When it was first confirmed, mission seconds.
    pub seen_s: f64,
}

/// What an action does once the robot is there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ActionKind {
    /// Look around a room from its vantage pose.
    LookAround {
        /// The room.
        room: RoomId,
    },
    /// Look at one surface from close by.
    Inspect {
        /// The surface.
        surface: ObjectId,
        /// Its room.
        room: RoomId,
    },
    /// Look around from where the chair stands: no travel.
    LookHere {
        /// The room it stands in.
        room: RoomId,
    },
    /// Drive to the edge of the known floor and look around there (offered only while
    /// the map is being built, once no room or surface is left to search).
    Explore {
        /// The frontier's centre, map centimetres (whole numbers keep the kind `Ord`).
        frontier_cm: [i32; 2],
    },
}

impl ActionKind {
    /// A look-around (from a vantage pose or from here), as opposed to an inspection.
    pub fn is_look_around(&self) -> bool {
        matches!(
            self,
            Self::LookAround { .. } | Self::LookHere { .. } | Self::Explore { .. }
        )
    }
}

/// A candidate action with its expected gain and cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// What it is.
    pub kind: ActionKind,
    /// Where the base goes.
    pub pose: Pose2,
    /// Probability of finding the target by doing it (1 where the policy asked for no
    /// estimate, [`ActionOffer::expected_gains`]).
    pub gain: f32,
    /// Travel distance from the robot, metres.
    pub travel_m: f32,
    /// Time spent there, seconds.
    pub dwell_s: f32,
}

/// Where the current action is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchPhase {
    /// Driving to the action's pose.
    Travel,
    /// There: looking around or inspecting.
    Dwell,
}

/// The action under way, as others may read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntendedAction {
    /// What it is, and the pose the base goes to.
    pub candidate: Candidate,
    /// Travelling or dwelling.
    pub phase: SearchPhase,
    /// When it was chosen, mission seconds (a new action has a new start).
    pub started_s: f64,
}

/// What the search is doing: its current action and the target once confirmed. Written by
/// the planner at the end of `Decide` (the action) and in `Understand` (the target), so a
/// viewpoint selector in `ViewpointSet` reads the action left under way on the last tick.
#[derive(Debug, Clone, Default, PartialEq, Resource)]
pub struct SearchIntent {
    /// The action under way.
    pub action: Option<IntendedAction>,
    /// The target, once confirmed.
    pub found: Option<FoundTarget>,
    /// A target seen in too few frames to count yet: the chair holds still and the
    /// camera looks at it until it is confirmed or the look times out.
    pub verifying: Option<Vec3>,
    /// Targets confirmed that no route reached, set aside while the search went on (a
    /// detector's confirmation can be false; see `SearchTuning::max_set_aside` in the
    /// search plugin), in the order they were set aside.
    pub set_aside: Vec<Vec3>,
}

/// What a mission that ends without the target adds to its reason: the confirmed targets
/// no route reached, [`SearchIntent::set_aside`] (empty when there were none).
pub fn set_aside_note(set_aside: &[Vec3]) -> String {
    match set_aside.len() {
        0 => String::new(),
        1 => " (1 target seen out of reach, set aside)".into(),
        n => format!(" ({n} targets seen out of reach, set aside)"),
    }
}

/// What the search knows that a view selector scores views by: the floor coverage, the
/// known surfaces with the probability the target is on each, the probability it lies
/// elsewhere in each room, and the detection model. Written by the planner in
/// `Understand`; read-only for everyone else.
#[derive(Debug, Clone, Resource)]
pub struct SearchView {
    /// How well each part of each room's floor has been seen.
    pub coverage: CoverageGrid,
    /// Known support surfaces and P(target on it), in surface id order.
    pub surfaces: Vec<(ObjectId, SurfaceHypothesis, f32)>,
    /// P(target elsewhere in room: floor or undiscovered surfaces).
    pub elsewhere: BTreeMap<RoomId, f32>,
    /// The detection model the planner uses.
    pub detection: DetectionModel,
}
