//! Ground truth, where a simulator knows it: the building as it really is (rooms with
//! their true scene class, walls, doorways, every object with its true box) and, per
//! delivered frame, which objects the camera really saw ([`FrameTruth`]).
//!
//! A simulator fills the [`WorldTruth`] resource; the oracle detector, reports, maps and
//! evaluation read it, and never the simulator itself. A real robot has none.

use crate::ecs::{Doorway, RoomId, RoomRegion};
use crate::frames::Pose2;
use crate::geometry::OrientedBox;
use crate::mission::BuildingKind;
use crate::taxonomy::{ObjectClassId, SceneClassId};
use bevy_ecs::prelude::Resource;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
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
    /// Whether the straight line from `p` to `q` passes through the wall (crosses its
    /// centre line; a low wall, under 1 m, is reached over). Ends on the line do not count.
    pub fn blocks(&self, p: Vec2, q: Vec2) -> bool {
        if self.height_m < 1.0 {
            return false;
        }
        let (a, b) = (self.a, self.b);
        let side = |o: Vec2, d: Vec2, x: Vec2| d.perp_dot(x - o);
        side(a, b - a, p) * side(a, b - a, q) < 0.0 && side(p, q - p, a) * side(p, q - p, b) < 0.0
    }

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

impl BuildingTruth {
    /// Whether a wall stands between `p` and `q` ([`WallTruth::blocks`]): a reach or a
    /// view through it is none.
    pub fn wall_between(&self, p: Vec2, q: Vec2) -> bool {
        self.walls.iter().any(|w| w.blocks(p, q))
    }

    /// The true room a map's room stands for: the one holding most of it (sampled on a
    /// 0.25 m lattice over the region's bounds). With the generator's own plan that is
    /// the room of the same id; with rooms garvey segmented itself, ids differ, and this
    /// is how reports and the scene oracle still name the true scene. `None` when no
    /// sample falls in any true room.
    pub fn room_matching(&self, region: &RoomRegion) -> Option<&RoomPlan> {
        const STEP_M: f32 = 0.25;
        let (lo, hi) = region.polygon.iter().fold(
            (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let mut votes = vec![0u32; self.rooms.len()];
        let (nx, ny) = (
            ((hi.x - lo.x) / STEP_M) as usize,
            ((hi.y - lo.y) / STEP_M) as usize,
        );
        for j in 0..=ny {
            for i in 0..=nx {
                let p = lo + Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * STEP_M;
                if !region.contains(p) {
                    continue;
                }
                if let Some(k) = self.rooms.iter().position(|r| r.contains(p)) {
                    votes[k] += 1;
                }
            }
        }
        let (best, &n) = votes
            .iter()
            .enumerate()
            .max_by_key(|(k, n)| (**n, Reverse(*k)))?;
        (n > 0).then(|| &self.rooms[best])
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_blocks_the_lines_through_it_and_not_those_past_its_ends() {
        let wall = |height_m| WallTruth {
            a: Vec2::new(4.0, 0.0),
            b: Vec2::new(4.0, 1.5),
            thickness_m: 0.1,
            height_m,
        };
        let (w, low) = (wall(2.6), wall(0.6));
        assert!(w.blocks(Vec2::new(3.3, 0.7), Vec2::new(4.3, 0.7)));
        assert!(
            w.blocks(Vec2::new(4.3, 0.7), Vec2::new(3.3, 0.2)),
            "either way"
        );
        assert!(
            !w.blocks(Vec2::new(3.3, 1.9), Vec2::new(4.6, 1.9)),
            "past its end: a doorway"
        );
        assert!(
            !w.blocks(Vec2::new(4.3, 0.2), Vec2::new(4.3, 1.2)),
            "along one side"
        );
        assert!(
            !low.blocks(Vec2::new(3.3, 0.7), Vec2::new(4.3, 0.7)),
            "reached over"
        );
    }

    fn two_true_rooms() -> BuildingTruth {
        let plan = |id, x: f32, scene| RoomPlan {
            id: RoomId(id),
            scene: SceneClassId(scene),
            min: Vec2::new(x, 0.0),
            max: Vec2::new(x + 4.0, 4.0),
        };
        BuildingTruth {
            seed: 1,
            kind: BuildingKind::Apartment,
            rooms: vec![plan(0, 0.0, 3), plan(1, 4.0, 5)],
            walls: Vec::new(),
            doorways: Vec::new(),
            objects: Vec::new(),
            start: Pose2::new(0.0, 0.0, 0.0),
        }
    }

    #[test]
    fn a_segmented_room_maps_to_the_true_room_holding_most_of_it() {
        let truth = two_true_rooms();
        // Spills 0.5 m over the wall into room 0, but lies mostly in room 1.
        let region = RoomRegion {
            id: RoomId(7),
            polygon: vec![
                Vec2::new(3.5, 0.0),
                Vec2::new(8.0, 0.0),
                Vec2::new(8.0, 4.0),
                Vec2::new(3.5, 4.0),
            ],
        };
        assert_eq!(truth.room_matching(&region).map(|r| r.id), Some(RoomId(1)));
        let outside = RoomRegion {
            id: RoomId(8),
            polygon: vec![
                Vec2::new(20.0, 0.0),
                Vec2::new(21.0, 0.0),
                Vec2::new(21.0, 1.0),
            ],
        };
        assert!(truth.room_matching(&outside).is_none());
    }
}
