//! The desks-and-shelves group the scene classifier is measured on: office, home office,
//! computer room, study space, library. All five draw desks with chairs, monitors,
//! keyboards, computers or laptops, lamps, books, shelves, file cabinets and plants from
//! one content sampler ([`equip_desk`], [`shared_extras`]); the arrangement differs:
//! back-to-back desk islands (office), one or two desks against the walls (home office),
//! an unbroken run of desks along the walls (computer room), rows of screened carrels
//! (study space), parallel rows of bookshelves beside a reading area (library).

use super::home::desk_chair;
use super::{LayoutError, RoomCtx, Side};
use crate::generate::furniture::SizeHint;
use glam::Vec2;
use std::f32::consts::{FRAC_PI_2, PI};

/// Puts a chair at a desk and the usual things on it. `monitor_p` is the chance of a
/// monitor (else maybe a laptop).
pub fn equip_desk(ctx: &mut RoomCtx, desk: usize, monitor_p: f64) {
    let _ = desk_chair(ctx, desk);
    let d = ctx.placed[desk].template.size;
    let back = -d.x * 0.5 + 0.15;
    if ctx.chance(monitor_p) {
        let monitors = if ctx.chance(0.25) { 2 } else { 1 };
        for k in 0..monitors {
            let y = if monitors == 2 {
                (k as f32 - 0.5) * 0.58
            } else {
                ctx.u(-0.1, 0.1)
            };
            let t = ctx.make("monitor", SizeHint::default());
            let jitter = ctx.u(-0.1, 0.1);
            let _ = ctx.place_on_at(desk, 0, t, Vec2::new(back, y), jitter);
        }
        let kb = ctx.make("keyboard", SizeHint::default());
        let jitter2 = ctx.u(-0.08, 0.08);
        let jitter3 = ctx.u(-0.1, 0.1);
        let _ = ctx.place_on_at(desk, 0, kb, Vec2::new(back + 0.28, jitter2), jitter3);
        if ctx.chance(0.5) {
            let pc = ctx.make("computer", SizeHint::default());
            let side = if ctx.chance(0.5) { 1.0 } else { -1.0 };
            let _ = ctx.place_on_at(
                desk,
                0,
                pc,
                Vec2::new(-d.x * 0.5 + 0.23, side * (d.y * 0.5 - 0.12)),
                0.0,
            );
        }
    } else if ctx.chance(0.7) {
        let t = ctx.make("laptop", SizeHint::default());
        let _ = ctx.place_on(desk, 0, t, 8);
    }
    if ctx.chance(0.3) {
        let t = ctx.make("lamp", SizeHint::small());
        let _ = ctx.place_on(desk, 0, t, 6);
    }
    if ctx.chance(0.5) {
        let t = ctx.make("books", SizeHint::small());
        let _ = ctx.place_on(desk, 0, t, 6);
    }
}

/// The group's shared extras along the walls: `shelves` bookshelves or shelves, file
/// cabinets, a plant, a bin; books on the shelves.
pub fn shared_extras(ctx: &mut RoomCtx, shelves: usize, cabinets: usize) {
    for _ in 0..shelves {
        let class = if ctx.chance(0.65) {
            "bookshelf"
        } else {
            "shelf"
        };
        let t = ctx.make(class, SizeHint::default());
        if let Some(i) = ctx.place_along_walls(t, &[], 0.0, 20) {
            fill_shelf(ctx, i);
        }
    }
    for _ in 0..cabinets {
        let t = ctx.make("file_cabinet", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let plants = ctx.n(0, 2);
    let bins = ctx.n(0, 1);
    let boxes = ctx.n(0, 1);
    ctx.floor_clutter(plants, bins, boxes);
}

/// Books (and now and then a box) on a shelf's boards.
pub fn fill_shelf(ctx: &mut RoomCtx, shelf: usize) {
    let boards = ctx.placed[shelf].template.surfaces.len();
    for b in 1..boards {
        for _ in 0..ctx.n(0, 2) {
            let class = if ctx.chance(0.85) { "books" } else { "box" };
            let hint = if class == "box" {
                SizeHint::small()
            } else {
                SizeHint::default()
            };
            let t = ctx.make(class, hint);
            let _ = ctx.place_on(shelf, b, t, 6);
        }
    }
}

fn desk_hint(ctx: &mut RoomCtx) -> SizeHint {
    SizeHint {
        width_m: Some(ctx.u(1.2, 1.6)),
        depth_m: Some(ctx.u(0.7, 0.8)),
        ..SizeHint::default()
    }
}

/// Desk islands: pairs of desks back to back in the middle, with shelves and cabinets
/// along the walls.
pub fn office(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let s = ctx.size();
    let along_x = s.x >= s.y;
    let dir = if along_x { Vec2::X } else { Vec2::Y };
    let across = Vec2::new(dir.y, dir.x);
    let long = if along_x { s.x } else { s.y };
    let hint = desk_hint(ctx);
    let w = hint.width_m.unwrap_or(1.4);
    let d = hint.depth_m.unwrap_or(0.75);
    let pairs = (((long - 2.0) / w).floor() as usize).clamp(1, 3);
    let pairs = ctx.n(pairs.saturating_sub(1).max(1), pairs);
    let c = ctx.center() + across * ctx.u(-0.2, 0.2);
    let mut desks = Vec::new();
    for k in 0..pairs {
        let at = c + dir * ((k as f32 - (pairs as f32 - 1.0) * 0.5) * (w + 0.02));
        for side in [-1.0f32, 1.0] {
            let t = ctx.make("desk", hint);
            // The user sits on the outside of the island: the desk's front faces away.
            let yaw = (across * side).to_angle();
            if let Some(i) = ctx.place_floor(t, at + across * side * (d * 0.5 + 0.01), yaw) {
                desks.push(i);
            }
        }
    }
    if desks.len() < 2 {
        return Err(LayoutError::no_room("office desk island"));
    }
    for &i in &desks {
        equip_desk(ctx, i, 0.8);
    }
    let shelves = ctx.n(1, 2);
    let cabinets = ctx.n(0, 2);
    shared_extras(ctx, shelves, cabinets);
    let n = ctx.n(0, 1);
    ctx.pictures(n);
    Ok(())
}

/// One to three desks against the walls, shelves, a lamp, perhaps an armchair.
pub fn home_office(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let n = ctx.n(1, 3);
    let mut sides = ctx.solid_walls();
    sides.extend(ctx.walls_by_length());
    let mut desks = Vec::new();
    for k in 0..n {
        let hint = desk_hint(ctx);
        let t = ctx.make("desk", hint);
        let pref: Vec<Side> = sides
            .iter()
            .copied()
            .skip(k.min(sides.len() - 1))
            .take(2)
            .collect();
        if let Some(i) = ctx.place_along_walls(t, &pref, 0.0, 25) {
            desks.push(i);
        }
    }
    if desks.is_empty() {
        return Err(LayoutError::no_room("desk"));
    }
    for &i in &desks {
        equip_desk(ctx, i, 0.75);
    }
    let shelves = ctx.n(1, 2);
    let cabinets = ctx.n(0, 1);
    shared_extras(ctx, shelves, cabinets);
    if ctx.chance(0.4) {
        let t = ctx.make("lamp", SizeHint::default());
        let _ = ctx.place_in_corner(t, 10);
    }
    let n = ctx.n(0, 2);
    ctx.pictures(n);
    Ok(())
}

/// Desks side by side along every wall, a monitor, keyboard and computer on each, chairs
/// with their backs to the middle of the room.
pub fn computer_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let hint = SizeHint {
        width_m: Some(ctx.u(1.1, 1.3)),
        depth_m: Some(ctx.u(0.7, 0.8)),
        ..SizeHint::default()
    };
    let w = hint.width_m.unwrap_or(1.2);
    let mut desks = Vec::new();
    let want = ctx.n(4, 8);
    for side in ctx.walls_by_length() {
        let (lo, hi) = ctx.wall_range(side);
        let mut along = lo + 0.9 + w * 0.5;
        while along + w * 0.5 < hi - 0.9 && desks.len() < want {
            let t = ctx.make("desk", hint);
            match ctx.place_wall(t, side, along, 0.0) {
                Some(i) => {
                    desks.push(i);
                    along += w + 0.01;
                }
                None => along += 0.3,
            }
        }
    }
    if desks.len() < 3 {
        return Err(LayoutError::no_room("computer desks"));
    }
    for &i in &desks {
        equip_desk(ctx, i, 0.9);
    }
    let shelves = ctx.n(1, 2);
    let cabinets = ctx.n(0, 1);
    shared_extras(ctx, shelves, cabinets);
    if ctx.chance(0.4) {
        let t = ctx.make("printer", SizeHint::small());
        let _ = ctx.clutter_spot_on_desk(&desks, t);
    }
    Ok(())
}

impl RoomCtx {
    /// Puts `t` on one of `desks` (a desktop printer, a box).
    fn clutter_spot_on_desk(
        &mut self,
        desks: &[usize],
        t: crate::generate::furniture::Template,
    ) -> Option<usize> {
        for _ in 0..4 {
            let d = desks[self.n(0, desks.len() - 1)];
            if let Some(i) = self.place_on(d, 0, t.clone(), 6) {
                return Some(i);
            }
        }
        None
    }
}

/// Rows of screened carrels: back-to-back pairs in a line, or single carrels facing a wall.
pub fn study_space(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let s = ctx.size();
    let along_x = s.x >= s.y;
    let dir = if along_x { Vec2::X } else { Vec2::Y };
    let across = Vec2::new(dir.y, dir.x);
    let long = if along_x { s.x } else { s.y };
    let short = if along_x { s.y } else { s.x };
    let w = ctx.u(0.9, 1.1);
    let d = ctx.u(0.6, 0.7);
    let hint = SizeHint {
        width_m: Some(w),
        depth_m: Some(d),
        small: true,
        ..SizeHint::default()
    };
    let per_row = (((long - 2.0) / (w + 0.02)).floor() as usize).clamp(1, 5);
    let rows = if short >= 5.0 { 2 } else { 1 };
    let mut desks = Vec::new();
    for r in 0..rows {
        let off = if rows == 1 {
            0.0
        } else {
            (r as f32 - 0.5) * (short * 0.45)
        };
        let row_c = ctx.center() + across * off;
        for k in 0..per_row {
            let at = row_c + dir * ((k as f32 - (per_row as f32 - 1.0) * 0.5) * (w + 0.02));
            for side in [-1.0f32, 1.0] {
                let t = ctx.make("desk", hint);
                let yaw = (across * side).to_angle();
                if let Some(i) = ctx.place_floor(t, at + across * side * (d * 0.5 + 0.01), yaw) {
                    desks.push(i);
                }
            }
        }
    }
    if desks.len() < 2 {
        return Err(LayoutError::no_room("study carrels"));
    }
    // Keep the group's desk counts close: a study space seats up to about eight.
    while desks.len() > 8 {
        let i = desks.pop().unwrap_or_default();
        ctx.placed.remove(i);
    }
    for &i in &desks {
        equip_desk(ctx, i, 0.65);
    }
    let shelves = ctx.n(2, 3);
    let cabinets = ctx.n(0, 1);
    shared_extras(ctx, shelves, cabinets);
    Ok(())
}

/// Parallel rows of back-to-back bookshelves across one half of the room, a reading area
/// of desks with chairs (and a catalogue monitor or two) in the other.
pub fn library(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let s = ctx.size();
    let along_x = s.x >= s.y;
    let dir = if along_x { Vec2::X } else { Vec2::Y };
    let across = Vec2::new(dir.y, dir.x);
    let long = if along_x { s.x } else { s.y };
    let short = if along_x { s.y } else { s.x };
    let stacks_first = ctx.chance(0.5);
    let sgn = if stacks_first { -1.0 } else { 1.0 };
    // The stacks: rows running across the room, spaced for a wheelchair between them.
    let shelf_d = ctx.u(0.35, 0.42);
    let unit_w = ctx.u(0.9, 1.1);
    let pitch = 2.0 * shelf_d + 1.1;
    let rows = (((long * 0.5 - 0.8) / pitch).floor() as usize).clamp(1, 2);
    let units = (((short - 2.4) / unit_w).floor() as usize).clamp(1, 2);
    let c = ctx.center();
    let mut shelves = Vec::new();
    for r in 0..rows {
        let along = sgn * (0.6 + pitch * (r as f32 + 0.5));
        let row_c = c + dir * along;
        for k in 0..units {
            let at_y = (k as f32 - (units as f32 - 1.0) * 0.5) * unit_w;
            for side in [-1.0f32, 1.0] {
                let t = ctx.make(
                    "bookshelf",
                    SizeHint {
                        depth_m: Some(shelf_d),
                        width_m: Some(unit_w - 0.02),
                        ..SizeHint::default()
                    },
                );
                let at = row_c + across * at_y + dir * side * (shelf_d * 0.5 + 0.005);
                let yaw = (dir * side).to_angle();
                if let Some(i) = ctx.place_floor(t, at, yaw) {
                    shelves.push(i);
                }
            }
        }
    }
    if shelves.len() < 2 {
        return Err(LayoutError::no_room("library stacks"));
    }
    for &i in &shelves {
        fill_shelf(ctx, i);
    }
    // Reading area: desks in a row across the other half.
    let n = ctx.n(3, 5);
    let hint = desk_hint(ctx);
    let w = hint.width_m.unwrap_or(1.4);
    let row_c = c - dir * sgn * (long * 0.25);
    let mut desks = Vec::new();
    for k in 0..n {
        let at = row_c + across * ((k as f32 - (n as f32 - 1.0) * 0.5) * (w + 0.9));
        let t = ctx.make("desk", hint);
        let yaw = (dir * sgn).to_angle() + ctx.u(-0.05, 0.05);
        if let Some(i) = ctx.place_floor(t, at, yaw) {
            desks.push(i);
        }
    }
    if desks.is_empty() {
        return Err(LayoutError::no_room("reading desks"));
    }
    for &i in &desks {
        equip_desk(ctx, i, 0.6);
    }
    let extra = ctx.n(0, 1);
    let cabinets = ctx.n(0, 1);
    shared_extras(ctx, extra, cabinets);
    let _ = (FRAC_PI_2, PI);
    Ok(())
}
