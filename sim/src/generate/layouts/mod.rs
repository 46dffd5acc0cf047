//! Layout grammars: one per scene class, each arranging the furniture of one room the way
//! people do (chairs around tables, beds against a wall with night stands beside them,
//! rows facing a board, counters along walls...).
//!
//! A grammar works on a [`RoomCtx`]: the room's clear floor rectangle, its doorways and the
//! areas that must stay clear. It proposes placements; the context refuses any that leave
//! the room, overlap another object (3D boxes) or block a doorway approach. Required
//! pieces that do not fit make the grammar fail with a [`LayoutError`] (the generator then
//! retries with another sub-seed); optional pieces are skipped. After the grammar,
//! [`RoomCtx::check_circulation`] makes sure a wheelchair can still get from every doorway
//! to every other and into the room.
//!
//! The two groups the scene classifier is measured on share one content sampler each
//! ([`seating`] and [`work`]), so their object classes and counts overlap and only the
//! arrangement tells them apart.

mod home;
mod seating;
mod service;
mod work;

use super::furniture::{self, SizeHint, Template, uniform};
use crate::world::{Material, Texture, Wall};
use garvey_core::geometry::OrientedBox;
use garvey_core::mission::BuildingKind;
use glam::{Vec2, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f32::consts::{FRAC_PI_2, PI};

/// Why a grammar could not lay a room out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct LayoutError(pub String);

impl LayoutError {
    fn no_room(what: &str) -> Self {
        LayoutError(format!("no room for the {what}"))
    }
}

/// One wall of an axis-aligned room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Side {
    /// The wall at min y.
    South,
    /// The wall at max y.
    North,
    /// The wall at min x.
    West,
    /// The wall at max x.
    East,
}

impl Side {
    /// All four, in a fixed order.
    pub const ALL: [Side; 4] = [Side::South, Side::North, Side::West, Side::East];

    /// The unit vector pointing from this wall into the room.
    pub fn inward(self) -> Vec2 {
        match self {
            Side::South => Vec2::Y,
            Side::North => -Vec2::Y,
            Side::West => Vec2::X,
            Side::East => -Vec2::X,
        }
    }

    /// The side across the room.
    pub fn opposite(self) -> Side {
        match self {
            Side::South => Side::North,
            Side::North => Side::South,
            Side::West => Side::East,
            Side::East => Side::West,
        }
    }

    /// Whether the wall runs along x.
    pub fn horizontal(self) -> bool {
        matches!(self, Side::South | Side::North)
    }
}

/// A doorway in one of the room's walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorSlot {
    /// The wall it is in.
    pub side: Side,
    /// Centre of the opening on the room's boundary.
    pub center: Vec2,
    /// Clear width, metres.
    pub width_m: f32,
}

/// An object placed in a room during layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// Its parts and measures.
    pub template: Template,
    /// Centre of its base, map frame.
    pub base: Vec3,
    /// Heading of its front (local +x), radians.
    pub yaw: f32,
    /// Index (in the room's `placed`) of what it lies on.
    pub on: Option<usize>,
    /// Ground-truth box, map frame.
    pub bbox: OrientedBox,
}

impl Placed {
    /// The support surface `i` of this object in the map frame: z and the local rectangle.
    pub fn surface(&self, i: usize) -> Option<furniture::Surface> {
        self.template.surfaces.get(i).map(|s| furniture::Surface {
            z_m: s.z_m + self.base.z,
            ..*s
        })
    }

    /// A point given in this object's local floor frame, in the map.
    pub fn to_map(&self, local: Vec2) -> Vec2 {
        let (s, c) = self.yaw.sin_cos();
        self.base.truncate() + Vec2::new(c * local.x - s * local.y, s * local.x + c * local.y)
    }
}

/// Footprint corners of a box of `size` at `center` (floor) turned by `yaw`.
fn footprint(center: Vec2, size: Vec3, yaw: f32) -> [Vec2; 4] {
    OrientedBox::new(center.extend(0.0), size, yaw).footprint()
}

/// Whether two convex quadrilaterals overlap by more than `margin_m` (separating axes).
pub(crate) fn quads_overlap(a: &[Vec2; 4], b: &[Vec2; 4], margin_m: f32) -> bool {
    for poly in [a, b] {
        for i in 0..4 {
            let e = poly[(i + 1) % 4] - poly[i];
            let n = Vec2::new(-e.y, e.x).normalize_or_zero();
            let (amin, amax) = project(a, n);
            let (bmin, bmax) = project(b, n);
            if amax - margin_m <= bmin || bmax - margin_m <= amin {
                return false;
            }
        }
    }
    true
}

fn project(poly: &[Vec2; 4], n: Vec2) -> (f32, f32) {
    poly.iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            let d = p.dot(n);
            (lo.min(d), hi.max(d))
        })
}

/// Whether two ground-truth boxes overlap in 3D (footprints and height intervals).
pub(crate) fn boxes_overlap(a: &OrientedBox, b: &OrientedBox, margin_m: f32) -> bool {
    let (az0, az1) = (a.center.z - a.half_extents.z, a.center.z + a.half_extents.z);
    let (bz0, bz1) = (b.center.z - b.half_extents.z, b.center.z + b.half_extents.z);
    if az1 - margin_m <= bz0 || bz1 - margin_m <= az0 {
        return false;
    }
    quads_overlap(&a.footprint(), &b.footprint(), margin_m)
}

/// Everything a grammar needs to lay out one room.
#[derive(Clone)]
pub struct RoomCtx {
    /// Clear floor rectangle (inside the walls), min corner.
    pub min: Vec2,
    /// Max corner.
    pub max: Vec2,
    /// Doorways of this room.
    pub doors: Vec<DoorSlot>,
    /// Axis-aligned rectangles (min, max) no floor object may overlap.
    pub keep_clear: Vec<(Vec2, Vec2)>,
    /// The building's entrance when it is in this room (the robot starts there).
    pub entrance: Option<Vec2>,
    /// Apartment or office.
    pub building: BuildingKind,
    /// This room's random stream.
    pub rng: ChaCha8Rng,
    /// What has been placed so far.
    pub placed: Vec<Placed>,
    /// Raised floor steps (lecture theatre tiers), drawn and collided as low walls.
    pub risers: Vec<Wall>,
    /// Clutter multiplier (the mission's `world.clutter`): scales the counts of the
    /// optional small things ([`RoomCtx::clutter_count`]).
    pub clutter: f32,
    /// Seats a seating grammar aims for (a classroom matched to its neighbouring
    /// conference room); `None`: its own choice.
    pub seats_hint: Option<usize>,
}

/// Depth of a doorway's approach zone kept clear inside the room, metres.
pub const DOOR_APPROACH_M: f32 = 0.9;
/// Half the width a wheelchair needs to pass, metres: half the chair's 0.7 m width plus
/// the route planner's tight margin (0.075 m). At 0.32 (a 0.64 m passage, narrower than
/// the chair) rooms were laid out that no route could enter (apartment seed 55).
pub const PASSAGE_HALF_WIDTH_M: f32 = 0.42;

impl RoomCtx {
    /// A context for the room `[min, max]` with these doorways.
    pub fn new(
        min: Vec2,
        max: Vec2,
        doors: Vec<DoorSlot>,
        entrance: Option<Vec2>,
        building: BuildingKind,
        rng: ChaCha8Rng,
    ) -> Self {
        let mut keep_clear = Vec::new();
        for d in &doors {
            let n = d.side.inward();
            let along = Vec2::new(n.y.abs(), n.x.abs());
            let half = along * (d.width_m * 0.5 + 0.1);
            let a = d.center - half;
            let b = d.center + half + n * DOOR_APPROACH_M;
            keep_clear.push((a.min(b), a.max(b)));
        }
        if let Some(e) = entrance {
            keep_clear.push((e - Vec2::splat(0.8), e + Vec2::splat(0.8)));
        }
        Self {
            min,
            max,
            doors,
            keep_clear,
            entrance,
            building,
            rng,
            placed: Vec::new(),
            risers: Vec::new(),
            clutter: 1.0,
            seats_hint: None,
        }
    }

    /// `count` optional things scaled by the clutter multiplier, rounded at random so
    /// that fractions average out. At the default multiplier (1) it is `count` and
    /// draws nothing, so default worlds stay what they were.
    pub fn clutter_count(&mut self, count: usize) -> usize {
        if self.clutter == 1.0 || count == 0 {
            return count;
        }
        let x = count as f32 * self.clutter.max(0.0);
        let whole = x.floor();
        whole as usize + usize::from(self.rng.random::<f32>() < x - whole)
    }

    /// Room size.
    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    /// Room centre.
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    /// The room's centre moved away from its doorways, where a central piece (a dining
    /// table, a U of tables) leaves the doorway approaches free.
    pub fn free_center(&self) -> Vec2 {
        let push: Vec2 = self.doors.iter().map(|d| d.side.inward()).sum();
        let room = self.size();
        let shift = (push * 0.45).clamp(-room * 0.12, room * 0.12);
        self.center() + shift
    }

    /// A uniform sample in `[a, b)`.
    pub fn u(&mut self, a: f32, b: f32) -> f32 {
        uniform(&mut self.rng, a, b)
    }

    /// A uniform integer in `a..=b`.
    pub fn n(&mut self, a: usize, b: usize) -> usize {
        self.rng.random_range(a..=b.max(a))
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.rng.random_bool(p.clamp(0.0, 1.0))
    }

    /// A fresh instance of `class`.
    pub fn make(&mut self, class: &str, hint: SizeHint) -> Template {
        furniture::build(class, &mut self.rng, &hint).unwrap_or_else(|| {
            panic!("layout grammars only ask for library classes, not `{class}`")
        })
    }

    /// Length of a wall.
    pub fn wall_len(&self, side: Side) -> f32 {
        let s = self.size();
        if side.horizontal() { s.x } else { s.y }
    }

    /// The box an instance would have at this pose.
    fn bbox_at(t: &Template, at: Vec2, base_z: f32, yaw: f32) -> OrientedBox {
        OrientedBox::new(at.extend(base_z + t.size.z * 0.5), t.size, yaw)
    }

    /// Whether `t` could stand at `at` (floor or raised base `base_z`) without leaving the
    /// room, blocking a doorway approach or overlapping anything but `except`.
    pub fn fits(
        &self,
        t: &Template,
        at: Vec2,
        base_z: f32,
        yaw: f32,
        except: Option<usize>,
    ) -> bool {
        if !(at.is_finite() && yaw.is_finite()) {
            return false;
        }
        let b = Self::bbox_at(t, at, base_z, yaw);
        let fp = b.footprint();
        let eps = 1e-3;
        if fp.iter().any(|p| {
            p.x < self.min.x - eps
                || p.y < self.min.y - eps
                || p.x > self.max.x + eps
                || p.y > self.max.y + eps
        }) {
            return false;
        }
        // Only what reaches down to the chair and its occupant blocks a doorway approach
        // (a picture hung at 1.25 m beside a door would catch them).
        if base_z < super::CHAIR_HEIGHT_M + super::CHAIR_HEIGHT_MARGIN_M {
            for (lo, hi) in &self.keep_clear {
                let q = [*lo, Vec2::new(hi.x, lo.y), *hi, Vec2::new(lo.x, hi.y)];
                if quads_overlap(&fp, &q, 0.0) {
                    return false;
                }
            }
        }
        for (i, p) in self.placed.iter().enumerate() {
            if Some(i) == except {
                continue;
            }
            if boxes_overlap(&b, &p.bbox, 0.0) {
                return false;
            }
        }
        for r in &self.risers {
            let rb = r.as_box();
            if boxes_overlap(&b, &rb, 0.0) {
                return false;
            }
        }
        true
    }

    /// Why `t` does not fit at a pose (for tuning grammars); `None` when it fits.
    pub fn why_not(&self, t: &Template, at: Vec2, base_z: f32, yaw: f32) -> Option<String> {
        let b = Self::bbox_at(t, at, base_z, yaw);
        let fp = b.footprint();
        if fp.iter().any(|p| {
            p.x < self.min.x - 1e-3
                || p.y < self.min.y - 1e-3
                || p.x > self.max.x + 1e-3
                || p.y > self.max.y + 1e-3
        }) {
            return Some(format!("{} leaves the room at {at:?}", t.class));
        }
        for (lo, hi) in &self.keep_clear {
            let q = [*lo, Vec2::new(hi.x, lo.y), *hi, Vec2::new(lo.x, hi.y)];
            if quads_overlap(&fp, &q, 0.0) {
                return Some(format!("{} blocks keep-clear {lo:?}..{hi:?}", t.class));
            }
        }
        for p in &self.placed {
            if boxes_overlap(&b, &p.bbox, 0.0) {
                return Some(format!(
                    "{} hits {} at {:?}",
                    t.class, p.template.class, p.bbox.center
                ));
            }
        }
        self.fits(t, at, base_z, yaw, None)
            .then_some(())
            .map_or(Some("riser".into()), |_| None)
    }

    /// Places `t` with its base at `at` (height `base_z`), front towards `yaw`.
    pub fn place(&mut self, t: Template, at: Vec2, base_z: f32, yaw: f32) -> Option<usize> {
        if !self.fits(&t, at, base_z, yaw, None) {
            if tracing::enabled!(tracing::Level::TRACE) {
                tracing::trace!(
                    "{} refused: {:?}",
                    t.class,
                    self.why_not(&t, at, base_z, yaw)
                );
            }
            return None;
        }
        let bbox = Self::bbox_at(&t, at, base_z, yaw);
        self.placed.push(Placed {
            template: t,
            base: at.extend(base_z),
            yaw,
            on: None,
            bbox,
        });
        Some(self.placed.len() - 1)
    }

    /// Places `t` on the floor.
    pub fn place_floor(&mut self, t: Template, at: Vec2, yaw: f32) -> Option<usize> {
        self.place(t, at, 0.0, yaw)
    }

    /// The pose that puts `t`'s back against wall `side` at coordinate `along` (x for
    /// horizontal walls, y for vertical ones), `gap_m` off the wall.
    pub fn wall_pose(&self, t: &Template, side: Side, along: f32, gap_m: f32) -> (Vec2, f32) {
        let off = t.size.x * 0.5 + gap_m;
        match side {
            Side::South => (Vec2::new(along, self.min.y + off), FRAC_PI_2),
            Side::North => (Vec2::new(along, self.max.y - off), -FRAC_PI_2),
            Side::West => (Vec2::new(self.min.x + off, along), 0.0),
            Side::East => (Vec2::new(self.max.x - off, along), PI),
        }
    }

    /// The range of `along` coordinates of a wall.
    pub fn wall_range(&self, side: Side) -> (f32, f32) {
        if side.horizontal() {
            (self.min.x, self.max.x)
        } else {
            (self.min.y, self.max.y)
        }
    }

    /// Places `t` against wall `side` at `along`, raised to `base_z`.
    pub fn place_wall(
        &mut self,
        t: Template,
        side: Side,
        along: f32,
        base_z: f32,
    ) -> Option<usize> {
        let (at, yaw) = self.wall_pose(&t, side, along, 0.01);
        self.place(t, at, base_z, yaw)
    }

    /// Tries random spots along the given walls (all when empty) for `t`.
    pub fn place_along_walls(
        &mut self,
        t: Template,
        sides: &[Side],
        base_z: f32,
        tries: usize,
    ) -> Option<usize> {
        let sides: Vec<Side> = if sides.is_empty() {
            Side::ALL.to_vec()
        } else {
            sides.to_vec()
        };
        for _ in 0..tries {
            let side = sides[self.rng.random_range(0..sides.len())];
            let (lo, hi) = self.wall_range(side);
            let half = t.size.y * 0.5;
            if hi - lo < 2.0 * half {
                continue;
            }
            let along = self.u(lo + half, hi - half);
            let (at, yaw) = self.wall_pose(&t, side, along, 0.01);
            if self.fits(&t, at, base_z, yaw, None) {
                return self.place(t, at, base_z, yaw);
            }
        }
        None
    }

    /// Tries random spots anywhere on the floor, at a random heading.
    pub fn scatter(&mut self, t: Template, tries: usize) -> Option<usize> {
        for _ in 0..tries {
            let at = Vec2::new(
                self.u(self.min.x, self.max.x),
                self.u(self.min.y, self.max.y),
            );
            let yaw = self.u(-PI, PI);
            if self.fits(&t, at, 0.0, yaw, None) {
                return self.place(t, at, 0.0, yaw);
            }
        }
        None
    }

    /// Tries random spots in the corners of the room (plants, bins, lamps).
    pub fn place_in_corner(&mut self, t: Template, tries: usize) -> Option<usize> {
        for _ in 0..tries {
            let r = t.size.x.max(t.size.y) * 0.75 + 0.02;
            let cx = if self.chance(0.5) {
                self.min.x + r
            } else {
                self.max.x - r
            };
            let cy = if self.chance(0.5) {
                self.min.y + r
            } else {
                self.max.y - r
            };
            let at = Vec2::new(cx + self.u(-0.05, 0.05), cy + self.u(-0.05, 0.05));
            let yaw = self.u(-PI, PI);
            if self.fits(&t, at, 0.0, yaw, None) {
                return self.place(t, at, 0.0, yaw);
            }
        }
        None
    }

    /// Hangs `t` (picture, mirror, whiteboard) on a wall with its bottom at `bottom_m`.
    pub fn hang(
        &mut self,
        t: Template,
        sides: &[Side],
        bottom_m: f32,
        tries: usize,
    ) -> Option<usize> {
        self.place_along_walls(t, sides, bottom_m, tries)
    }

    /// Whether `t` may lie on surface `surface` of `support` at local point `local` with
    /// local heading `yaw_local`; returns its base and yaw in the map.
    pub fn fits_on(
        &self,
        support: usize,
        surface: usize,
        t: &Template,
        local: Vec2,
        yaw_local: f32,
    ) -> Option<(Vec3, f32)> {
        let s = self.placed[support].surface(surface)?;
        if t.size.z > s.clearance_m {
            return None;
        }
        // The item's local footprint must stay on the surface rectangle.
        let fp = footprint(local, t.size, yaw_local);
        if fp
            .iter()
            .any(|p| p.x < s.min.x || p.y < s.min.y || p.x > s.max.x || p.y > s.max.y)
        {
            return None;
        }
        let sup = &self.placed[support];
        let at = sup.to_map(local);
        let yaw = sup.yaw + yaw_local;
        let b = Self::bbox_at(t, at, s.z_m, yaw);
        for (i, p) in self.placed.iter().enumerate() {
            if i != support && boxes_overlap(&b, &p.bbox, 0.0) {
                return None;
            }
        }
        Some((at.extend(s.z_m), yaw))
    }

    /// Puts `t` on surface `surface` of `support` at a random free spot.
    pub fn place_on(
        &mut self,
        support: usize,
        surface: usize,
        t: Template,
        tries: usize,
    ) -> Option<usize> {
        let s = self.placed[support]
            .template
            .surfaces
            .get(surface)
            .copied()?;
        for _ in 0..tries {
            let local = Vec2::new(self.u(s.min.x, s.max.x), self.u(s.min.y, s.max.y));
            let yaw_local = self.u(-0.6, 0.6) + if self.chance(0.2) { PI } else { 0.0 };
            if let Some(pose) = self.fits_on(support, surface, &t, local, yaw_local) {
                return Some(self.push_on(support, t, pose));
            }
        }
        None
    }

    /// Puts `t` on `support` at a chosen local spot (a monitor at the back of a desk).
    pub fn place_on_at(
        &mut self,
        support: usize,
        surface: usize,
        t: Template,
        local: Vec2,
        yaw_local: f32,
    ) -> Option<usize> {
        let pose = self.fits_on(support, surface, &t, local, yaw_local)?;
        Some(self.push_on(support, t, pose))
    }

    fn push_on(&mut self, support: usize, t: Template, (base, yaw): (Vec3, f32)) -> usize {
        let bbox = Self::bbox_at(&t, base.truncate(), base.z, yaw);
        self.placed.push(Placed {
            template: t,
            base,
            yaw,
            on: Some(support),
            bbox,
        });
        self.placed.len() - 1
    }

    /// Indices of placed objects of `class`.
    pub fn of_class(&self, class: &str) -> Vec<usize> {
        (0..self.placed.len())
            .filter(|&i| self.placed[i].template.class == class)
            .collect()
    }

    /// Places a chair facing `toward`, its seat centre at `at`, with a little jitter.
    pub fn chair_facing(&mut self, at: Vec2, toward: Vec2, jitter_rad: f32) -> Option<usize> {
        let t = self.make("chair", SizeHint::default());
        let yaw = (toward - at).to_angle() + self.u(-jitter_rad, jitter_rad);
        if tracing::enabled!(tracing::Level::TRACE)
            && let Some(why) = self.why_not(&t, at, 0.0, yaw)
        {
            tracing::trace!("chair refused: {why}");
        }
        self.place_floor(t, at, yaw)
    }

    /// Chairs around a rectangular table: `per_side` along each long side and optionally
    /// one at each end. Returns how many were placed.
    pub fn chairs_around(&mut self, table: usize, per_side: usize, ends: bool) -> usize {
        let tb = self.placed[table].bbox;
        let (ax, ay) = tb.axes_2d();
        let c = tb.center.truncate();
        let (hx, hy) = (tb.half_extents.x, tb.half_extents.y);
        let mut spots = Vec::new();
        // Long sides are along the table's longer axis.
        let (long, lh, short, sh) = if hy >= hx {
            (ay, hy, ax, hx)
        } else {
            (ax, hx, ay, hy)
        };
        // Each chair needs about 0.6 m of table edge.
        let per_side = per_side.min(((2.0 * lh) / 0.6).floor().max(1.0) as usize);
        let pitch = 2.0 * lh / per_side as f32;
        for s in [-1.0f32, 1.0] {
            for i in 0..per_side {
                let f = -lh + pitch * (i as f32 + 0.5);
                spots.push(c + long * f + short * s * (sh + 0.38));
            }
        }
        if ends {
            for s in [-1.0f32, 1.0] {
                spots.push(c + long * s * (lh + 0.38));
            }
        }
        let mut n = 0;
        for at in spots {
            let pull = self.u(0.0, 0.12);
            let at = at + (at - c).normalize_or_zero() * pull;
            if self.chair_facing(at, c, 0.12).is_some() {
                n += 1;
            }
        }
        n
    }

    /// Chairs around a round table, evenly spread from a random start angle.
    pub fn chairs_around_round(&mut self, table: usize, count: usize) -> usize {
        let tb = self.placed[table].bbox;
        let c = tb.center.truncate();
        let r = tb.half_extents.x.max(tb.half_extents.y) + 0.4;
        let a0 = self.u(0.0, 2.0 * PI);
        let mut n = 0;
        for i in 0..count {
            let a = a0 + 2.0 * PI * i as f32 / count as f32 + self.u(-0.15, 0.15);
            let at = c + Vec2::from_angle(a) * (r + self.u(0.0, 0.12));
            if self.chair_facing(at, c, 0.25).is_some() {
                n += 1;
            }
        }
        n
    }

    /// A few small things on random supports of the room (books, bottles, plants, boxes).
    pub fn clutter_on_supports(&mut self, count: usize, classes: &[&str]) {
        let count = self.clutter_count(count);
        let supports: Vec<usize> = (0..self.placed.len())
            .filter(|&i| {
                self.placed[i].on.is_none() && !self.placed[i].template.surfaces.is_empty()
            })
            .collect();
        if supports.is_empty() || classes.is_empty() {
            return;
        }
        for _ in 0..count {
            let s = supports[self.rng.random_range(0..supports.len())];
            let surfaces = self.placed[s].template.surfaces.len();
            let surface = self.rng.random_range(0..surfaces);
            let class = classes[self.rng.random_range(0..classes.len())];
            let hint = if class == "plant" {
                SizeHint::small()
            } else {
                SizeHint::default()
            };
            let t = self.make(class, hint);
            let _ = self.place_on(s, surface, t, 8);
        }
    }

    /// Removes the small thing at `index` lying on a support (nothing may lie on it),
    /// keeping the other placements' `on` references right. Returns false and changes
    /// nothing otherwise.
    pub fn remove_small(&mut self, index: usize) -> bool {
        let carries = self.placed.iter().any(|p| p.on == Some(index));
        if index >= self.placed.len() || self.placed[index].on.is_none() || carries {
            return false;
        }
        self.placed.remove(index);
        for p in &mut self.placed {
            if let Some(on) = p.on.as_mut()
                && *on > index
            {
                *on -= 1;
            }
        }
        true
    }

    /// Pictures on the walls.
    pub fn pictures(&mut self, count: usize) {
        for _ in 0..count {
            let t = self.make("picture", SizeHint::default());
            let bottom = self.u(1.2, 1.6);
            let _ = self.hang(t, &[], bottom, 12);
        }
    }

    /// Floor clutter: plants, bins, boxes in corners and along walls.
    pub fn floor_clutter(&mut self, plants: usize, bins: usize, boxes: usize) {
        let plants = self.clutter_count(plants);
        let bins = self.clutter_count(bins);
        let boxes = self.clutter_count(boxes);
        for _ in 0..plants {
            let t = self.make("plant", SizeHint::default());
            let _ = self.place_in_corner(t, 10);
        }
        for _ in 0..bins {
            let t = self.make("garbage_bin", SizeHint::default());
            if self.place_in_corner(t.clone(), 6).is_none() {
                let _ = self.place_along_walls(t, &[], 0.0, 10);
            }
        }
        for _ in 0..boxes {
            let t = self.make("box", SizeHint::default());
            let _ = self.place_along_walls(t, &[], 0.0, 10);
        }
    }

    /// The longest wall without a doorway, or the longest wall.
    pub fn solid_walls(&self) -> Vec<Side> {
        let mut sides: Vec<Side> = Side::ALL
            .into_iter()
            .filter(|s| !self.doors.iter().any(|d| d.side == *s))
            .collect();
        sides.sort_by(|a, b| self.wall_len(*b).total_cmp(&self.wall_len(*a)));
        sides
    }

    /// Walls sorted longest first.
    pub fn walls_by_length(&self) -> Vec<Side> {
        let mut sides = Side::ALL.to_vec();
        sides.sort_by(|a, b| self.wall_len(*b).total_cmp(&self.wall_len(*a)));
        sides
    }

    /// Checks that a wheelchair can still move between the room's doorways (and its
    /// entrance) and that enough floor stays reachable to look around from.
    pub fn check_circulation(&self) -> Result<(), LayoutError> {
        let res = 0.05;
        let size = self.size();
        let (w, h) = (
            (size.x / res).ceil() as usize,
            (size.y / res).ceil() as usize,
        );
        let mut free = vec![true; w * h];
        let inflate = PASSAGE_HALF_WIDTH_M;
        let mut blockers: Vec<OrientedBox> = self
            .placed
            .iter()
            .filter(|p| p.on.is_none() && p.base.z < 1.2)
            .map(|p| p.bbox)
            .collect();
        blockers.extend(self.risers.iter().map(|r| r.as_box()));
        for b in &blockers {
            let grown = OrientedBox {
                half_extents: b.half_extents + Vec3::new(inflate, inflate, 0.0),
                ..*b
            };
            let aabb = grown.aabb();
            let x0 = (((aabb.min.x - self.min.x) / res).floor().max(0.0)) as usize;
            let y0 = (((aabb.min.y - self.min.y) / res).floor().max(0.0)) as usize;
            let x1 = (((aabb.max.x - self.min.x) / res).ceil() as usize).min(w);
            let y1 = (((aabb.max.y - self.min.y) / res).ceil() as usize).min(h);
            for y in y0..y1 {
                for x in x0..x1 {
                    let p = self.min + (Vec2::new(x as f32, y as f32) + 0.5) * res;
                    if grown.contains(p.extend(grown.center.z)) {
                        free[y * w + x] = false;
                    }
                }
            }
        }
        // Walls: the chair's centre stays a half-width away from them.
        for y in 0..h {
            for x in 0..w {
                let p = self.min + (Vec2::new(x as f32, y as f32) + 0.5) * res;
                let d = (p - self.min).min(self.max - p).min_element();
                if d < inflate {
                    free[y * w + x] = false;
                }
            }
        }
        let cell = |p: Vec2| -> (usize, usize) {
            let c = ((p - self.min) / res).floor();
            (
                (c.x.max(0.0) as usize).min(w - 1),
                (c.y.max(0.0) as usize).min(h - 1),
            )
        };
        let mut seeds: Vec<(usize, usize)> = self
            .doors
            .iter()
            .map(|d| cell(d.center + d.side.inward() * (inflate + 0.1)))
            .collect();
        if let Some(e) = self.entrance {
            seeds.push(cell(e));
        }
        if seeds.is_empty() {
            return Ok(());
        }
        for &(x, y) in &seeds {
            if !free[y * w + x] {
                return Err(LayoutError("furniture blocks a doorway".into()));
            }
        }
        let mut seen = vec![false; w * h];
        let mut stack = vec![seeds[0]];
        seen[seeds[0].1 * w + seeds[0].0] = true;
        let mut reached = 0usize;
        while let Some((x, y)) = stack.pop() {
            reached += 1;
            let mut visit = |nx: usize, ny: usize| {
                let i = ny * w + nx;
                if free[i] && !seen[i] {
                    seen[i] = true;
                    stack.push((nx, ny));
                }
            };
            if x > 0 {
                visit(x - 1, y);
            }
            if x + 1 < w {
                visit(x + 1, y);
            }
            if y > 0 {
                visit(x, y - 1);
            }
            if y + 1 < h {
                visit(x, y + 1);
            }
        }
        if seeds.iter().any(|&(x, y)| !seen[y * w + x]) {
            return Err(LayoutError(
                "furniture cuts the way between two doorways".into(),
            ));
        }
        let reached_m2 = reached as f32 * res * res;
        if reached_m2 < 0.6 {
            return Err(LayoutError(format!(
                "only {reached_m2:.2} m² of floor stays reachable"
            )));
        }
        Ok(())
    }
}

/// Lays out one room of `scene` (a taxonomy scene name). Unknown names lay out nothing
/// but a few pieces of clutter (the caller checks names against the taxonomy first).
pub fn lay_out(scene: &str, ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    if ctx.entrance.is_some() && ctx.building == BuildingKind::Apartment && scene != "corridor" {
        // The key dish by the entrance comes first, wherever the entrance is.
        home::entrance_cabinet(ctx);
    }
    match scene {
        "bedroom" => home::bedroom(ctx),
        "living_room" => home::living_room(ctx),
        "kitchen" => home::kitchen(ctx),
        "bathroom" => home::bathroom(ctx),
        "dining_room" => home::dining_room(ctx),
        "corridor" => home::corridor(ctx),
        "recreation_room" => home::recreation_room(ctx),
        "conference_room" => seating::conference_room(ctx),
        "classroom" => seating::classroom(ctx),
        "dining_area" => seating::dining_area(ctx),
        "discussion_area" => seating::discussion_area(ctx),
        "lecture_theatre" => seating::lecture_theatre(ctx),
        "office" => work::office(ctx),
        "home_office" => work::home_office(ctx),
        "computer_room" => work::computer_room(ctx),
        "study_space" => work::study_space(ctx),
        "library" => work::library(ctx),
        "printer_room" => service::printer_room(ctx),
        "office_kitchen" => service::office_kitchen(ctx),
        "rest_space" => service::rest_space(ctx),
        "lab" => service::lab(ctx),
        _ => {
            ctx.floor_clutter(1, 1, 1);
            Ok(())
        }
    }?;
    ctx.check_circulation()
}

/// Room size ranges per scene class: (min width, max width, min depth, max depth), metres
/// of clear floor. Grammars are written to succeed at any size in their range.
pub fn size_range(scene: &str) -> (f32, f32, f32, f32) {
    match scene {
        "bedroom" => (3.2, 4.6, 3.2, 4.4),
        "living_room" => (4.2, 6.0, 3.8, 5.2),
        "kitchen" => (3.0, 4.2, 3.0, 4.0),
        "bathroom" => (2.4, 3.2, 2.4, 3.0),
        "dining_room" => (3.6, 4.8, 3.6, 4.6),
        "corridor" => (6.0, 20.0, 1.8, 2.4),
        "recreation_room" => (5.0, 6.5, 4.6, 5.6),
        "home_office" => (3.2, 4.2, 3.2, 4.0),
        "study_space" => (4.4, 6.0, 4.2, 5.6),
        "office" => (4.4, 6.4, 4.2, 5.8),
        "conference_room" => (4.8, 6.8, 4.4, 6.0),
        "classroom" => (6.2, 8.4, 6.0, 8.0),
        "printer_room" => (2.8, 3.8, 2.8, 3.6),
        "office_kitchen" => (4.0, 5.4, 3.8, 5.0),
        "computer_room" => (5.2, 7.6, 5.0, 7.0),
        "lab" => (5.2, 7.6, 5.0, 7.0),
        "library" => (6.4, 9.0, 6.0, 8.0),
        "lecture_theatre" => (9.0, 12.0, 9.0, 11.5),
        "discussion_area" => (5.0, 7.0, 4.6, 6.2),
        "dining_area" => (6.0, 8.6, 5.2, 7.0),
        "rest_space" => (4.2, 6.0, 4.0, 5.2),
        _ => (3.0, 5.0, 3.0, 5.0),
    }
}

/// The look of the walls and risers.
pub fn wall_material(rng: &mut ChaCha8Rng) -> Material {
    let palette = [
        [0.85, 0.83, 0.78],
        [0.80, 0.82, 0.84],
        [0.88, 0.86, 0.80],
        [0.75, 0.78, 0.72],
    ];
    let base = palette[rng.random_range(0..palette.len())];
    Material {
        albedo: base,
        texture: Texture::Noise {
            scale_m: 0.4,
            contrast: 0.06,
        },
    }
}
