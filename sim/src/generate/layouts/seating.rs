//! The tables-and-chairs group the scene classifier is measured on: conference room,
//! classroom, dining area, discussion area, lecture theatre. All five draw the same kinds
//! of things in similar numbers (tables, about three chairs per table, a whiteboard or a
//! podium in some, bottles, laptops, books, plants, bins); only the arrangement differs:
//! one long table or a U (conference), rows facing a board (classroom), a regular grid of
//! four-seat tables (dining area), loose clusters of round tables (discussion area),
//! raised tiers of long rows (lecture theatre).

use super::{LayoutError, RoomCtx, Side};
use crate::generate::furniture::SizeHint;
use crate::world::Wall;
use glam::Vec2;
use std::f32::consts::{FRAC_PI_2, PI};

/// The shared extras of the group: a board, a podium, things on the tables, a plant and a
/// bin. `board_p` and `podium_p` differ a little per class.
fn shared_extras(ctx: &mut RoomCtx, front: Option<Side>, board_p: f64, podium_p: f64) {
    if ctx.chance(board_p) {
        let t = ctx.make("whiteboard", SizeHint::default());
        let sides: Vec<Side> = front.into_iter().collect();
        let bottom = ctx.u(0.85, 1.0);
        if ctx.hang(t, &sides, bottom, 20).is_none() {
            let t = ctx.make("whiteboard", SizeHint::small());
            let _ = ctx.place_along_walls(t, &[], 0.0, 20);
        }
    }
    if ctx.chance(podium_p) {
        let t = ctx.make("podium", SizeHint::default());
        let sides: Vec<Side> = front.into_iter().collect();
        let _ = ctx.place_along_walls(t, &sides, 0.0, 20);
    }
    let tables = ctx.of_class("table");
    let n = ctx.n(1, 2 + tables.len() / 2);
    let n = ctx.clutter_count(n);
    for _ in 0..n {
        if tables.is_empty() {
            break;
        }
        let i = tables[ctx.n(0, tables.len() - 1)];
        let class = ["bottle", "laptop", "books", "bottle"][ctx.n(0, 3)];
        let t = ctx.make(class, SizeHint::small());
        let _ = ctx.place_on(i, 0, t, 6);
    }
    let plants = ctx.n(0, 2);
    let bins = ctx.n(0, 1);
    ctx.floor_clutter(plants, bins, 0);
}

/// The wall the room "faces": a long wall without a doorway when there is one.
fn front_wall(ctx: &mut RoomCtx) -> Side {
    let solid = ctx.solid_walls();
    if solid.is_empty() {
        ctx.walls_by_length()[0]
    } else {
        solid[0]
    }
}

/// One long table of 2–3 joined tables, or a U of tables, with chairs all round.
pub fn conference_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let s = ctx.size();
    let along_x = s.x >= s.y;
    let dir = if along_x { Vec2::X } else { Vec2::Y };
    let across = Vec2::new(dir.y, dir.x);
    let c = ctx.free_center();
    let long = if along_x { s.x } else { s.y };
    let short = if along_x { s.y } else { s.x };
    // Table axis yaw: the table's width (local y) runs along `dir`.
    let yaw = if along_x { FRAC_PI_2 } else { 0.0 };
    let td = ctx.u(0.8, 1.0);
    // The U's outer edge stays a chair's depth from the walls.
    let half_gap = ctx.u(0.8, 1.1).min(short * 0.5 - td - 0.75);
    let u_shape = ctx.chance(0.45) && half_gap >= 0.6 && long >= 5.0;
    let mut tables = Vec::new();
    let before = ctx.placed.len();
    if u_shape {
        let centre = ctx.center();
        let ok = u_table(
            ctx,
            centre,
            dir,
            across,
            yaw,
            td,
            half_gap,
            long,
            &mut tables,
        )
        .is_ok();
        if !ok || ctx.of_class("chair").len() < 6 {
            // A doorway or a wall in the way: the long table instead.
            ctx.placed.truncate(before);
            tables.clear();
        }
    }
    if tables.is_empty() {
        long_table(ctx, c, dir, across, yaw, td, long, &mut tables)?;
    }
    finish_conference(ctx, &tables)
}

/// A U of tables: two arms along `dir`, a base across one end, chairs outside.
#[allow(clippy::too_many_arguments)]
fn u_table(
    ctx: &mut RoomCtx,
    c: Vec2,
    dir: Vec2,
    across: Vec2,
    yaw: f32,
    td: f32,
    half_gap: f32,
    long: f32,
    tables: &mut Vec<usize>,
) -> Result<(), LayoutError> {
    {
        // Two arms along `dir`, a base across one end; chairs sit outside the U.
        let arm_tables = if long >= 6.0 { 2 } else { 1 };
        let tw = ctx.u(1.3, 1.6);
        let arm_len = tw * arm_tables as f32;
        let start = c - dir * (arm_len * 0.5);
        for side in [-1.0f32, 1.0] {
            for k in 0..arm_tables {
                let t = ctx.make("table", SizeHint::footprint(td, tw - 0.01));
                let at =
                    start + dir * (tw * (k as f32 + 0.5)) + across * side * (half_gap + td * 0.5);
                tables.push(
                    ctx.place_floor(t, at, yaw)
                        .ok_or_else(|| LayoutError::no_room("U-shaped table"))?,
                );
            }
        }
        let bw = 2.0 * (half_gap + td);
        let t = ctx.make("table", SizeHint::footprint(td, bw));
        let at = start - dir * (td * 0.5 + 0.01);
        let base = ctx
            .place_floor(t, at, yaw - FRAC_PI_2)
            .ok_or_else(|| LayoutError::no_room("U-shaped table"))?;
        tables.push(base);
        // Chairs outside the arms, facing in, and behind the base.
        for side in [-1.0f32, 1.0] {
            let per = arm_tables * 2;
            for k in 0..per {
                let f = (k as f32 + 0.5) / per as f32;
                let pull = ctx.u(0.0, 0.1);
                let at =
                    start + dir * (arm_len * f) + across * side * (half_gap + td + 0.38 + pull);
                let _ = ctx.chair_facing(at, at - across * side, 0.2);
            }
        }
        for k in 0..2 {
            let f = if k == 0 { -0.25 } else { 0.25 };
            let at = start - dir * (td + 0.42) + across * (bw * f);
            let _ = ctx.chair_facing(at, at + dir, 0.2);
        }
    }
    Ok(())
}

/// One long table of 2–3 joined tables along `dir`, chairs on both sides and the ends.
#[allow(clippy::too_many_arguments)]
fn long_table(
    ctx: &mut RoomCtx,
    c: Vec2,
    dir: Vec2,
    across: Vec2,
    yaw: f32,
    td: f32,
    long: f32,
    tables: &mut Vec<usize>,
) -> Result<(), LayoutError> {
    {
        let n = if long >= 6.0 { 3 } else { 2 };
        let tw = ((long - 2.6) / n as f32).clamp(1.2, 1.8);
        let row = tw * n as f32;
        let start = c - dir * (row * 0.5) + across * ctx.u(-0.15, 0.15);
        for k in 0..n {
            let t = ctx.make("table", SizeHint::footprint(td, tw - 0.01));
            let at = start + dir * (tw * (k as f32 + 0.5));
            tables.push(
                ctx.place_floor(t, at, yaw)
                    .ok_or_else(|| LayoutError::no_room("conference table"))?,
            );
        }
        for t in tables.clone() {
            ctx.chairs_around(t, 2, false);
        }
        for (end, s) in [(start, -1.0f32), (start + dir * row, 1.0)] {
            if ctx.chance(0.6) {
                let at = end + dir * s * 0.4;
                let _ = ctx.chair_facing(at, end - dir * s, 0.15);
            }
        }
    }
    Ok(())
}

fn finish_conference(ctx: &mut RoomCtx, tables: &[usize]) -> Result<(), LayoutError> {
    if ctx.of_class("chair").len() < 4 {
        return Err(LayoutError::no_room("conference chairs"));
    }
    if ctx.chance(0.3) {
        let t = ctx.make("projector", SizeHint::default());
        let i = tables[ctx.n(0, tables.len() - 1)];
        let _ = ctx.place_on(i, 0, t, 6);
    }
    let front = front_wall(ctx);
    shared_extras(ctx, Some(front), 0.65, 0.1);
    Ok(())
}

/// Rows of two-seat tables, every chair facing the board on the front wall.
pub fn classroom(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let front = front_wall(ctx);
    let back_dir = front.inward(); // from the board into the room
    let across = Vec2::new(back_dir.y.abs(), back_dir.x.abs());
    let (lo, hi) = ctx.wall_range(front);
    let width = hi - lo;
    let depth = if front.horizontal() {
        ctx.size().y
    } else {
        ctx.size().x
    };
    let front_line = match front {
        Side::South => ctx.min.y,
        Side::North => ctx.max.y,
        Side::West => ctx.min.x,
        Side::East => ctx.max.x,
    };
    let td = ctx.u(0.5, 0.6);
    let tw = ctx.u(1.1, 1.3);
    let pitch = td + 0.95;
    let rows = (((depth - 2.2) / pitch).floor() as usize).clamp(1, 4);
    let cols = (((width - 1.2) / (tw + 0.8)).floor() as usize).clamp(1, 3);
    let cols = ctx.n(cols.saturating_sub(1).max(1), cols);
    let rows = ctx.n(rows.saturating_sub(1).max(1), rows);
    // Matched to a neighbouring conference room: about its seats (two per table), in
    // as many rows as the room allows.
    let (rows, cols) = match ctx.seats_hint {
        Some(seats) => {
            let max_cols = (((width - 1.2) / (tw + 0.8)).floor() as usize).clamp(1, 3);
            let max_rows = (((depth - 2.2) / pitch).floor() as usize).clamp(1, 4);
            let tables = seats.div_ceil(2).clamp(2, max_rows * max_cols);
            let cols = tables.div_ceil(max_rows).clamp(1, max_cols);
            (tables.div_ceil(cols).clamp(1, max_rows), cols)
        }
        None => (rows, cols),
    };
    let mid = (lo + hi) * 0.5;
    let mut placed = 0;
    // A table's width runs across the room; its local +x (front) points at the board.
    let yaw = (-back_dir).to_angle();
    for r in 0..rows {
        for k in 0..cols {
            let along = mid + (k as f32 - (cols as f32 - 1.0) * 0.5) * (tw + 0.8);
            let d = 1.9 + r as f32 * pitch;
            let base = if front.horizontal() {
                Vec2::new(along, front_line)
            } else {
                Vec2::new(front_line, along)
            };
            let at = base + back_dir * d + across * ctx.u(-0.04, 0.04);
            let t = ctx.make("table", SizeHint::footprint(td, tw - 0.01));
            let yaw_jitter = ctx.u(-0.03, 0.03);
            if ctx.place_floor(t, at, yaw + yaw_jitter).is_some() {
                placed += 1;
                // Two pupils per table, side by side behind it.
                for s in [-0.25f32, 0.25] {
                    let pull = ctx.u(0.0, 0.1);
                    let seat = at + back_dir * (td * 0.5 + 0.38 + pull) + across * (tw * s);
                    let _ = ctx.chair_facing(seat, seat - back_dir, 0.12);
                }
            }
        }
    }
    if placed < 2 {
        return Err(LayoutError::no_room("classroom rows"));
    }
    // The teacher's table at the front, the teacher's chair behind it facing the class.
    if ctx.chance(0.6) {
        let (d, w) = (ctx.u(0.6, 0.8), ctx.u(1.2, 1.5));
        let t = ctx.make("table", SizeHint::footprint(d, w));
        let off = ctx.u(-1.0, 1.0);
        let base = if front.horizontal() {
            Vec2::new(mid + off, front_line)
        } else {
            Vec2::new(front_line, mid + off)
        };
        let at = base + back_dir * 1.1;
        if ctx.place_floor(t, at, yaw).is_some() {
            let seat = at - back_dir * (d * 0.5 + 0.38);
            let _ = ctx.chair_facing(seat, seat + back_dir, 0.1);
        }
    }
    shared_extras(ctx, Some(front), 0.9, 0.3);
    Ok(())
}

/// A regular grid of four-seat tables, chairs on every side.
pub fn dining_area(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let s = ctx.size();
    let square = ctx.chance(0.6);
    let (td, tw) = if square {
        (ctx.u(0.75, 0.9), 0.0)
    } else {
        (ctx.u(0.75, 0.85), ctx.u(1.1, 1.4))
    };
    let tw = if square { td } else { tw };
    let pitch_x = tw + 1.45;
    let pitch_y = td + 1.45;
    let nx = (((s.x - 0.8) / pitch_x).floor() as usize).clamp(1, 4);
    let ny = (((s.y - 0.8) / pitch_y).floor() as usize).clamp(1, 3);
    let c = ctx.center() + Vec2::new(ctx.u(-0.2, 0.2), ctx.u(-0.2, 0.2));
    let mut tables = 0;
    for iy in 0..ny {
        for ix in 0..nx {
            let at = c + Vec2::new(
                (ix as f32 - (nx as f32 - 1.0) * 0.5) * pitch_x,
                (iy as f32 - (ny as f32 - 1.0) * 0.5) * pitch_y,
            );
            let t = ctx.make("table", SizeHint::footprint(td, tw - 0.01));
            // Width along map x: yaw pi/2 turns local y onto -x, which is the same line.
            if let Some(i) = ctx.place_floor(t, at, FRAC_PI_2) {
                tables += 1;
                if square {
                    ctx.chairs_around(i, 1, true);
                } else {
                    ctx.chairs_around(i, 2, false);
                }
            }
        }
    }
    if tables < 2 {
        return Err(LayoutError::no_room("dining tables"));
    }
    let front = front_wall(ctx);
    shared_extras(ctx, Some(front), 0.1, 0.0);
    Ok(())
}

/// Loose clusters of round tables with three to five chairs each at uneven angles.
pub fn discussion_area(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let want = ctx.n(2, 4);
    // Cluster spots: cells of a coarse grid in random order, each jittered, so clusters
    // spread over the room without lining up.
    let s = ctx.size();
    let (nx, ny) = (((s.x / 2.4) as usize).max(1), ((s.y / 2.4) as usize).max(1));
    let mut cells: Vec<(usize, usize)> =
        (0..ny).flat_map(|y| (0..nx).map(move |x| (x, y))).collect();
    rand::seq::SliceRandom::shuffle(cells.as_mut_slice(), &mut ctx.rng);
    let cell = Vec2::new(s.x / nx as f32, s.y / ny as f32);
    let mut tables = Vec::new();
    for (cx, cy) in cells {
        if tables.len() == want {
            break;
        }
        for _ in 0..6 {
            let dia = ctx.u(0.8, 1.1);
            let t = ctx.make("table", SizeHint::round(dia));
            let jitter = Vec2::new(ctx.u(-0.25, 0.25), ctx.u(-0.25, 0.25)) * cell;
            let at = ctx.min + (Vec2::new(cx as f32, cy as f32) + 0.5) * cell + jitter;
            let yaw = ctx.u(-PI, PI);
            if let Some(i) = ctx.place_floor(t, at, yaw) {
                tables.push(i);
                break;
            }
        }
    }
    if tables.len() < 2 {
        return Err(LayoutError::no_room("discussion tables"));
    }
    for &t in &tables {
        let n = ctx.n(3, 5);
        ctx.chairs_around_round(t, n);
    }
    shared_extras(ctx, None, 0.55, 0.0);
    Ok(())
}

/// Raised tiers of long rows facing the front (a podium and a board there): each row of
/// tables and chairs stands on a riser one step higher than the row before.
pub fn lecture_theatre(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    // The front is where the doorway is (people enter by the stage), so the tiers rise
    // away from it and never block the way in.
    let front = ctx.doors.first().map(|d| d.side).unwrap_or(Side::South);
    let back_dir = front.inward();
    let across = Vec2::new(back_dir.y.abs(), back_dir.x.abs());
    let (lo, hi) = ctx.wall_range(front);
    let depth = if front.horizontal() {
        ctx.size().y
    } else {
        ctx.size().x
    };
    let front_line = match front {
        Side::South => ctx.min.y,
        Side::North => ctx.max.y,
        Side::West => ctx.min.x,
        Side::East => ctx.max.x,
    };
    let stage = ctx.u(2.6, 3.2);
    let pitch = ctx.u(1.1, 1.25);
    let step = ctx.u(0.15, 0.2);
    let rows = (((depth - stage - 0.3) / pitch).floor() as usize).clamp(1, 6);
    let aisle = ctx.u(1.0, 1.3);
    let block = (hi - lo) - 2.0 * aisle;
    let tw = ctx.u(1.6, 2.0);
    let per_row = ((block / tw).floor() as usize).clamp(1, 5);
    let block = per_row as f32 * tw;
    let mid = (lo + hi) * 0.5 + ctx.u(-0.3, 0.3);
    let yaw = (-back_dir).to_angle();
    let material = super::wall_material(&mut ctx.rng);
    let mut chairs = 0;
    for r in 0..rows {
        let z = step * r as f32;
        let d0 = stage + pitch * r as f32;
        let row_mid = |d: f32| -> Vec2 {
            if front.horizontal() {
                Vec2::new(mid, front_line) + back_dir * d
            } else {
                Vec2::new(front_line, mid) + back_dir * d
            }
        };
        if r > 0 {
            // The riser under this row, from its front edge to the next row.
            let c = row_mid(d0 + pitch * 0.5);
            let a = c - across * (block * 0.5 + 0.2);
            let b = c + across * (block * 0.5 + 0.2);
            ctx.risers.push(Wall {
                a,
                b,
                thickness_m: pitch,
                height_m: z,
                material,
            });
        }
        let table_at = row_mid(d0 + 0.3);
        for k in 0..per_row {
            let at = table_at + across * ((k as f32 - (per_row as f32 - 1.0) * 0.5) * tw);
            let t = ctx.make(
                "table",
                SizeHint {
                    depth_m: Some(0.42),
                    width_m: Some(tw - 0.02),
                    height_m: Some(0.74),
                    ..SizeHint::default()
                },
            );
            // Tables and chairs of one row stand on its riser: their base is the riser top.
            let fits = ctx.fits(&t, at, z, yaw, None);
            if fits {
                ctx.risers.retain(|_| true);
                let i = ctx.place(t, at, z, yaw);
                if i.is_some() {
                    for s in [-1.0f32, 0.0, 1.0] {
                        let seat = at + back_dir * (0.21 + 0.34) + across * (s * tw / 3.0);
                        let ct = ctx.make(
                            "chair",
                            SizeHint {
                                depth_m: Some(0.5),
                                width_m: Some(tw / 3.0 - 0.08),
                                ..SizeHint::default()
                            },
                        );
                        let cy = (-back_dir).to_angle() + ctx.u(-0.1, 0.1);
                        if ctx.place(ct, seat, z, cy).is_some() {
                            chairs += 1;
                        }
                    }
                }
            }
        }
    }
    if chairs < 6 {
        return Err(LayoutError::no_room("lecture theatre rows"));
    }
    shared_extras(ctx, Some(front), 0.9, 0.85);
    Ok(())
}
