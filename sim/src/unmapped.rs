//! Obstacles the robot's map does not hold (`[plugins.world] unmapped`): a box left in
//! the way, an armchair moved since the map was made. They stand in the simulated world
//! (physics, camera, collisions) but not in the floor map handed to the robot, so only
//! what the camera sees of them (the navigation layer's live obstacle layer) keeps the
//! chair off them.

use crate::world::{Material, Part, PartShape, SimObject, SimObjectId, SimWorld, Texture};
use garvey_core::frames::RigidTransform;
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::Taxonomy;
use glam::{Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// One obstacle the map lacks, placed relative to the chair's start pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnmappedObstacle {
    /// How far ahead of the start pose its centre stands, metres.
    pub ahead_m: f32,
    /// How far to the start pose's left (negative: right), metres.
    #[serde(default)]
    pub left_m: f32,
    /// Length (along the start heading), width and height, metres.
    #[serde(default = "default_size")]
    pub size_m: [f32; 3],
}

fn default_size() -> [f32; 3] {
    [0.5, 0.5, 0.8]
}

impl UnmappedObstacle {
    /// Why it cannot be placed, if it cannot: sizes from 5 cm to 3 m, finite offsets
    /// within 20 m.
    pub fn check(&self) -> Result<(), String> {
        if !self
            .size_m
            .iter()
            .all(|s| s.is_finite() && (0.05..=3.0).contains(s))
        {
            return Err(format!("size_m {:?}: each within 0.05..3 m", self.size_m));
        }
        if !(self.ahead_m.is_finite()
            && self.left_m.is_finite()
            && self.ahead_m.abs() <= 20.0
            && self.left_m.abs() <= 20.0)
        {
            return Err(format!(
                "ahead_m {} and left_m {}: within 20 m of the start",
                self.ahead_m, self.left_m
            ));
        }
        Ok(())
    }
}

/// `world` with the obstacles added as boxes (class `box`, in the room that holds them,
/// grey cardboard), facing the start heading.
pub fn with_unmapped(world: &SimWorld, obstacles: &[UnmappedObstacle]) -> SimWorld {
    let mut out = world.clone();
    let start = world.start;
    let (sin, cos) = start.yaw.sin_cos();
    let forward = Vec2::new(cos, sin);
    let left = Vec2::new(-sin, cos);
    let class = Taxonomy::embedded()
        .object_id("box")
        .expect("the embedded taxonomy has `box`");
    for o in obstacles {
        let c = Vec2::new(start.x, start.y) + forward * o.ahead_m + left * o.left_m;
        let size = Vec3::from_array(o.size_m);
        let center = Vec3::new(c.x, c.y, size.z * 0.5);
        let room = world
            .room_at(c)
            .or_else(|| world.rooms.first())
            .map_or(garvey_core::ecs::RoomId(0), |r| r.id);
        let id = SimObjectId(out.objects.len() as u32);
        out.objects.push(SimObject {
            id,
            class,
            room,
            bbox: OrientedBox::new(center, size, start.yaw),
            parts: vec![Part {
                shape: PartShape::Cuboid {
                    half_extents: size * 0.5,
                },
                pose: RigidTransform::new(Quat::from_rotation_z(start.yaw), center),
                material: Material {
                    albedo: [0.55, 0.42, 0.28],
                    texture: Texture::Plain,
                },
            }],
            support_top_m: None,
            on: None,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{BuildingSpec, generate};
    use garvey_core::ecs::CellState;
    use garvey_core::mission::BuildingKind;

    #[test]
    fn an_unmapped_box_stands_ahead_of_the_start_in_the_world_but_not_in_its_map() {
        let world = generate(
            &BuildingSpec::new(BuildingKind::Apartment, 3),
            &Taxonomy::embedded(),
        )
        .unwrap();
        let o = UnmappedObstacle {
            ahead_m: 1.5,
            left_m: 0.0,
            size_m: default_size(),
        };
        assert!(o.check().is_ok());
        let with = with_unmapped(&world, &[o]);
        assert_eq!(with.objects.len(), world.objects.len() + 1);
        let b = with.objects.last().unwrap().bbox;
        let s = world.start;
        let expect = Vec2::new(s.x, s.y) + Vec2::new(s.yaw.cos(), s.yaw.sin()) * 1.5;
        assert!(b.center.truncate().distance(expect) < 1e-4);
        // The world with it rasterises it; the map made from the world without it does not.
        let (cx, cy) = {
            let m = with.floor_map(0.05);
            let (x, y) = m.grid.cell_of(expect).unwrap();
            assert_eq!(m.grid.get(x, y), CellState::Occupied);
            (x, y)
        };
        assert_ne!(world.floor_map(0.05).grid.get(cx, cy), CellState::Occupied);
        let bad = UnmappedObstacle {
            size_m: [0.5, f32::NAN, 0.8],
            ..o
        };
        assert!(bad.check().unwrap_err().contains("size_m"));
    }
}
