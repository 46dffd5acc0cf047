//! The furniture library: every object class of the taxonomy built from composite
//! primitives (cuboids and upright cylinders), with sizes that vary per instance around
//! realistic means and materials drawn from per-class palettes that overlap between
//! classes, so neither size nor colour alone identifies a class.
//!
//! Local frame of a [`Template`]: origin at the centre of the footprint on the floor (or on
//! the support it will stand on), **x = the object's front** (a chair's sitter looks along
//! +x, a bed's foot is at +x, a desk's user sits on the +x side; the back goes against a
//! wall), y = its width, z up. The ground-truth box therefore has x = depth, y = width,
//! z = height, which is SUN RGB-D's (l, w, h) order: the ten classes with a SUN RGB-D mean
//! size (`../shared/DATA.md`) use it as their mean.

use crate::world::{Material, Part, PartShape, Texture};
use garvey_core::frames::RigidTransform;
use garvey_core::taxonomy::FRUSTUM_POINTNET_CLASSES;
use glam::{Quat, Vec2, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The classes the library builds besides the ten Frustum PointNet classes (which come
/// first in the taxonomy), in taxonomy order.
const MORE_LIBRARY_CLASSES: &[&str] = &[
    "sofa_chair",
    "coffee_table",
    "end_table",
    "shelf",
    "cabinet",
    "file_cabinet",
    "wardrobe",
    "counter",
    "stool",
    "bench",
    "ottoman",
    "tv_stand",
    "podium",
    "whiteboard",
    "locker",
    "coat_rack",
    "ping_pong_table",
    "pool_table",
    "key_dish",
    "sink",
    "shower",
    "mirror",
    "fridge",
    "stove",
    "microwave",
    "dishwasher",
    "washing_machine",
    "tv",
    "monitor",
    "computer",
    "keyboard",
    "laptop",
    "printer",
    "projector",
    "lamp",
    "vending_machine",
    "water_dispenser",
    "coffee_machine",
    "pillow",
    "books",
    "plant",
    "garbage_bin",
    "box",
    "towel",
    "bottle",
    "picture",
    "keys",
    "phone",
    "wallet",
    "remote",
    "glasses",
    "mug",
];

/// SUN RGB-D mean full sizes (depth l, width w, height h; metres) of the ten Frustum
/// PointNets classes, in the order of [`FRUSTUM_POINTNET_CLASSES`], from `../shared/DATA.md`.
pub const SUNRGBD_MEAN_SIZE: [[f32; 3]; 10] = [
    [0.766, 1.398, 0.473],
    [2.114, 1.620, 0.927],
    [0.405, 1.071, 1.689],
    [0.592, 0.553, 0.827],
    [0.695, 1.346, 0.736],
    [0.529, 1.003, 1.173],
    [0.501, 0.632, 0.683],
    [0.924, 1.867, 0.845],
    [0.791, 1.280, 0.718],
    [0.699, 0.454, 0.756],
];

/// The SUN RGB-D mean size of a class, when it has one.
pub fn sunrgbd_mean_size(class: &str) -> Option<Vec3> {
    FRUSTUM_POINTNET_CLASSES
        .iter()
        .position(|c| *c == class)
        .map(|i| Vec3::from_array(SUNRGBD_MEAN_SIZE[i]))
}

/// A horizontal area things can lie on, in the template's local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Height above the template's base, metres.
    pub z_m: f32,
    /// Min corner of the usable rectangle.
    pub min: Vec2,
    /// Max corner.
    pub max: Vec2,
    /// Free height above it (a shelf board under the next one), metres.
    pub clearance_m: f32,
}

/// One object instance before it is placed: its parts in the local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// Taxonomy class name.
    pub class: &'static str,
    /// Parts, local frame (footprint centred on the origin, base at z = 0).
    pub parts: Vec<Part>,
    /// Full size of the tight box of the parts (x depth, y width, z height).
    pub size: Vec3,
    /// Areas other things can lie on; the first is the top (`support_top_m`).
    pub surfaces: Vec<Surface>,
}

/// Requests a layout grammar may make of an instance; `None` leaves the library's choice.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SizeHint {
    /// Depth (local x), metres.
    pub depth_m: Option<f32>,
    /// Width (local y), metres.
    pub width_m: Option<f32>,
    /// Height, metres.
    pub height_m: Option<f32>,
    /// A round top (tables) or a table-top variant (lamps, plants).
    pub round: bool,
    /// The small variant (table lamp instead of floor lamp, pot plant instead of a tall one).
    pub small: bool,
}

impl SizeHint {
    /// A hint fixing depth and width.
    pub fn footprint(depth_m: f32, width_m: f32) -> Self {
        Self {
            depth_m: Some(depth_m),
            width_m: Some(width_m),
            ..Self::default()
        }
    }

    /// A hint asking for the small variant.
    pub fn small() -> Self {
        Self {
            small: true,
            ..Self::default()
        }
    }

    /// A hint asking for a round variant of this diameter.
    pub fn round(diameter_m: f32) -> Self {
        Self {
            depth_m: Some(diameter_m),
            width_m: Some(diameter_m),
            round: true,
            ..Self::default()
        }
    }
}

/// A uniform sample in `[a, b)` (`a` when the range is empty).
pub(crate) fn uniform(rng: &mut ChaCha8Rng, a: f32, b: f32) -> f32 {
    a + (b - a) * rng.random::<f32>()
}

/// `mean` varied by up to `rel` either way.
fn vary(rng: &mut ChaCha8Rng, mean: f32, rel: f32) -> f32 {
    mean * uniform(rng, 1.0 - rel, 1.0 + rel)
}

// Palettes: linear RGB base colours. Classes draw from several and share them, so that a
// brown thing may be a table, a chair, a shelf or a bed.
const WOOD: &[[f32; 3]] = &[
    [0.55, 0.38, 0.22],
    [0.70, 0.52, 0.33],
    [0.40, 0.26, 0.15],
    [0.82, 0.68, 0.48],
    [0.30, 0.20, 0.12],
    [0.62, 0.45, 0.30],
];
const NEUTRAL: &[[f32; 3]] = &[
    [0.92, 0.92, 0.90],
    [0.78, 0.78, 0.76],
    [0.55, 0.55, 0.57],
    [0.30, 0.30, 0.32],
    [0.15, 0.15, 0.16],
    [0.85, 0.82, 0.75],
];
const FABRIC: &[[f32; 3]] = &[
    [0.35, 0.40, 0.55],
    [0.60, 0.25, 0.20],
    [0.30, 0.50, 0.35],
    [0.70, 0.65, 0.55],
    [0.45, 0.45, 0.45],
    [0.20, 0.25, 0.35],
    [0.65, 0.55, 0.30],
    [0.50, 0.30, 0.45],
];
const METAL: &[[f32; 3]] = &[
    [0.62, 0.63, 0.66],
    [0.30, 0.30, 0.32],
    [0.82, 0.82, 0.84],
    [0.12, 0.12, 0.13],
];
const CERAMIC: &[[f32; 3]] = &[[0.95, 0.95, 0.94], [0.88, 0.90, 0.92], [0.90, 0.87, 0.80]];
const BRIGHT: &[[f32; 3]] = &[
    [0.80, 0.15, 0.12],
    [0.15, 0.35, 0.75],
    [0.90, 0.75, 0.15],
    [0.20, 0.60, 0.30],
    [0.85, 0.45, 0.10],
    [0.55, 0.20, 0.60],
    [0.10, 0.10, 0.10],
    [0.90, 0.90, 0.90],
];
const PLANT: &[[f32; 3]] = &[[0.18, 0.42, 0.16], [0.25, 0.50, 0.20], [0.12, 0.32, 0.14]];
const SCREEN: &[[f32; 3]] = &[[0.04, 0.04, 0.05], [0.08, 0.09, 0.12]];

/// Which look a palette gets: wood grain, fabric weave, painted, metal.
#[derive(Clone, Copy)]
enum Finish {
    Wood,
    Fabric,
    Painted,
    Metal,
    Glossy,
}

fn material(rng: &mut ChaCha8Rng, palette: &[[f32; 3]], finish: Finish) -> Material {
    let base = palette[rng.random_range(0..palette.len())];
    let k = uniform(rng, 0.85, 1.12);
    let albedo = [
        (base[0] * k * uniform(rng, 0.94, 1.06)).clamp(0.02, 1.0),
        (base[1] * k * uniform(rng, 0.94, 1.06)).clamp(0.02, 1.0),
        (base[2] * k * uniform(rng, 0.94, 1.06)).clamp(0.02, 1.0),
    ];
    let texture = match finish {
        Finish::Wood => Texture::Stripes {
            period_m: uniform(rng, 0.015, 0.08),
            contrast: uniform(rng, 0.08, 0.3),
        },
        Finish::Fabric => match rng.random_range(0..3) {
            0 => Texture::Noise {
                scale_m: uniform(rng, 0.01, 0.05),
                contrast: uniform(rng, 0.05, 0.25),
            },
            1 => Texture::Checker {
                cell_m: uniform(rng, 0.02, 0.12),
                contrast: uniform(rng, 0.05, 0.3),
            },
            _ => Texture::Stripes {
                period_m: uniform(rng, 0.02, 0.15),
                contrast: uniform(rng, 0.05, 0.3),
            },
        },
        Finish::Painted => {
            if rng.random_bool(0.5) {
                Texture::Plain
            } else {
                Texture::Noise {
                    scale_m: uniform(rng, 0.05, 0.4),
                    contrast: uniform(rng, 0.02, 0.12),
                }
            }
        }
        Finish::Metal => Texture::Noise {
            scale_m: uniform(rng, 0.005, 0.03),
            contrast: uniform(rng, 0.02, 0.1),
        },
        Finish::Glossy => Texture::Plain,
    };
    Material { albedo, texture }
}

/// A wood-or-painted-or-dark surface, the usual look of case furniture.
fn case_material(rng: &mut ChaCha8Rng) -> Material {
    match rng.random_range(0..3) {
        0 | 1 => material(rng, WOOD, Finish::Wood),
        _ => material(rng, NEUTRAL, Finish::Painted),
    }
}

fn leg_material(rng: &mut ChaCha8Rng) -> Material {
    if rng.random_bool(0.5) {
        material(rng, METAL, Finish::Metal)
    } else {
        material(rng, WOOD, Finish::Wood)
    }
}

/// Collects parts while a template is being built.
struct Kit {
    parts: Vec<Part>,
    surfaces: Vec<Surface>,
}

impl Kit {
    fn new() -> Self {
        Self {
            parts: Vec::new(),
            surfaces: Vec::new(),
        }
    }

    /// A box with its centre at `c` and full size `s`.
    fn cuboid(&mut self, c: [f32; 3], s: [f32; 3], m: Material) {
        self.cuboid_yaw(c, s, 0.0, m);
    }

    fn cuboid_yaw(&mut self, c: [f32; 3], s: [f32; 3], yaw: f32, m: Material) {
        self.parts.push(Part {
            shape: PartShape::Cuboid {
                half_extents: Vec3::from_array(s) * 0.5,
            },
            pose: RigidTransform::new(Quat::from_rotation_z(yaw), Vec3::from_array(c)),
            material: m,
        });
    }

    /// An upright cylinder with its centre at `c`.
    fn cylinder(&mut self, c: [f32; 3], radius: f32, height: f32, m: Material) {
        self.parts.push(Part {
            shape: PartShape::Cylinder {
                radius,
                half_height: height * 0.5,
            },
            pose: RigidTransform::new(Quat::IDENTITY, Vec3::from_array(c)),
            material: m,
        });
    }

    /// Four legs under a `d` x `w` top whose underside is at `h`.
    #[allow(clippy::too_many_arguments)]
    fn legs(&mut self, d: f32, w: f32, h: f32, t: f32, inset: f32, m: Material, round: bool) {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                let c = [
                    sx * (d * 0.5 - inset - t * 0.5),
                    sy * (w * 0.5 - inset - t * 0.5),
                    h * 0.5,
                ];
                if round {
                    self.cylinder(c, t * 0.5, h, m);
                } else {
                    self.cuboid(c, [t, t, h], m);
                }
            }
        }
    }

    fn surface(&mut self, z_m: f32, d: f32, w: f32, clearance_m: f32) {
        self.surfaces.push(Surface {
            z_m,
            min: Vec2::new(-d * 0.5, -w * 0.5),
            max: Vec2::new(d * 0.5, w * 0.5),
            clearance_m,
        });
    }

    fn surface_at(&mut self, z_m: f32, min: Vec2, max: Vec2, clearance_m: f32) {
        self.surfaces.push(Surface {
            z_m,
            min,
            max,
            clearance_m,
        });
    }

    /// Recentres the parts so the tight box's footprint is centred on the origin and its
    /// bottom is at z = 0, and measures it.
    fn finish(self, class: &'static str) -> Template {
        let (lo, hi) = parts_bounds(&self.parts);
        let shift = Vec3::new(-(lo.x + hi.x) * 0.5, -(lo.y + hi.y) * 0.5, -lo.z);
        let parts = self
            .parts
            .into_iter()
            .map(|mut p| {
                p.pose.translation += shift;
                p
            })
            .collect();
        let surfaces = self
            .surfaces
            .into_iter()
            .map(|s| Surface {
                z_m: s.z_m + shift.z,
                min: s.min + shift.truncate(),
                max: s.max + shift.truncate(),
                clearance_m: s.clearance_m,
            })
            .collect();
        Template {
            class,
            parts,
            size: hi - lo,
            surfaces,
        }
    }
}

/// Min and max corners of the parts' tight axis-aligned box in their frame.
pub fn parts_bounds(parts: &[Part]) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in parts {
        let (plo, phi) = part_bounds(p);
        lo = lo.min(plo);
        hi = hi.max(phi);
    }
    (lo, hi)
}

/// Min and max corners of one part's axis-aligned box in its parent frame.
pub fn part_bounds(p: &Part) -> (Vec3, Vec3) {
    match p.shape {
        PartShape::Cuboid { half_extents } => {
            let mut lo = Vec3::splat(f32::INFINITY);
            let mut hi = Vec3::splat(f32::NEG_INFINITY);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let c = p.pose.transform_point(half_extents * Vec3::new(sx, sy, sz));
                        lo = lo.min(c);
                        hi = hi.max(c);
                    }
                }
            }
            (lo, hi)
        }
        PartShape::Cylinder {
            radius,
            half_height,
        } => {
            // Cylinders stay upright (only yaw turns them), so the box is exact.
            let c = p.pose.translation;
            let e = Vec3::new(radius, radius, half_height);
            (c - e, c + e)
        }
    }
}

/// Every class the library can build, in taxonomy order: the ten Frustum PointNet
/// classes, then the others.
pub fn library_classes() -> impl Iterator<Item = &'static str> {
    FRUSTUM_POINTNET_CLASSES
        .iter()
        .chain(MORE_LIBRARY_CLASSES)
        .copied()
}

/// Builds one instance of `class`. Returns `None` for a class the library does not know.
pub fn build(class: &str, rng: &mut ChaCha8Rng, hint: &SizeHint) -> Option<Template> {
    let name = library_classes().find(|c| *c == class)?;
    let mean = sunrgbd_mean_size(name);
    // Size: the hint, else the SUN RGB-D mean (or the class's own mean) varied per instance.
    let pick = |rng: &mut ChaCha8Rng, hinted: Option<f32>, own: f32, rel: f32| {
        hinted.unwrap_or_else(|| vary(rng, own, rel))
    };
    let m3 = |fallback: [f32; 3]| mean.map(|v| v.to_array()).unwrap_or(fallback);
    let mut k = Kit::new();
    match name {
        "table" | "coffee_table" | "end_table" | "ping_pong_table" => {
            let own = match name {
                "table" => m3([0.8, 1.3, 0.72]),
                "coffee_table" => [0.6, 1.1, 0.44],
                "end_table" => [0.48, 0.48, 0.56],
                _ => [1.525, 2.74, 0.76],
            };
            let rel = if name == "ping_pong_table" { 0.0 } else { 0.15 };
            let d = pick(rng, hint.depth_m, own[0], rel);
            let w = pick(rng, hint.width_m, own[1], rel);
            let h = pick(rng, hint.height_m, own[2], 0.05);
            let top_m = case_material(rng);
            let legs_m = leg_material(rng);
            let t = uniform(rng, 0.025, 0.05);
            if hint.round {
                let r = d.min(w) * 0.5;
                k.cylinder([0.0, 0.0, h - t * 0.5], r, t, top_m);
                k.cylinder([0.0, 0.0, (h - t) * 0.5], 0.04, h - t, legs_m);
                k.cylinder([0.0, 0.0, 0.01], r * 0.55, 0.02, legs_m);
                // A round top is inscribed in this square.
                k.surface(h, r * 1.4, r * 1.4, 2.0);
            } else {
                k.cuboid([0.0, 0.0, h - t * 0.5], [d, w, t], top_m);
                let round_legs = rng.random_bool(0.4);
                let leg = uniform(rng, 0.04, 0.07);
                k.legs(
                    d,
                    w,
                    h - t,
                    leg,
                    uniform(rng, 0.0, 0.06),
                    legs_m,
                    round_legs,
                );
                if name == "ping_pong_table" {
                    let net = material(rng, NEUTRAL, Finish::Fabric);
                    k.cuboid([0.0, 0.0, h + 0.076], [0.01, w + 0.1, 0.152], net);
                } else if name == "coffee_table" && rng.random_bool(0.5) {
                    // A lower shelf.
                    k.cuboid([0.0, 0.0, 0.12], [d * 0.9, w * 0.9, 0.02], top_m);
                }
                k.surface(h, d, w, 2.0);
            }
        }
        "desk" => {
            let own = m3([0.7, 1.35, 0.74]);
            let d = pick(rng, hint.depth_m, own[0], 0.12);
            let w = pick(rng, hint.width_m, own[1], 0.15);
            let h = pick(rng, hint.height_m, own[2], 0.04);
            let top_m = case_material(rng);
            let side_m = if rng.random_bool(0.5) {
                top_m
            } else {
                leg_material(rng)
            };
            let t = uniform(rng, 0.025, 0.04);
            k.cuboid([0.0, 0.0, h - t * 0.5], [d, w, t], top_m);
            match rng.random_range(0..3) {
                0 => k.legs(d, w, h - t, 0.05, 0.02, side_m, false),
                1 => {
                    // Panel ends and a modesty panel at the back.
                    for sy in [-1.0, 1.0] {
                        k.cuboid(
                            [0.0, sy * (w * 0.5 - 0.015), (h - t) * 0.5],
                            [d, 0.03, h - t],
                            side_m,
                        );
                    }
                    k.cuboid(
                        [-d * 0.5 + 0.03, 0.0, h * 0.6],
                        [0.02, w - 0.06, h * 0.5],
                        side_m,
                    );
                }
                _ => {
                    // A drawer pedestal on one side, a panel on the other.
                    let sy = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    let pw = 0.4f32.min(w * 0.35);
                    k.cuboid(
                        [0.0, sy * (w * 0.5 - pw * 0.5), (h - t) * 0.5],
                        [d * 0.95, pw, h - t],
                        side_m,
                    );
                    let front = material(rng, NEUTRAL, Finish::Painted);
                    for i in 0..3 {
                        let z = (h - t) * (0.2 + 0.3 * i as f32);
                        k.cuboid(
                            [d * 0.475 + 0.005, sy * (w * 0.5 - pw * 0.5), z],
                            [0.01, pw * 0.85, (h - t) * 0.25],
                            front,
                        );
                    }
                    k.cuboid(
                        [0.0, -sy * (w * 0.5 - 0.015), (h - t) * 0.5],
                        [d, 0.03, h - t],
                        side_m,
                    );
                }
            }
            if hint.small {
                // A study carrel: privacy panels at the back and both ends.
                let panel = material(rng, FABRIC, Finish::Fabric);
                let ph = uniform(rng, 0.35, 0.55);
                k.cuboid([-d * 0.5 + 0.015, 0.0, h + ph * 0.5], [0.03, w, ph], panel);
                for sy in [-1.0, 1.0] {
                    k.cuboid(
                        [0.0, sy * (w * 0.5 - 0.015), h + ph * 0.5],
                        [d * 0.8, 0.03, ph],
                        panel,
                    );
                }
                k.surface_at(
                    h,
                    Vec2::new(-d * 0.5 + 0.04, -w * 0.5 + 0.04),
                    Vec2::new(d * 0.5, w * 0.5 - 0.04),
                    2.0,
                );
            } else {
                k.surface(h, d, w, 2.0);
            }
        }
        "chair" => {
            let own = m3([0.59, 0.55, 0.83]);
            let d = pick(rng, hint.depth_m, own[0], 0.1);
            let w = pick(rng, hint.width_m, own[1], 0.1);
            let h = pick(rng, hint.height_m, own[2], 0.08);
            let seat_h = uniform(rng, 0.43, 0.48);
            let seat_m = if rng.random_bool(0.5) {
                material(rng, FABRIC, Finish::Fabric)
            } else {
                case_material(rng)
            };
            let frame_m = leg_material(rng);
            let back_t = 0.05;
            let seat_d = d - back_t;
            k.cuboid(
                [back_t * 0.5, 0.0, seat_h - 0.025],
                [seat_d, w, 0.05],
                seat_m,
            );
            k.cuboid(
                [-d * 0.5 + back_t * 0.5, 0.0, (seat_h + h) * 0.5],
                [back_t, w * 0.95, h - seat_h],
                seat_m,
            );
            if rng.random_bool(0.35) {
                // Office chair: column and a star base.
                k.cylinder(
                    [back_t * 0.5, 0.0, (seat_h - 0.05) * 0.5 + 0.05],
                    0.03,
                    seat_h - 0.1,
                    frame_m,
                );
                k.cylinder([back_t * 0.5, 0.0, 0.04], d.min(w) * 0.45, 0.05, frame_m);
            } else {
                let leg = uniform(rng, 0.025, 0.04);
                for sx in [-1.0, 1.0] {
                    for sy in [-1.0, 1.0] {
                        let x = back_t * 0.5 + sx * (seat_d * 0.5 - leg);
                        k.cuboid(
                            [x, sy * (w * 0.5 - leg), (seat_h - 0.05) * 0.5],
                            [leg, leg, seat_h - 0.05],
                            frame_m,
                        );
                    }
                }
            }
        }
        "stool" => {
            let h = pick(rng, hint.height_m, 0.6, 0.25);
            let r = uniform(rng, 0.16, 0.2);
            let seat = if rng.random_bool(0.5) {
                material(rng, FABRIC, Finish::Fabric)
            } else {
                case_material(rng)
            };
            let frame = leg_material(rng);
            k.cylinder([0.0, 0.0, h - 0.025], r, 0.05, seat);
            k.cylinder([0.0, 0.0, (h - 0.05) * 0.5], 0.025, h - 0.05, frame);
            k.cylinder([0.0, 0.0, 0.015], r * 1.05, 0.03, frame);
        }
        "sofa" | "sofa_chair" => {
            let own = if name == "sofa" {
                m3([0.92, 1.87, 0.85])
            } else {
                [0.85, 0.9, 0.85]
            };
            let d = pick(rng, hint.depth_m, own[0], 0.1);
            let w = pick(
                rng,
                hint.width_m,
                own[1],
                if name == "sofa" { 0.2 } else { 0.1 },
            );
            let h = pick(rng, hint.height_m, own[2], 0.08);
            let fabric = material(rng, FABRIC, Finish::Fabric);
            let cushion = if rng.random_bool(0.6) {
                fabric
            } else {
                material(rng, FABRIC, Finish::Fabric)
            };
            let base_h = uniform(rng, 0.25, 0.32);
            let seat_h = uniform(rng, 0.40, 0.46);
            let arm_w = uniform(rng, 0.12, 0.22);
            let back_d = uniform(rng, 0.15, 0.25);
            k.cuboid([0.0, 0.0, base_h * 0.5 + 0.05], [d, w, base_h], fabric);
            // Feet.
            let feet = leg_material(rng);
            k.legs(d, w, 0.05, 0.05, 0.03, feet, true);
            k.cuboid(
                [-d * 0.5 + back_d * 0.5, 0.0, (h + base_h + 0.05) * 0.5],
                [back_d, w, h - base_h - 0.05],
                fabric,
            );
            for sy in [-1.0, 1.0] {
                k.cuboid(
                    [
                        back_d * 0.5,
                        sy * (w * 0.5 - arm_w * 0.5),
                        (0.62 + base_h + 0.05) * 0.5,
                    ],
                    [d - back_d, arm_w, 0.62 - base_h - 0.05],
                    fabric,
                );
            }
            let inner_w = w - 2.0 * arm_w;
            let seats = if name == "sofa" {
                (inner_w / 0.6).round().max(1.0) as usize
            } else {
                1
            };
            let sw = inner_w / seats as f32;
            for i in 0..seats {
                let y = -inner_w * 0.5 + sw * (i as f32 + 0.5);
                k.cuboid(
                    [back_d * 0.5, y, (seat_h + base_h + 0.05) * 0.5],
                    [d - back_d, sw - 0.01, seat_h - base_h - 0.05],
                    cushion,
                );
            }
            k.surface_at(
                seat_h,
                Vec2::new(-d * 0.5 + back_d, -inner_w * 0.5),
                Vec2::new(d * 0.5, inner_w * 0.5),
                // Room for a pillow standing against the back (up to 0.45 m).
                0.5,
            );
        }
        "ottoman" => {
            let s = pick(rng, hint.width_m, 0.5, 0.2);
            let h = uniform(rng, 0.38, 0.46);
            let f = material(rng, FABRIC, Finish::Fabric);
            if hint.round || rng.random_bool(0.4) {
                k.cylinder([0.0, 0.0, h * 0.5], s * 0.5, h, f);
            } else {
                k.cuboid([0.0, 0.0, h * 0.5], [s, s * uniform(rng, 1.0, 1.4), h], f);
            }
        }
        "bench" => {
            let d = pick(rng, hint.depth_m, 0.4, 0.12);
            let w = pick(rng, hint.width_m, 1.2, 0.25);
            let h = uniform(rng, 0.42, 0.48);
            let top = case_material(rng);
            let legs = leg_material(rng);
            k.cuboid([0.0, 0.0, h - 0.02], [d, w, 0.04], top);
            for sy in [-1.0, 1.0] {
                k.cuboid(
                    [0.0, sy * (w * 0.5 - 0.1), (h - 0.04) * 0.5],
                    [d * 0.9, 0.04, h - 0.04],
                    legs,
                );
            }
            k.surface(h, d, w, 2.0);
        }
        "bed" => {
            let own = m3([2.11, 1.62, 0.93]);
            let d = pick(rng, hint.depth_m, own[0], 0.06);
            let w = pick(rng, hint.width_m, own[1], 0.25);
            let h = pick(rng, hint.height_m, own[2], 0.1);
            let frame = case_material(rng);
            let linen = material(rng, FABRIC, Finish::Fabric);
            let pillow = material(rng, FABRIC, Finish::Fabric);
            let frame_h = uniform(rng, 0.25, 0.35);
            let mattress_t = uniform(rng, 0.18, 0.25);
            let head_t = 0.06;
            k.cuboid(
                [head_t * 0.5, 0.0, frame_h * 0.5],
                [d - head_t, w, frame_h],
                frame,
            );
            k.cuboid(
                [-d * 0.5 + head_t * 0.5, 0.0, h * 0.5],
                [head_t, w, h],
                frame,
            );
            let top = frame_h + mattress_t;
            k.cuboid(
                [head_t * 0.5, 0.0, frame_h + mattress_t * 0.5],
                [d - head_t - 0.04, w - 0.04, mattress_t],
                linen,
            );
            let pillows = if w > 1.3 { 2 } else { 1 };
            let pw = (w - 0.15) / pillows as f32;
            for i in 0..pillows {
                let y = -w * 0.5 + 0.075 + pw * (i as f32 + 0.5);
                k.cuboid(
                    [-d * 0.5 + head_t + 0.25, y, top + 0.06],
                    [0.4, pw - 0.08, 0.12],
                    pillow,
                );
            }
            k.surface_at(
                top,
                Vec2::new(-d * 0.5 + head_t + 0.5, -w * 0.5 + 0.1),
                Vec2::new(d * 0.5 - 0.1, w * 0.5 - 0.1),
                1.0,
            );
        }
        "bookshelf" | "shelf" => {
            let own = if name == "bookshelf" {
                m3([0.4, 1.07, 1.69])
            } else {
                [0.35, 0.9, 1.0]
            };
            let d = pick(rng, hint.depth_m, own[0], 0.12);
            let w = pick(rng, hint.width_m, own[1], 0.2);
            let h = pick(rng, hint.height_m, own[2], 0.15);
            let m = case_material(rng);
            let t = 0.02;
            for sy in [-1.0, 1.0] {
                k.cuboid([0.0, sy * (w * 0.5 - t * 0.5), h * 0.5], [d, t, h], m);
            }
            k.cuboid([-d * 0.5 + 0.005, 0.0, h * 0.5], [0.01, w - 2.0 * t, h], m);
            let boards = ((h / 0.36).round() as usize).max(2);
            let gap = (h - t) / boards as f32;
            for i in 0..=boards {
                let z = i as f32 * gap + t * 0.5;
                k.cuboid([0.0, 0.0, z], [d, w - 2.0 * t, t], m);
            }
            // The top first (support_top_m), then the boards inside.
            k.surface(h, d, w, 0.5);
            for i in 0..boards {
                let z = i as f32 * gap + t;
                k.surface_at(
                    z,
                    Vec2::new(-d * 0.5 + 0.02, -w * 0.5 + t),
                    Vec2::new(d * 0.5, w * 0.5 - t),
                    gap - t - 0.01,
                );
            }
        }
        "dresser" | "night_stand" | "cabinet" | "file_cabinet" | "tv_stand" | "wardrobe"
        | "locker" => {
            let own = match name {
                "dresser" => m3([0.53, 1.0, 1.17]),
                "night_stand" => m3([0.5, 0.63, 0.68]),
                "cabinet" => [0.45, 0.8, 0.9],
                "file_cabinet" => [0.6, 0.45, 1.0],
                "tv_stand" => [0.42, 1.3, 0.5],
                "wardrobe" => [0.6, 1.4, 2.0],
                _ => [0.5, 0.4, 1.8],
            };
            let d = pick(rng, hint.depth_m, own[0], 0.1);
            let w = pick(rng, hint.width_m, own[1], 0.18);
            let h = pick(
                rng,
                hint.height_m,
                own[2],
                if name == "file_cabinet" { 0.3 } else { 0.1 },
            );
            let body = if name == "locker" || name == "file_cabinet" {
                let pal0 = if rng.random_bool(0.7) { METAL } else { NEUTRAL };
                material(rng, pal0, Finish::Metal)
            } else {
                case_material(rng)
            };
            let front = if rng.random_bool(0.5) {
                body
            } else {
                material(rng, NEUTRAL, Finish::Painted)
            };
            let plinth = uniform(rng, 0.0, 0.08);
            k.cuboid(
                [-0.01, 0.0, plinth + (h - plinth) * 0.5],
                [d - 0.02, w, h - plinth],
                body,
            );
            if plinth > 0.0 {
                k.cuboid(
                    [-0.03, 0.0, plinth * 0.5],
                    [d - 0.06, w - 0.04, plinth],
                    body,
                );
            }
            // Drawers or doors on the front face.
            let rows = match name {
                "dresser" => 4,
                "night_stand" => 2,
                "file_cabinet" => ((h / 0.33).round() as usize).max(2),
                _ => 1,
            };
            let cols = match name {
                "wardrobe" => 2,
                "cabinet" | "tv_stand" => (w / 0.45).round().max(1.0) as usize,
                "dresser" if w > 1.0 => 2,
                _ => 1,
            };
            let fh = (h - plinth) / rows as f32;
            let fw = w / cols as f32;
            let handle = material(rng, METAL, Finish::Metal);
            for r in 0..rows {
                for c in 0..cols {
                    let z = plinth + fh * (r as f32 + 0.5);
                    let y = -w * 0.5 + fw * (c as f32 + 0.5);
                    k.cuboid(
                        [d * 0.5 - 0.01, y, z],
                        [0.02, fw - 0.015, fh - 0.015],
                        front,
                    );
                    let hy = if cols > 1 {
                        y + (if c % 2 == 0 { 1.0 } else { -1.0 }) * fw * 0.35
                    } else {
                        y
                    };
                    k.cuboid(
                        [d * 0.5 + 0.005, hy, z + fh * 0.2],
                        [0.01, 0.08, 0.02],
                        handle,
                    );
                }
            }
            let clear = if name == "wardrobe" || name == "locker" {
                0.3
            } else {
                2.0
            };
            k.surface(h, d - 0.02, w, clear);
        }
        "counter" => {
            let d = pick(rng, hint.depth_m, 0.62, 0.05);
            let w = pick(rng, hint.width_m, 1.2, 0.3);
            let h = pick(rng, hint.height_m, 0.91, 0.03);
            let body = case_material(rng);
            let top = if rng.random_bool(0.5) {
                material(rng, NEUTRAL, Finish::Metal)
            } else {
                material(rng, WOOD, Finish::Wood)
            };
            k.cuboid(
                [-0.02, 0.0, (h - 0.04) * 0.5],
                [d - 0.04, w, h - 0.04],
                body,
            );
            k.cuboid([0.0, 0.0, h - 0.02], [d, w, 0.04], top);
            let doors = (w / 0.5).round().max(1.0) as usize;
            let fw = w / doors as f32;
            for i in 0..doors {
                let y = -w * 0.5 + fw * (i as f32 + 0.5);
                k.cuboid(
                    [d * 0.5 - 0.035, y, (h - 0.04) * 0.5 + 0.05],
                    [0.01, fw - 0.01, h - 0.2],
                    body,
                );
            }
            k.surface(h, d, w, 0.6);
        }
        "podium" => {
            let d = uniform(rng, 0.45, 0.6);
            let w = uniform(rng, 0.55, 0.75);
            let h = uniform(rng, 1.05, 1.2);
            let m = case_material(rng);
            k.cuboid([0.0, 0.0, (h - 0.05) * 0.5], [d, w, h - 0.05], m);
            k.cuboid([0.05, 0.0, h - 0.025], [d + 0.1, w + 0.05, 0.05], m);
            k.surface(h, d, w, 1.0);
        }
        "whiteboard" => {
            let w = pick(rng, hint.width_m, 1.8, 0.25);
            let bh = uniform(rng, 0.9, 1.2);
            let frame = material(rng, METAL, Finish::Metal);
            let board = material(rng, CERAMIC, Finish::Glossy);
            if hint.small {
                // Mobile board on a stand.
                k.cuboid([0.0, 0.0, 0.9 + bh * 0.5], [0.03, w, bh], board);
                for sy in [-1.0, 1.0] {
                    k.cuboid(
                        [0.0, sy * (w * 0.5 + 0.02), (0.9 + bh) * 0.5],
                        [0.04, 0.04, 0.9 + bh],
                        frame,
                    );
                    k.cuboid(
                        [0.0, sy * (w * 0.5 + 0.02), 0.02],
                        [0.55, 0.05, 0.04],
                        frame,
                    );
                }
            } else {
                // Wall-mounted: the layout lifts it to about 0.9 m.
                k.cuboid([0.0, 0.0, bh * 0.5], [0.02, w + 0.04, bh + 0.04], frame);
                k.cuboid([0.011, 0.0, bh * 0.5], [0.002, w, bh], board);
                k.cuboid([0.04, 0.0, 0.01], [0.06, w * 0.8, 0.02], frame);
            }
        }
        "coat_rack" => {
            let h = uniform(rng, 1.65, 1.85);
            let m = leg_material(rng);
            k.cylinder([0.0, 0.0, h * 0.5], 0.02, h, m);
            k.cylinder([0.0, 0.0, 0.015], 0.22, 0.03, m);
            for i in 0..4 {
                let a = i as f32 * std::f32::consts::FRAC_PI_2;
                k.cuboid_yaw(
                    [0.08 * a.cos(), 0.08 * a.sin(), h - 0.1],
                    [0.16, 0.02, 0.02],
                    a,
                    m,
                );
            }
            if rng.random_bool(0.6) {
                let coat = material(rng, FABRIC, Finish::Fabric);
                k.cuboid([0.14, 0.0, h - 0.5], [0.12, 0.4, 0.75], coat);
            }
        }
        "pool_table" => {
            let d = 1.27;
            let w = 2.34;
            let h = 0.8;
            let felt = material(
                rng,
                &[[0.1, 0.45, 0.2], [0.1, 0.25, 0.5], [0.5, 0.1, 0.12]],
                Finish::Fabric,
            );
            let wood = material(rng, WOOD, Finish::Wood);
            k.cuboid([0.0, 0.0, h - 0.1], [d - 0.16, w - 0.16, 0.16], felt);
            for sx in [-1.0, 1.0] {
                k.cuboid(
                    [sx * (d * 0.5 - 0.04), 0.0, h - 0.06],
                    [0.08, w, 0.12],
                    wood,
                );
            }
            for sy in [-1.0, 1.0] {
                k.cuboid(
                    [0.0, sy * (w * 0.5 - 0.04), h - 0.06],
                    [d - 0.16, 0.08, 0.12],
                    wood,
                );
            }
            k.legs(d, w, h - 0.18, 0.14, 0.1, wood, false);
        }
        "key_dish" => {
            let r = uniform(rng, 0.09, 0.12);
            let pal1 = if rng.random_bool(0.5) {
                CERAMIC
            } else {
                BRIGHT
            };
            let m = material(rng, pal1, Finish::Glossy);
            // A dish with a foot: the foot is the wider, lower disc, so nothing covers the
            // top the keys lie on (a wider disc above the top buried them).
            k.cylinder([0.0, 0.0, 0.004], r * 1.05, 0.008, m);
            k.cylinder([0.0, 0.0, 0.012], r, 0.008, m);
            k.surface(0.016, r * 1.7, r * 1.7, 0.2);
        }
        "sink" => {
            let d = pick(rng, hint.depth_m, 0.5, 0.1);
            let w = pick(rng, hint.width_m, 0.6, 0.15);
            let h = uniform(rng, 0.82, 0.9);
            let basin = material(rng, CERAMIC, Finish::Glossy);
            let tap = material(rng, METAL, Finish::Metal);
            if rng.random_bool(0.6) {
                let body = case_material(rng);
                k.cuboid([0.0, 0.0, (h - 0.05) * 0.5], [d, w, h - 0.05], body);
            } else {
                k.cylinder([-d * 0.1, 0.0, (h - 0.15) * 0.5], 0.08, h - 0.15, basin);
            }
            k.cuboid([0.0, 0.0, h - 0.075], [d, w, 0.15], basin);
            k.cylinder([-d * 0.5 + 0.06, 0.0, h + 0.1], 0.015, 0.2, tap);
            // The rim beside the basin takes small things.
            k.surface_at(
                h,
                Vec2::new(-d * 0.5, -w * 0.5),
                Vec2::new(-d * 0.5 + 0.12, w * 0.5),
                0.3,
            );
        }
        "shower" => {
            let s = uniform(rng, 0.8, 1.0);
            let tray = material(rng, CERAMIC, Finish::Glossy);
            let glass = material(rng, &[[0.75, 0.82, 0.85]], Finish::Glossy);
            k.cuboid([0.0, 0.0, 0.04], [s, s, 0.08], tray);
            k.cuboid([s * 0.5 - 0.005, 0.0, 1.05], [0.01, s, 1.9], glass);
            k.cuboid([0.0, s * 0.5 - 0.005, 1.05], [s, 0.01, 1.9], glass);
            let tap = material(rng, METAL, Finish::Metal);
            k.cylinder([-s * 0.5 + 0.04, 0.0, 1.95], 0.06, 0.02, tap);
        }
        "mirror" => {
            let w = pick(rng, hint.width_m, 0.6, 0.3);
            let h = uniform(rng, 0.5, 0.9);
            let glass = material(rng, &[[0.6, 0.65, 0.7], [0.5, 0.55, 0.6]], Finish::Glossy);
            k.cuboid([0.0, 0.0, h * 0.5], [0.02, w, h], glass);
        }
        "bathtub" => {
            let own = m3([0.77, 1.4, 0.47]);
            let d = pick(rng, hint.depth_m, own[0], 0.1);
            let w = pick(rng, hint.width_m, own[1], 0.15);
            let h = pick(rng, hint.height_m, own[2], 0.1);
            let m = material(rng, CERAMIC, Finish::Glossy);
            let t = 0.06;
            k.cuboid([0.0, 0.0, 0.05], [d, w, 0.1], m);
            for sx in [-1.0, 1.0] {
                k.cuboid([sx * (d * 0.5 - t * 0.5), 0.0, h * 0.5], [t, w, h], m);
            }
            for sy in [-1.0, 1.0] {
                k.cuboid(
                    [0.0, sy * (w * 0.5 - t * 0.5), h * 0.5],
                    [d - 2.0 * t, t, h],
                    m,
                );
            }
        }
        "toilet" => {
            let own = m3([0.7, 0.45, 0.76]);
            let d = pick(rng, hint.depth_m, own[0], 0.08);
            let w = pick(rng, hint.width_m, own[1], 0.08);
            let h = pick(rng, hint.height_m, own[2], 0.06);
            let m = material(rng, CERAMIC, Finish::Glossy);
            let tank_d = 0.2;
            k.cuboid(
                [-d * 0.5 + tank_d * 0.5, 0.0, (h + 0.4) * 0.5],
                [tank_d, w, h - 0.4],
                m,
            );
            let bowl_r = (w * 0.5).min((d - tank_d) * 0.5);
            let bx = -d * 0.5 + tank_d + bowl_r - 0.02;
            k.cylinder([bx, 0.0, 0.2], bowl_r * 0.7, 0.4, m);
            k.cylinder(
                [bx.max(-d * 0.5 + tank_d + bowl_r), 0.0, 0.41],
                bowl_r,
                0.03,
                m,
            );
            k.cuboid([-d * 0.5 + tank_d, 0.0, 0.2], [0.1, w * 0.6, 0.4], m);
        }
        "fridge" | "vending_machine" | "washing_machine" | "dishwasher" | "stove" => {
            let own = match name {
                "fridge" => [0.66, 0.65, 1.8],
                "vending_machine" => [0.8, 1.0, 1.83],
                _ => [0.6, 0.6, 0.86],
            };
            let d = pick(rng, hint.depth_m, own[0], 0.06);
            let w = pick(
                rng,
                hint.width_m,
                own[1],
                if name == "stove" { 0.0 } else { 0.08 },
            );
            let h = pick(
                rng,
                hint.height_m,
                own[2],
                if name == "fridge" { 0.1 } else { 0.03 },
            );
            let body = if name == "vending_machine" {
                material(rng, BRIGHT, Finish::Painted)
            } else {
                let pal2 = if rng.random_bool(0.7) { CERAMIC } else { METAL };
                material(rng, pal2, Finish::Metal)
            };
            let dark = material(rng, SCREEN, Finish::Glossy);
            let handle = material(rng, METAL, Finish::Metal);
            k.cuboid([0.0, 0.0, h * 0.5], [d, w, h], body);
            match name {
                "fridge" => {
                    let split = h * uniform(rng, 0.3, 0.4);
                    k.cuboid([d * 0.5 + 0.005, 0.0, split], [0.01, w, 0.01], dark);
                    k.cuboid(
                        [d * 0.5 + 0.02, w * 0.4, split + 0.3],
                        [0.03, 0.03, 0.4],
                        handle,
                    );
                }
                "vending_machine" => {
                    k.cuboid(
                        [d * 0.5 + 0.005, -w * 0.1, h * 0.55],
                        [0.01, w * 0.65, h * 0.7],
                        dark,
                    );
                }
                "washing_machine" => {
                    k.cuboid(
                        [d * 0.5 + 0.01, 0.0, h * 0.45],
                        [0.02, w * 0.55, w * 0.55],
                        dark,
                    );
                }
                "dishwasher" => {
                    k.cuboid(
                        [d * 0.5 + 0.02, 0.0, h - 0.1],
                        [0.03, w * 0.7, 0.03],
                        handle,
                    );
                }
                _ => {
                    k.cuboid(
                        [d * 0.5 + 0.005, 0.0, h * 0.45],
                        [0.01, w * 0.8, h * 0.45],
                        dark,
                    );
                    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                        k.cylinder([sx * d * 0.22, sy * w * 0.22, h + 0.01], 0.08, 0.02, dark);
                    }
                }
            }
            if name == "stove" || name == "dishwasher" || name == "washing_machine" {
                k.surface(h, d, w, 0.5);
            }
        }
        "microwave" | "coffee_machine" | "printer" | "projector" | "computer" => {
            let own = match name {
                "microwave" => [0.36, 0.5, 0.3],
                "coffee_machine" => [0.38, 0.26, 0.4],
                "printer" => {
                    if hint.small {
                        [0.4, 0.45, 0.25]
                    } else {
                        [0.6, 0.6, 1.1]
                    }
                }
                "projector" => [0.28, 0.32, 0.11],
                _ => [0.42, 0.19, 0.43],
            };
            let d = pick(rng, hint.depth_m, own[0], 0.1);
            let w = pick(rng, hint.width_m, own[1], 0.1);
            let h = pick(rng, hint.height_m, own[2], 0.1);
            let pal3 = if rng.random_bool(0.5) { NEUTRAL } else { METAL };
            let body = material(rng, pal3, Finish::Painted);
            let dark = material(rng, SCREEN, Finish::Glossy);
            k.cuboid([0.0, 0.0, h * 0.5], [d, w, h], body);
            match name {
                "microwave" => k.cuboid(
                    [d * 0.5 + 0.005, -w * 0.1, h * 0.5],
                    [0.01, w * 0.65, h * 0.75],
                    dark,
                ),
                "coffee_machine" => {
                    k.cuboid(
                        [d * 0.5 + 0.005, 0.0, h * 0.35],
                        [0.01, w * 0.6, h * 0.3],
                        dark,
                    );
                }
                "printer" => {
                    k.cuboid([d * 0.1, 0.0, h + 0.02], [d * 0.6, w * 0.8, 0.04], dark);
                    k.cuboid([d * 0.5 + 0.005, 0.0, h * 0.6], [0.01, w * 0.9, 0.01], dark);
                }
                "projector" => {
                    k.cylinder([d * 0.5 - 0.04, w * 0.25, h * 0.5], 0.035, h * 0.8, dark)
                }
                _ => k.cuboid([d * 0.5 + 0.005, 0.0, h * 0.8], [0.01, w * 0.6, 0.02], dark),
            }
            if name == "printer" {
                k.surface(h, d * 0.5, w, 1.0);
            }
        }
        "tv" | "monitor" => {
            let (w0, h0, t) = if name == "tv" {
                (1.15, 0.68, 0.07)
            } else {
                (0.55, 0.34, 0.04)
            };
            let w = pick(rng, hint.width_m, w0, 0.2);
            let sh = h0 * (w / w0);
            let body = material(
                rng,
                &[[0.08, 0.08, 0.09], [0.2, 0.2, 0.22], [0.75, 0.75, 0.78]],
                Finish::Metal,
            );
            let screen = material(rng, SCREEN, Finish::Glossy);
            let stand_h = if name == "tv" {
                0.08
            } else {
                uniform(rng, 0.1, 0.16)
            };
            k.cuboid([0.0, 0.0, 0.01], [0.22, w * 0.3, 0.02], body);
            k.cuboid([-0.02, 0.0, stand_h * 0.5], [0.04, 0.05, stand_h], body);
            k.cuboid([0.0, 0.0, stand_h + sh * 0.5], [t, w, sh], body);
            k.cuboid(
                [t * 0.5 + 0.002, 0.0, stand_h + sh * 0.5],
                [0.004, w * 0.95, sh * 0.92],
                screen,
            );
        }
        "keyboard" => {
            let m = material(
                rng,
                &[[0.1, 0.1, 0.1], [0.85, 0.85, 0.85], [0.4, 0.4, 0.42]],
                Finish::Metal,
            );
            let w = uniform(rng, 0.38, 0.46);
            k.cuboid([0.0, 0.0, 0.012], [uniform(rng, 0.13, 0.17), w, 0.024], m);
        }
        "laptop" => {
            let d = uniform(rng, 0.21, 0.25);
            let w = uniform(rng, 0.30, 0.36);
            let m = material(rng, METAL, Finish::Metal);
            let screen = material(rng, SCREEN, Finish::Glossy);
            k.cuboid([0.0, 0.0, 0.01], [d, w, 0.02], m);
            // The lid stands open at the back, nearly upright.
            k.cuboid(
                [-d * 0.5 + 0.005, 0.0, 0.02 + d * 0.45],
                [0.01, w, d * 0.9],
                m,
            );
            k.cuboid(
                [-d * 0.5 + 0.011, 0.0, 0.02 + d * 0.45],
                [0.002, w * 0.92, d * 0.8],
                screen,
            );
        }
        "lamp" => {
            let shade = material(
                rng,
                &[
                    [0.95, 0.92, 0.8],
                    [0.85, 0.8, 0.7],
                    [0.3, 0.3, 0.3],
                    [0.9, 0.9, 0.9],
                ],
                Finish::Fabric,
            );
            let base = leg_material(rng);
            if hint.small {
                let h = uniform(rng, 0.35, 0.55);
                let r = uniform(rng, 0.1, 0.15);
                k.cylinder([0.0, 0.0, 0.015], 0.08, 0.03, base);
                k.cylinder([0.0, 0.0, h * 0.4], 0.012, h * 0.8, base);
                k.cylinder([0.0, 0.0, h - 0.09], r, 0.18, shade);
            } else {
                let h = uniform(rng, 1.4, 1.75);
                let r = uniform(rng, 0.16, 0.22);
                k.cylinder([0.0, 0.0, 0.015], 0.16, 0.03, base);
                k.cylinder([0.0, 0.0, h * 0.45], 0.015, h * 0.9, base);
                k.cylinder([0.0, 0.0, h - 0.13], r, 0.26, shade);
            }
        }
        "water_dispenser" => {
            let m = material(rng, CERAMIC, Finish::Painted);
            let water = material(rng, &[[0.55, 0.7, 0.85]], Finish::Glossy);
            let d = uniform(rng, 0.32, 0.38);
            let h = uniform(rng, 0.95, 1.05);
            k.cuboid([0.0, 0.0, h * 0.5], [d, d, h], m);
            k.cylinder([0.0, 0.0, h + 0.2], 0.13, 0.4, water);
        }
        "pillow" => {
            let m = material(rng, FABRIC, Finish::Fabric);
            let s = uniform(rng, 0.35, 0.5);
            k.cuboid([0.0, 0.0, 0.06], [uniform(rng, 0.12, 0.18), s, s * 0.9], m);
        }
        "books" => {
            let n = rng.random_range(2..7);
            let mut y = 0.0;
            let upright = !hint.small;
            for _ in 0..n {
                let m = material(rng, BRIGHT, Finish::Painted);
                let t = uniform(rng, 0.02, 0.05);
                let bh = uniform(rng, 0.18, 0.28);
                let bd = uniform(rng, 0.14, 0.2);
                if upright {
                    k.cuboid([0.0, y + t * 0.5, bh * 0.5], [bd, t, bh], m);
                    y += t;
                } else {
                    k.cuboid([0.0, 0.0, y + t * 0.5], [bd, bh, t], m);
                    y += t;
                }
            }
        }
        "plant" => {
            let pot = material(
                rng,
                &[[0.6, 0.32, 0.2], [0.9, 0.9, 0.88], [0.2, 0.2, 0.2]],
                Finish::Painted,
            );
            let leaves = material(rng, PLANT, Finish::Fabric);
            if hint.small {
                let r = uniform(rng, 0.05, 0.08);
                k.cylinder([0.0, 0.0, 0.05], r, 0.1, pot);
                k.cylinder([0.0, 0.0, 0.17], r * 1.6, 0.14, leaves);
            } else {
                let r = uniform(rng, 0.13, 0.2);
                let h = uniform(rng, 0.7, 1.5);
                k.cylinder([0.0, 0.0, 0.15], r, 0.3, pot);
                k.cylinder([0.0, 0.0, 0.3 + (h - 0.3) * 0.5], r * 1.8, h - 0.3, leaves);
            }
        }
        "garbage_bin" => {
            let pal4 = if rng.random_bool(0.5) {
                NEUTRAL
            } else {
                BRIGHT
            };
            let m = material(rng, pal4, Finish::Painted);
            let h = uniform(rng, 0.3, 0.6);
            if rng.random_bool(0.5) {
                k.cylinder([0.0, 0.0, h * 0.5], uniform(rng, 0.12, 0.18), h, m);
            } else {
                k.cuboid(
                    [0.0, 0.0, h * 0.5],
                    [uniform(rng, 0.22, 0.32), uniform(rng, 0.25, 0.38), h],
                    m,
                );
            }
        }
        "box" => {
            let m = material(
                rng,
                &[[0.6, 0.45, 0.28], [0.7, 0.55, 0.35], [0.9, 0.9, 0.88]],
                Finish::Painted,
            );
            let s = if hint.small { 0.2 } else { 0.4 };
            k.cuboid(
                [0.0, 0.0, 0.0],
                [
                    vary(rng, s, 0.3),
                    vary(rng, s * 1.2, 0.3),
                    vary(rng, s * 0.8, 0.3),
                ],
                m,
            );
        }
        "towel" => {
            let m = material(rng, FABRIC, Finish::Fabric);
            if hint.small {
                k.cuboid(
                    [0.0, 0.0, 0.03],
                    [
                        uniform(rng, 0.2, 0.3),
                        uniform(rng, 0.25, 0.35),
                        uniform(rng, 0.04, 0.08),
                    ],
                    m,
                );
            } else {
                // Hanging from a wall hook: the layout lifts it.
                k.cuboid(
                    [0.0, 0.0, 0.0],
                    [0.03, uniform(rng, 0.3, 0.5), uniform(rng, 0.5, 0.7)],
                    m,
                );
            }
        }
        "bottle" => {
            let m = material(
                rng,
                &[
                    [0.2, 0.5, 0.25],
                    [0.6, 0.75, 0.85],
                    [0.5, 0.3, 0.15],
                    [0.85, 0.85, 0.85],
                ],
                Finish::Glossy,
            );
            let r = uniform(rng, 0.03, 0.045);
            let h = uniform(rng, 0.2, 0.3);
            k.cylinder([0.0, 0.0, h * 0.35], r, h * 0.7, m);
            k.cylinder([0.0, 0.0, h * 0.85], r * 0.35, h * 0.3, m);
        }
        "picture" => {
            let frame = case_material(rng);
            let art = material(rng, BRIGHT, Finish::Fabric);
            let w = uniform(rng, 0.35, 0.9);
            let h = w * uniform(rng, 0.6, 1.3);
            k.cuboid([0.0, 0.0, h * 0.5], [0.025, w, h], frame);
            k.cuboid([0.0135, 0.0, h * 0.5], [0.002, w * 0.85, h * 0.85], art);
        }
        "keys" => {
            let m = material(rng, METAL, Finish::Metal);
            let tag = material(rng, BRIGHT, Finish::Painted);
            k.cylinder([0.0, 0.0, 0.003], 0.015, 0.006, m);
            let n = rng.random_range(2..5);
            for i in 0..n {
                let a = i as f32 * 0.5 - 0.5;
                k.cuboid_yaw(
                    [0.032 * a.cos(), 0.032 * a.sin(), 0.003],
                    [0.045, 0.016, 0.004],
                    a,
                    m,
                );
            }
            if rng.random_bool(0.5) {
                k.cuboid([-0.025, 0.0, 0.005], [0.03, 0.022, 0.01], tag);
            }
        }
        "phone" => {
            let body = material(rng, BRIGHT, Finish::Glossy);
            let screen = material(rng, SCREEN, Finish::Glossy);
            let d = uniform(rng, 0.14, 0.165);
            let w = uniform(rng, 0.068, 0.078);
            k.cuboid([0.0, 0.0, 0.004], [d, w, 0.008], body);
            k.cuboid([0.0, 0.0, 0.0085], [d * 0.95, w * 0.9, 0.001], screen);
        }
        "wallet" => {
            let m = material(
                rng,
                &[
                    [0.35, 0.2, 0.1],
                    [0.1, 0.1, 0.1],
                    [0.5, 0.12, 0.12],
                    [0.6, 0.45, 0.3],
                ],
                Finish::Fabric,
            );
            k.cuboid(
                [0.0, 0.0, 0.01],
                [uniform(rng, 0.09, 0.12), uniform(rng, 0.08, 0.1), 0.02],
                m,
            );
        }
        "remote" => {
            let m = material(
                rng,
                &[[0.08, 0.08, 0.08], [0.3, 0.3, 0.32], [0.85, 0.85, 0.85]],
                Finish::Metal,
            );
            let b = material(rng, BRIGHT, Finish::Glossy);
            let d = uniform(rng, 0.16, 0.21);
            k.cuboid([0.0, 0.0, 0.01], [d, uniform(rng, 0.04, 0.055), 0.02], m);
            for i in 0..3 {
                k.cuboid(
                    [d * (0.3 - 0.15 * i as f32), 0.0, 0.021],
                    [0.012, 0.025, 0.002],
                    b,
                );
            }
        }
        "glasses" => {
            let frame = material(
                rng,
                &[[0.05, 0.05, 0.05], [0.4, 0.25, 0.1], [0.7, 0.7, 0.72]],
                Finish::Glossy,
            );
            let lens = material(rng, &[[0.7, 0.75, 0.8], [0.2, 0.2, 0.22]], Finish::Glossy);
            for sy in [-1.0, 1.0] {
                k.cylinder([0.0, sy * 0.035, 0.02], 0.025, 0.004, lens);
                k.cuboid([-0.05, sy * 0.065, 0.01], [0.1, 0.004, 0.008], frame);
            }
            k.cuboid([0.0, 0.0, 0.02], [0.005, 0.02, 0.005], frame);
        }
        "mug" => {
            let pal5 = if rng.random_bool(0.5) {
                CERAMIC
            } else {
                BRIGHT
            };
            let m = material(rng, pal5, Finish::Glossy);
            let r = uniform(rng, 0.038, 0.045);
            let h = uniform(rng, 0.085, 0.105);
            k.cylinder([0.0, 0.0, h * 0.5], r, h, m);
            k.cuboid([0.0, r + 0.012, h * 0.5], [0.012, 0.024, h * 0.6], m);
        }
        other => unreachable!("library class `{other}` has no builder"),
    }
    Some(k.finish(name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::taxonomy::Taxonomy;
    use rand::SeedableRng;

    #[test]
    fn library_covers_every_taxonomy_class() {
        let t = Taxonomy::embedded();
        let library: Vec<&str> = library_classes().collect();
        assert!(library.len() >= 40);
        for o in t.objects() {
            assert!(library.contains(&o.name.as_str()), "{} missing", o.name);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for c in library {
            let tpl = build(c, &mut rng, &SizeHint::default()).unwrap();
            assert!(!tpl.parts.is_empty(), "{c}");
            assert!(tpl.size.min_element() > 0.0, "{c}: {:?}", tpl.size);
            let (lo, hi) = parts_bounds(&tpl.parts);
            assert!(
                lo.z.abs() < 1e-5 && (lo.x + hi.x).abs() < 1e-4,
                "{c} not normalised"
            );
        }
        assert!(build("spaceship", &mut rng, &SizeHint::default()).is_none());
    }

    #[test]
    fn sun_classes_vary_around_their_mean_size() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (c, mean) in FRUSTUM_POINTNET_CLASSES.iter().zip(SUNRGBD_MEAN_SIZE) {
            let mean = Vec3::from_array(mean);
            let n = 200;
            let sizes: Vec<Vec3> = (0..n)
                .map(|_| build(c, &mut rng, &SizeHint::default()).unwrap().size)
                .collect();
            let avg = sizes.iter().copied().sum::<Vec3>() / n as f32;
            let rel = ((avg - mean) / mean).abs();
            assert!(
                rel.max_element() < 0.12,
                "{c}: mean {avg:?} vs SUN {mean:?}"
            );
            let spread = sizes.iter().map(|s| (s.y - avg.y).abs()).sum::<f32>() / n as f32;
            assert!(spread > 0.01, "{c}: sizes do not vary");
        }
    }

    #[test]
    fn colours_are_shared_between_classes() {
        // The first part's albedo of tables, desks, shelves and beds overlaps in range.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut browns = std::collections::BTreeSet::new();
        for _ in 0..60 {
            for c in ["table", "desk", "bookshelf", "cabinet", "bed"] {
                let tpl = build(c, &mut rng, &SizeHint::default()).unwrap();
                if tpl.parts.iter().any(|p| {
                    let a = p.material.albedo;
                    a[0] > a[1] && a[1] > a[2] && a[0] - a[2] > 0.15
                }) {
                    browns.insert(c);
                }
            }
        }
        assert_eq!(browns.len(), 5, "{browns:?}");
    }
}
