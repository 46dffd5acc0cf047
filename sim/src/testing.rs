//! Hand-made worlds for tests and benchmarks: a bare walled room, and a furnished living /
//! dining room of about 170 primitives. They do not depend on the procedural generator,
//! so the camera, physics and ground truth can be tested on worlds whose every number is
//! known.

use crate::world::{
    Material, Part, PartShape, RoomPlan, SimObject, SimObjectId, SimWorld, Texture, Wall,
};
use garvey_core::ecs::RoomId;
use garvey_core::frames::{Pose2, RigidTransform};
use garvey_core::geometry::{Aabb, OrientedBox};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{SceneClassId, Taxonomy};
use glam::{Quat, Vec2, Vec3};

/// Wall height of the fixtures, metres.
pub const WALL_HEIGHT_M: f32 = 2.6;
/// Wall thickness of the fixtures, metres.
pub const WALL_THICKNESS_M: f32 = 0.1;

/// A plain painted wall.
pub fn wall_material() -> Material {
    Material {
        albedo: [0.78, 0.76, 0.70],
        texture: Texture::Noise {
            scale_m: 0.4,
            contrast: 0.08,
        },
    }
}

/// An empty rectangular room `[0, size.x] x [0, size.y]`, walls centred on its edges,
/// with a 0.9 m doorway gap in the wall at y = 0 starting at x = 0.5. The robot starts at
/// the centre facing +x.
pub fn walled_room(size: Vec2) -> SimWorld {
    let m = wall_material();
    let wall = |a: Vec2, b: Vec2| Wall {
        a,
        b,
        thickness_m: WALL_THICKNESS_M,
        height_m: WALL_HEIGHT_M,
        material: m,
    };
    let (w, h) = (size.x, size.y);
    let walls = vec![
        wall(Vec2::new(0.0, 0.0), Vec2::new(0.5, 0.0)),
        wall(Vec2::new(1.4, 0.0), Vec2::new(w, 0.0)),
        wall(Vec2::new(w, 0.0), Vec2::new(w, h)),
        wall(Vec2::new(w, h), Vec2::new(0.0, h)),
        wall(Vec2::new(0.0, h), Vec2::new(0.0, 0.0)),
    ];
    let scene = Taxonomy::embedded()
        .scene_id("living_room")
        .unwrap_or(SceneClassId(0));
    SimWorld {
        seed: 0,
        kind: BuildingKind::Apartment,
        rooms: vec![RoomPlan {
            id: RoomId(0),
            scene,
            min: Vec2::ZERO,
            max: size,
        }],
        walls,
        doorways: Vec::new(),
        objects: Vec::new(),
        start: Pose2::new(w * 0.5, h * 0.5, 0.0),
        ceiling_m: WALL_HEIGHT_M,
    }
}

/// Builds one object from parts given in the object's own frame (origin on the floor).
pub struct ObjectBuilder {
    class: &'static str,
    map_from_object: RigidTransform,
    parts: Vec<Part>,
    on: Option<SimObjectId>,
    support_top_m: Option<f32>,
}

impl ObjectBuilder {
    /// An object of `class` standing at `at` (floor point, or a point on a support) turned by `yaw`.
    pub fn new(class: &'static str, at: Vec3, yaw: f32) -> Self {
        Self {
            class,
            map_from_object: RigidTransform::from_yaw_translation(yaw, at),
            parts: Vec::new(),
            on: None,
            support_top_m: None,
        }
    }

    /// Adds a box with full `size` centred at `center` (object frame).
    pub fn cuboid(mut self, center: Vec3, size: Vec3, material: Material) -> Self {
        self.push(
            PartShape::Cuboid {
                half_extents: size * 0.5,
            },
            center,
            Quat::IDENTITY,
            material,
        );
        self
    }

    /// Adds an upright cylinder centred at `center` (object frame).
    pub fn cylinder(mut self, center: Vec3, radius: f32, height: f32, material: Material) -> Self {
        self.push(
            PartShape::Cylinder {
                radius,
                half_height: height * 0.5,
            },
            center,
            Quat::IDENTITY,
            material,
        );
        self
    }

    /// Marks the object as lying on another one.
    pub fn on(mut self, id: SimObjectId) -> Self {
        self.on = Some(id);
        self
    }

    /// Marks a support surface at this height above the floor.
    pub fn support(mut self, top_m: f32) -> Self {
        self.support_top_m = Some(top_m);
        self
    }

    fn push(&mut self, shape: PartShape, center: Vec3, rot: Quat, material: Material) {
        let pose = self
            .map_from_object
            .then_from(&RigidTransform::new(rot, center));
        self.parts.push(Part {
            shape,
            pose,
            material,
        });
    }

    /// Finishes into world `w`, computing the amodal box from the parts, and returns its id.
    pub fn add_to(self, w: &mut SimWorld, room: RoomId) -> SimObjectId {
        let object_from_map = self.map_from_object.inverse();
        let mut points = Vec::new();
        for p in &self.parts {
            let he = match p.shape {
                PartShape::Cuboid { half_extents } => half_extents,
                PartShape::Cylinder {
                    radius,
                    half_height,
                } => Vec3::new(radius, radius, half_height),
            };
            for i in 0..8 {
                let s = Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                );
                points.push(object_from_map.transform_point(p.pose.transform_point(s * he)));
            }
        }
        let local = Aabb::from_points(points).expect("an object has at least one part");
        let yaw = self.map_from_object.yaw();
        let bbox = OrientedBox {
            center: self.map_from_object.transform_point(local.center()),
            half_extents: local.size() * 0.5,
            yaw,
        };
        let class = Taxonomy::embedded()
            .object_id(self.class)
            .unwrap_or_else(|e| panic!("fixture class: {e}"));
        let id = SimObjectId(w.objects.len() as u32);
        w.objects.push(SimObject {
            id,
            class,
            room,
            bbox,
            parts: self.parts,
            support_top_m: self.support_top_m,
            on: self.on,
        });
        id
    }
}

fn mat(albedo: [f32; 3], texture: Texture) -> Material {
    Material { albedo, texture }
}

fn wood() -> Material {
    mat(
        [0.45, 0.28, 0.14],
        Texture::Stripes {
            period_m: 0.03,
            contrast: 0.25,
        },
    )
}

fn fabric(albedo: [f32; 3]) -> Material {
    mat(
        albedo,
        Texture::Noise {
            scale_m: 0.05,
            contrast: 0.3,
        },
    )
}

fn plain(albedo: [f32; 3]) -> Material {
    mat(albedo, Texture::Plain)
}

/// A table: a top and four legs.
fn table(at: Vec3, yaw: f32, size: Vec3) -> ObjectBuilder {
    let top = 0.04;
    let leg = 0.05;
    let mut b = ObjectBuilder::new("table", at, yaw).cuboid(
        Vec3::new(0.0, 0.0, size.z - top * 0.5),
        Vec3::new(size.x, size.y, top),
        wood(),
    );
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        b = b.cuboid(
            Vec3::new(
                sx * (size.x * 0.5 - leg),
                sy * (size.y * 0.5 - leg),
                (size.z - top) * 0.5,
            ),
            Vec3::new(leg, leg, size.z - top),
            wood(),
        );
    }
    b.support(size.z)
}

/// A chair: seat, back and four legs; faces its +x.
fn chair(at: Vec3, yaw: f32, cloth: Material) -> ObjectBuilder {
    let (w, seat_h) = (0.45, 0.46);
    let mut b = ObjectBuilder::new("chair", at, yaw)
        .cuboid(
            Vec3::new(0.0, 0.0, seat_h - 0.03),
            Vec3::new(w, w, 0.06),
            cloth,
        )
        .cuboid(
            Vec3::new(-w * 0.5 + 0.02, 0.0, seat_h + 0.22),
            Vec3::new(0.04, w, 0.44),
            cloth,
        );
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        b = b.cylinder(
            Vec3::new(
                sx * (w * 0.5 - 0.03),
                sy * (w * 0.5 - 0.03),
                (seat_h - 0.06) * 0.5,
            ),
            0.018,
            seat_h - 0.06,
            plain([0.15, 0.15, 0.16]),
        );
    }
    b
}

/// A bookshelf against a wall (its back along -x): sides, back, five boards.
fn bookshelf(at: Vec3, yaw: f32) -> ObjectBuilder {
    let (d, w, h) = (0.32, 0.9, 1.9);
    let m = mat(
        [0.62, 0.50, 0.36],
        Texture::Stripes {
            period_m: 0.02,
            contrast: 0.15,
        },
    );
    let mut b = ObjectBuilder::new("bookshelf", at, yaw)
        .cuboid(
            Vec3::new(0.0, -w * 0.5 + 0.01, h * 0.5),
            Vec3::new(d, 0.02, h),
            m,
        )
        .cuboid(
            Vec3::new(0.0, w * 0.5 - 0.01, h * 0.5),
            Vec3::new(d, 0.02, h),
            m,
        )
        .cuboid(
            Vec3::new(-d * 0.5 + 0.005, 0.0, h * 0.5),
            Vec3::new(0.01, w, h),
            m,
        );
    for i in 0..5 {
        b = b.cuboid(
            Vec3::new(0.0, 0.0, 0.02 + i as f32 * 0.45),
            Vec3::new(d, w - 0.04, 0.02),
            m,
        );
    }
    b.support(h)
}

/// The furnished fixture: a 7 x 5.5 m living/dining room with a dining table and six
/// chairs, two bookshelves full of books, a sofa, a coffee table, a desk with a monitor,
/// a cabinet, plants, a lamp, a bin, and targets (keys, mug, phone) on surfaces. About 30
/// objects and 170 primitives.
pub fn furnished_room() -> SimWorld {
    let mut w = walled_room(Vec2::new(7.0, 5.5));
    let r = RoomId(0);
    let z = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    // Dining table and chairs.
    let t = table(z(4.6, 3.6), 0.0, Vec3::new(1.6, 0.9, 0.75)).add_to(&mut w, r);
    let cloths = [
        fabric([0.55, 0.12, 0.10]),
        fabric([0.20, 0.30, 0.55]),
        fabric([0.30, 0.45, 0.25]),
    ];
    for (i, (dx, dy, yaw)) in [
        (-0.4, -0.75, std::f32::consts::FRAC_PI_2),
        (0.4, -0.75, std::f32::consts::FRAC_PI_2),
        (-0.4, 0.75, -std::f32::consts::FRAC_PI_2),
        (0.4, 0.75, -std::f32::consts::FRAC_PI_2),
        (-1.1, 0.0, 0.0),
        (1.1, 0.0, std::f32::consts::PI),
    ]
    .into_iter()
    .enumerate()
    {
        chair(z(4.6 + dx, 3.6 + dy), yaw, cloths[i % 3]).add_to(&mut w, r);
    }
    // Bookshelves along the x = 0 wall, with books.
    for y in [1.8, 2.8] {
        let s = bookshelf(z(0.22, y), 0.0).add_to(&mut w, r);
        for shelf in 0..4 {
            let mut b =
                ObjectBuilder::new("books", Vec3::new(0.22, y, 0.03 + shelf as f32 * 0.45), 0.0)
                    .on(s);
            for k in 0..6 {
                let hgt = 0.2 + 0.02 * ((k * 7 + shelf * 3) % 5) as f32;
                let colour = [
                    0.2 + 0.12 * ((k + shelf) % 5) as f32,
                    0.15 + 0.1 * ((k * 3) % 4) as f32,
                    0.2 + 0.15 * ((k * 2 + shelf) % 3) as f32,
                ];
                b = b.cuboid(
                    Vec3::new(0.0, -0.3 + k as f32 * 0.055, hgt * 0.5),
                    Vec3::new(0.22, 0.045, hgt),
                    plain(colour),
                );
            }
            b.add_to(&mut w, r);
        }
    }
    // Sofa facing +y at the y = 0 side, a coffee table before it.
    let sofa_cloth = fabric([0.35, 0.33, 0.40]);
    let mut sofa = ObjectBuilder::new("sofa", z(3.0, 0.55), std::f32::consts::FRAC_PI_2)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.22),
            Vec3::new(0.85, 2.0, 0.3),
            sofa_cloth,
        )
        .cuboid(
            Vec3::new(-0.35, 0.0, 0.6),
            Vec3::new(0.15, 2.0, 0.5),
            sofa_cloth,
        )
        .cuboid(
            Vec3::new(0.0, -0.95, 0.4),
            Vec3::new(0.85, 0.12, 0.3),
            sofa_cloth,
        )
        .cuboid(
            Vec3::new(0.0, 0.95, 0.4),
            Vec3::new(0.85, 0.12, 0.3),
            sofa_cloth,
        );
    for k in 0..3 {
        sofa = sofa.cuboid(
            Vec3::new(0.05, -0.6 + k as f32 * 0.6, 0.42),
            Vec3::new(0.6, 0.58, 0.1),
            fabric([0.40, 0.38, 0.46]),
        );
    }
    sofa.support(0.47).add_to(&mut w, r);
    let ct = table(z(3.0, 1.6), 0.0, Vec3::new(1.0, 0.55, 0.42));
    let ct = ObjectBuilder {
        class: "coffee_table",
        ..ct
    }
    .add_to(&mut w, r);
    // Desk with a monitor and a keyboard in the corner.
    let desk = ObjectBuilder::new("desk", z(6.55, 1.0), std::f32::consts::PI)
        .cuboid(Vec3::new(0.0, 0.0, 0.73), Vec3::new(0.7, 1.4, 0.04), wood())
        .cuboid(
            Vec3::new(0.0, -0.68, 0.355),
            Vec3::new(0.7, 0.03, 0.71),
            wood(),
        )
        .cuboid(
            Vec3::new(0.0, 0.68, 0.355),
            Vec3::new(0.7, 0.03, 0.71),
            wood(),
        )
        .cuboid(Vec3::new(0.1, 0.45, 0.6), Vec3::new(0.5, 0.4, 0.15), wood())
        .support(0.75)
        .add_to(&mut w, r);
    ObjectBuilder::new("monitor", Vec3::new(6.75, 1.0, 0.75), std::f32::consts::PI)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.01),
            Vec3::new(0.2, 0.25, 0.02),
            plain([0.1, 0.1, 0.1]),
        )
        .cylinder(Vec3::new(0.0, 0.0, 0.12), 0.02, 0.2, plain([0.1, 0.1, 0.1]))
        .cuboid(
            Vec3::new(0.0, 0.0, 0.38),
            Vec3::new(0.03, 0.6, 0.36),
            plain([0.05, 0.05, 0.06]),
        )
        .on(desk)
        .add_to(&mut w, r);
    ObjectBuilder::new("keyboard", Vec3::new(6.45, 1.0, 0.75), std::f32::consts::PI)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.012),
            Vec3::new(0.15, 0.45, 0.025),
            plain([0.2, 0.2, 0.22]),
        )
        .on(desk)
        .add_to(&mut w, r);
    // A cabinet with doors and handles.
    ObjectBuilder::new("cabinet", z(6.7, 4.4), std::f32::consts::PI)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.45),
            Vec3::new(0.5, 1.0, 0.9),
            plain([0.85, 0.85, 0.82]),
        )
        .cuboid(
            Vec3::new(0.255, -0.25, 0.45),
            Vec3::new(0.01, 0.48, 0.85),
            plain([0.80, 0.80, 0.78]),
        )
        .cuboid(
            Vec3::new(0.255, 0.25, 0.45),
            Vec3::new(0.01, 0.48, 0.85),
            plain([0.80, 0.80, 0.78]),
        )
        .cylinder(
            Vec3::new(0.27, -0.05, 0.6),
            0.01,
            0.12,
            plain([0.6, 0.6, 0.6]),
        )
        .cylinder(
            Vec3::new(0.27, 0.05, 0.6),
            0.01,
            0.12,
            plain([0.6, 0.6, 0.6]),
        )
        .support(0.9)
        .add_to(&mut w, r);
    // Plants, a lamp, a bin.
    for (x, y) in [(0.4, 0.4), (6.6, 5.1), (0.4, 5.1)] {
        ObjectBuilder::new("plant", z(x, y), 0.0)
            .cylinder(
                Vec3::new(0.0, 0.0, 0.15),
                0.15,
                0.3,
                plain([0.55, 0.30, 0.20]),
            )
            .cylinder(
                Vec3::new(0.0, 0.0, 0.6),
                0.25,
                0.6,
                fabric([0.15, 0.45, 0.12]),
            )
            .add_to(&mut w, r);
    }
    ObjectBuilder::new("lamp", z(1.6, 0.4), 0.0)
        .cylinder(
            Vec3::new(0.0, 0.0, 0.015),
            0.15,
            0.03,
            plain([0.2, 0.2, 0.2]),
        )
        .cylinder(
            Vec3::new(0.0, 0.0, 0.8),
            0.015,
            1.55,
            plain([0.7, 0.7, 0.7]),
        )
        .cylinder(
            Vec3::new(0.0, 0.0, 1.55),
            0.2,
            0.3,
            fabric([0.95, 0.9, 0.75]),
        )
        .add_to(&mut w, r);
    ObjectBuilder::new("garbage_bin", z(6.0, 0.3), 0.0)
        .cylinder(Vec3::new(0.0, 0.0, 0.2), 0.14, 0.4, plain([0.3, 0.3, 0.32]))
        .add_to(&mut w, r);
    // Targets and clutter on surfaces.
    ObjectBuilder::new("mug", Vec3::new(4.3, 3.5, 0.75), 0.3)
        .cylinder(
            Vec3::new(0.0, 0.0, 0.05),
            0.04,
            0.1,
            plain([0.9, 0.9, 0.95]),
        )
        .cuboid(
            Vec3::new(0.05, 0.0, 0.05),
            Vec3::new(0.02, 0.01, 0.06),
            plain([0.9, 0.9, 0.95]),
        )
        .on(t)
        .add_to(&mut w, r);
    ObjectBuilder::new("keys", Vec3::new(3.1, 1.6, 0.42), 0.7)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.005),
            Vec3::new(0.07, 0.03, 0.01),
            plain([0.75, 0.7, 0.4]),
        )
        .on(ct)
        .add_to(&mut w, r);
    ObjectBuilder::new("phone", Vec3::new(6.4, 0.6, 0.75), 1.2)
        .cuboid(
            Vec3::new(0.0, 0.0, 0.005),
            Vec3::new(0.15, 0.075, 0.01),
            plain([0.05, 0.05, 0.08]),
        )
        .on(desk)
        .add_to(&mut w, r);
    for k in 0..4 {
        ObjectBuilder::new("bottle", Vec3::new(4.9 + 0.12 * k as f32, 3.8, 0.75), 0.0)
            .cylinder(
                Vec3::new(0.0, 0.0, 0.12),
                0.035,
                0.24,
                plain([0.1, 0.4 + 0.1 * k as f32, 0.15]),
            )
            .cylinder(
                Vec3::new(0.0, 0.0, 0.28),
                0.012,
                0.08,
                plain([0.1, 0.4, 0.15]),
            )
            .on(t)
            .add_to(&mut w, r);
    }
    w.start = Pose2::new(2.0, 3.2, 0.0);
    w
}

/// Number of primitives (parts) of every object in a world.
pub fn part_count(w: &SimWorld) -> usize {
    w.objects.iter().map(|o| o.parts.len()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn furnished_room_is_typical() {
        let w = furnished_room();
        let n = part_count(&w) + w.walls.len();
        assert!(n >= 150, "{n} primitives");
        for o in &w.objects {
            assert!(o.bbox.is_valid(), "{:?}", o.class);
            assert!(w.rooms[0].contains(o.bbox.center.truncate()));
        }
    }
}
