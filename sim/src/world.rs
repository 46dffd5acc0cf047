//! The plain-data description of a simulated building. Deterministic generation produces
//! one from a seed; everything else (Rapier colliders, the ray-cast camera, ground truth,
//! SUN RGB-D export, map drawing) reads it. No ECS, no physics types here.
//!
//! Frames: everything is in the map frame (x, y on the floor, z up, metres). The floor
//! is the plane z = 0.

use garvey_core::ecs::{BuildingTruth, Doorway, ObjectTruth, RoomId, WallTruth};
use garvey_core::frames::{Pose2, RigidTransform};
use garvey_core::geometry::OrientedBox;
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::ObjectClassId;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Index of an object in [`SimWorld::objects`]; also its instance id in masks (+1, 0 = none).
/// The same id as the object's in core's ground truth ([`BuildingTruth`]).
pub use garvey_core::ecs::TruthObjectId as SimObjectId;

/// One room: an axis-aligned rectangle of floor with its true class (core's type, as the
/// ground truth reports it).
pub use garvey_core::ecs::RoomPlan;

/// A whole generated building.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimWorld {
    /// The seed it was generated from.
    pub seed: u64,
    /// Apartment or office.
    pub kind: BuildingKind,
    /// Rooms with their true scene class.
    pub rooms: Vec<RoomPlan>,
    /// Wall segments (doorways are gaps between segments).
    pub walls: Vec<Wall>,
    /// Openings between rooms.
    pub doorways: Vec<Doorway>,
    /// Furniture, fixtures, appliances and clutter, and the targets (class kind `target`).
    pub objects: Vec<SimObject>,
    /// Where the robot starts (the entrance).
    pub start: Pose2,
    /// Ceiling height, metres.
    pub ceiling_m: f32,
}

/// A straight wall: a box from `a` to `b` on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// One end on the floor.
    pub a: Vec2,
    /// The other end.
    pub b: Vec2,
    /// Thickness, metres.
    pub thickness_m: f32,
    /// Height, metres.
    pub height_m: f32,
    /// Surface.
    pub material: Material,
}

impl Wall {
    /// Whether the line from `p` to `q` passes through this wall ([`WallTruth::blocks`]).
    pub fn blocks(&self, p: Vec2, q: Vec2) -> bool {
        self.truth().blocks(p, q)
    }

    /// The wall as a gravity-aligned box.
    pub fn as_box(&self) -> OrientedBox {
        self.truth().as_box()
    }

    /// The wall as ground truth reports it (no material).
    pub fn truth(&self) -> WallTruth {
        WallTruth {
            a: self.a,
            b: self.b,
            thickness_m: self.thickness_m,
            height_m: self.height_m,
        }
    }
}

/// A simulated object: its class, its ground-truth box, and the primitives it is built of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimObject {
    /// Index in [`SimWorld::objects`].
    pub id: SimObjectId,
    /// Class in the taxonomy.
    pub class: ObjectClassId,
    /// The room it stands in.
    pub room: RoomId,
    /// Ground-truth amodal box in the map frame (what SUN RGB-D would label).
    pub bbox: OrientedBox,
    /// The primitives, in the map frame, that colliders and the renderer use.
    pub parts: Vec<Part>,
    /// Height of the top surface small things can lie on, when it is a support.
    pub support_top_m: Option<f32>,
    /// The object it lies on (targets and clutter on tables, ...).
    pub on: Option<SimObjectId>,
}

/// One primitive of an object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Shape in its own frame.
    pub shape: PartShape,
    /// map_from_part: where the shape sits.
    pub pose: RigidTransform,
    /// Surface appearance.
    pub material: Material,
}

/// Primitive shapes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PartShape {
    /// A box with these half-extents.
    Cuboid {
        /// Half-extents, metres.
        half_extents: Vec3,
    },
    /// A cylinder along its z axis.
    Cylinder {
        /// Radius, metres.
        radius: f32,
        /// Half the height, metres.
        half_height: f32,
    },
}

/// How a surface looks to the RGB camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Base colour, linear RGB 0..1.
    pub albedo: [f32; 3],
    /// Procedural texture on top of the albedo.
    pub texture: Texture,
}

/// Procedural textures, so a detector must learn shape rather than one colour per class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Texture {
    /// Flat colour.
    Plain,
    /// Stripes along the part's x axis with this period, metres (wood grain, fabric).
    Stripes {
        /// Period, metres.
        period_m: f32,
        /// Brightness swing, 0..1.
        contrast: f32,
    },
    /// A checker (tiles) with this cell size, metres.
    Checker {
        /// Cell size, metres.
        cell_m: f32,
        /// Brightness swing, 0..1.
        contrast: f32,
    },
    /// Value noise with this feature size, metres.
    Noise {
        /// Feature size, metres.
        scale_m: f32,
        /// Brightness swing, 0..1.
        contrast: f32,
    },
}

impl SimWorld {
    /// Whether a wall stands between `p` and `q` ([`Wall::blocks`]): a reach or a view
    /// through it is none.
    pub fn wall_between(&self, p: Vec2, q: Vec2) -> bool {
        self.walls.iter().any(|w| w.blocks(p, q))
    }

    /// The room holding a floor point.
    pub fn room_at(&self, p: Vec2) -> Option<&RoomPlan> {
        self.rooms.iter().find(|r| r.contains(p))
    }

    /// The object with this id.
    pub fn object(&self, id: SimObjectId) -> &SimObject {
        &self.objects[id.0 as usize]
    }

    /// The building as core's ground truth reports it: the same rooms, walls, doorways,
    /// objects (in id order, with their boxes bit for bit) and start, without the parts
    /// and materials only the simulator draws with.
    pub fn truth(&self) -> BuildingTruth {
        BuildingTruth {
            seed: self.seed,
            kind: self.kind,
            rooms: self.rooms.clone(),
            walls: self.walls.iter().map(Wall::truth).collect(),
            doorways: self.doorways.clone(),
            objects: self
                .objects
                .iter()
                .map(|o| ObjectTruth {
                    id: o.id,
                    class: o.class,
                    room: o.room,
                    bbox: o.bbox,
                    on: o.on,
                })
                .collect(),
            start: self.start,
        }
    }
}
