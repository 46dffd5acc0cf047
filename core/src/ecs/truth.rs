//! Ground truth, where a simulator knows it: the building as it really is (rooms with
//! their true scene class, walls, doorways, every object with its true box) and, per
//! delivered frame, which objects the camera really saw ([`FrameTruth`]).
//!
//! A simulator fills the [`WorldTruth`] resource; the oracle detector, reports, maps and
//! evaluation read it, and never the simulator itself. A real robot has none.

use crate::ecs::{Doorway, RoomId};
use crate::frames::Pose2;
use crate::geometry::OrientedBox;
use crate::mission::BuildingKind;
use crate::taxonomy::{ObjectClassId, SceneClassId};
use bevy_ecs::prelude::Resource;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Index of an object in [`BuildingTruth::objects`] (and in the simulator's world); also
/// its instance id in instance masks, plus one (0 = wall, floor or ceiling).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TruthObjectId(pub u32);

/// One room: an axis-aligned rectangle of floor with its true class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomPlan {
    /// Index (equal to its position in the building's rooms).
    pub id: RoomId,
    /// True scene class.
    pub scene: SceneClassId,
    /// Floor rectangle, min corner.
    pub min: Vec2,
    /// Floor rectangle, max corner.
    pub max: Vec2,
}

impl RoomPlan {
    /// Whether a floor point is inside.
    pub fn contains(&self, p: Vec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The footprint polygon, counter-clockwise.
    pub fn polygon(&self) -> Vec<Vec2> {
        vec![
            self.min,
            Vec2::new(self.max.x, self.min.y),
            self.max,
            Vec2::new(self.min.x, self.max.y),
        ]
    }
}

/// A straight wall as truth knows it: a box from `a` to `b` on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WallTruth {
    /// One end on the floor.
    pub a: Vec2,
    /// The other end.
    pub b: Vec2,
    /// Thickness, metres.
    pub thickness_m: f32,
    /// Height, metres (under 1 m: a raised tier of a lecture theatre).
    pub height_m: f32,
}

impl WallTruth {
    /// The wall as a gravity-aligned box.
    pub fn as_box(&self) -> OrientedBox {
        let d = self.b - self.a;
        let mid = (self.a + self.b) * 0.5;
        OrientedBox::new(
            mid.extend(self.height_m * 0.5),
            Vec3::new(d.length(), self.thickness_m, self.height_m),
            d.y.atan2(d.x),
        )
    }
}

/// One object as it really is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectTruth {
    /// Index in [`BuildingTruth::objects`].
    pub id: TruthObjectId,
    /// Class in the taxonomy.
    pub class: ObjectClassId,
    /// The room it stands in.
    pub room: RoomId,
    /// Amodal box in the map frame (what SUN RGB-D would label).
    pub bbox: OrientedBox,
    /// The object it lies on (targets and clutter on tables, ...).
    pub on: Option<TruthObjectId>,
}

/// The whole building as it really is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildingTruth {
    /// The seed it was generated from.
    pub seed: u64,
    /// Apartment or office.
    pub kind: BuildingKind,
    /// Rooms with their true scene class.
    pub rooms: Vec<RoomPlan>,
    /// Wall segments (doorways are gaps between segments).
    pub walls: Vec<WallTruth>,
    /// Openings between rooms.
    pub doorways: Vec<Doorway>,
    /// Every object, the targets included, in id order.
    pub objects: Vec<ObjectTruth>,
    /// Where the robot starts.
    pub start: Pose2,
}

/// One object seen in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VisibleObject {
    /// Which object.
    pub id: TruthObjectId,
    /// Its class.
    pub class: ObjectClassId,
    /// Pixels of it in the instance mask.
    pub pixels: u32,
    /// Visible pixels over the pixels it would cover unoccluded, 0..1.
    pub visibility: f32,
    /// Tight box around its mask pixels, in pixel-edge coordinates x1 y1 x2 y2: the top-left
    /// corner of the top-left pixel to the bottom-right corner of the bottom-right pixel, so
    /// `x2 - x1` is the width in pixels.
    pub bbox_2d: [f32; 4],
    /// Amodal 3D box in the map.
    pub box_map: OrientedBox,
    /// The same box in upright-depth coordinates (SUN RGB-D's label frame).
    pub box_upright_depth: OrientedBox,
    /// The 8 corners of the box in the camera optical frame (order of `OrientedBox::corners`).
    pub corners_optical: [Vec3; 8],
}

/// Truth for one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTruth {
    /// The room the camera is in.
    pub room: Option<RoomId>,
    /// Visible objects, by id.
    pub objects: Vec<VisibleObject>,
}

/// Ground truth of a simulated run, as a resource: the building and the truth of the
/// newest delivered frame. Absent on a real robot.
#[derive(Resource, Debug, Clone)]
pub struct WorldTruth {
    /// The building as it really is.
    pub building: Arc<BuildingTruth>,
    /// Truth of the newest delivered frame (when the simulator keeps it).
    pub latest: Option<FrameTruth>,
    /// Exposure time of that frame, mission seconds.
    pub latest_stamp_s: Option<f64>,
}

impl WorldTruth {
    /// The truth of the frame exposed at `stamp_s`, when it is the newest one kept.
    pub fn frame_at(&self, stamp_s: f64) -> Option<&FrameTruth> {
        let latest = self.latest.as_ref()?;
        (self.latest_stamp_s == Some(stamp_s)).then_some(latest)
    }
}
