//! Grammars of the rooms of a home (and the corridor both buildings share): bedroom,
//! living room, kitchen, bathroom, dining room, corridor, recreation room.

use super::{LayoutError, RoomCtx, Side};
use crate::generate::furniture::SizeHint;
use glam::Vec2;
use std::f32::consts::PI;

/// A bed with its head against a wall, night stands beside it, a wardrobe, maybe a
/// dresser, a desk and a chair.
pub fn bedroom(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let double = ctx.chance(0.6);
    let width = if double {
        ctx.u(1.4, 1.8)
    } else {
        ctx.u(0.9, 1.1)
    };
    let bed_t = ctx.make(
        "bed",
        SizeHint {
            width_m: Some(width),
            ..SizeHint::default()
        },
    );
    let mut walls = ctx.solid_walls();
    walls.extend(ctx.walls_by_length());
    let mut bed = None;
    'outer: for side in walls {
        let (lo, hi) = ctx.wall_range(side);
        let half = bed_t.size.y * 0.5 + 0.55;
        if hi - lo < 2.0 * half {
            continue;
        }
        for _ in 0..8 {
            let along = ctx.u(lo + half, hi - half);
            if let Some(i) = ctx.place_wall(bed_t.clone(), side, along, 0.0) {
                bed = Some((i, side, along));
                break 'outer;
            }
        }
    }
    let (bed, side, along) = bed.ok_or_else(|| LayoutError::no_room("bed"))?;
    let bed_w = ctx.placed[bed].template.size.y;
    let stands = if double { 2 } else { ctx.n(1, 2) };
    let mut first = if ctx.chance(0.5) { 1.0 } else { -1.0 };
    for _ in 0..stands {
        let t = ctx.make("night_stand", SizeHint::default());
        let off = bed_w * 0.5 + t.size.y * 0.5 + 0.04;
        // Along the wall, "left" of the bed in map coordinates is +along.
        if let Some(ns) = ctx.place_wall(t, side, along + first * off, 0.0) {
            let lamp = ctx.make("lamp", SizeHint::small());
            let _ = ctx.place_on(ns, 0, lamp, 8);
        }
        first = -first;
    }
    let wardrobe = ctx.make("wardrobe", SizeHint::default());
    let others: Vec<Side> = Side::ALL.into_iter().filter(|s| *s != side).collect();
    if ctx.place_along_walls(wardrobe, &others, 0.0, 30).is_none() {
        // A small room may take a dresser instead.
        let dresser = ctx.make("dresser", SizeHint::default());
        ctx.place_along_walls(dresser, &others, 0.0, 30)
            .ok_or_else(|| LayoutError::no_room("wardrobe or dresser"))?;
    } else if ctx.chance(0.5) {
        let dresser = ctx.make("dresser", SizeHint::default());
        let _ = ctx.place_along_walls(dresser, &others, 0.0, 20);
    }
    if ctx.chance(0.35) {
        let width2 = ctx.u(1.0, 1.3);
        let desk = ctx.make(
            "desk",
            SizeHint {
                width_m: Some(width2),
                ..SizeHint::default()
            },
        );
        if let Some(d) = ctx.place_along_walls(desk, &others, 0.0, 20) {
            desk_chair(ctx, d);
        }
    }
    if ctx.chance(0.3) {
        let chair = ctx.make("sofa_chair", SizeHint::default());
        let _ = ctx.place_in_corner(chair, 10);
    }
    let n = ctx.n(0, 2);
    ctx.pictures(n);
    let plants = ctx.n(0, 1);
    let bins = ctx.n(0, 1);
    let boxes = ctx.n(0, 1);
    ctx.floor_clutter(plants, bins, boxes);
    let n = ctx.n(1, 4);
    ctx.clutter_on_supports(n, &["books", "bottle", "box", "plant"]);
    Ok(())
}

/// A chair at the front of a desk, facing it.
pub fn desk_chair(ctx: &mut RoomCtx, desk: usize) -> Option<usize> {
    let d = &ctx.placed[desk];
    let front = Vec2::from_angle(d.yaw);
    let at = d.bbox.center.truncate() + front * (d.template.size.x * 0.5 + 0.32);
    let toward = d.bbox.center.truncate();
    let pull = ctx.u(0.0, 0.15);
    ctx.chair_facing(at + front * pull, toward, 0.3)
}

/// A sofa facing a TV on a stand across the room, a coffee table between, armchairs at
/// the sides, end tables, lamps, shelves.
pub fn living_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let mut walls = ctx.solid_walls();
    walls.extend(ctx.walls_by_length());
    let sofa_t = ctx.make("sofa", SizeHint::default());
    let mut sofa = None;
    'outer: for side in walls {
        let (lo, hi) = ctx.wall_range(side);
        let half = sofa_t.size.y * 0.5;
        if hi - lo < 2.0 * half + 0.2 {
            continue;
        }
        for _ in 0..8 {
            let mid = (lo + hi) * 0.5;
            let along = (mid + ctx.u(-0.6, 0.6)).clamp(lo + half, hi - half);
            if let Some(i) = ctx.place_wall(sofa_t.clone(), side, along, 0.0) {
                sofa = Some((i, side, along));
                break 'outer;
            }
        }
    }
    let (sofa, side, along) = sofa.ok_or_else(|| LayoutError::no_room("sofa"))?;
    let depth = ctx.placed[sofa].template.size.x;
    let inward = side.inward();
    let sofa_c = ctx.placed[sofa].bbox.center.truncate();
    // The TV on the opposite wall, facing the sofa.
    let stand = ctx.make("tv_stand", SizeHint::default());
    if let Some(st) = ctx
        .place_wall(stand.clone(), side.opposite(), along, 0.0)
        .or_else(|| ctx.place_along_walls(stand, &[side.opposite()], 0.0, 10))
    {
        let tv = ctx.make("tv", SizeHint::default());
        let _ = ctx.place_on_at(st, 0, tv, Vec2::new(-0.05, 0.0), 0.0);
    }
    let ct = ctx.make("coffee_table", SizeHint::default());
    let gap = ctx.u(0.35, 0.5);
    let at = sofa_c + inward * (depth * 0.5 + gap + ct.size.x * 0.5);
    let ct_yaw = ctx.placed[sofa].yaw;
    let _ = ctx.place_floor(ct, at, ct_yaw);
    // Armchairs at the coffee table's ends, facing it.
    let chairs = ctx.n(0, 2);
    let along_dir = Vec2::new(inward.y.abs(), inward.x.abs());
    for i in 0..chairs {
        let s = if i == 0 { 1.0 } else { -1.0 };
        let t = ctx.make("sofa_chair", SizeHint::default());
        let spot = at + along_dir * s * (ctx.placed[sofa].template.size.y * 0.5 + 0.55);
        let yaw = (at - spot).to_angle() + ctx.u(-0.2, 0.2);
        let _ = ctx.place_floor(t, spot, yaw);
    }
    for s in [1.0, -1.0] {
        if ctx.chance(0.6) {
            let t = ctx.make("end_table", SizeHint::default());
            let off = ctx.placed[sofa].template.size.y * 0.5 + t.size.y * 0.5 + 0.05;
            if let Some(e) = ctx.place_wall(t, side, along + s * off, 0.0) {
                let lamp = ctx.make("lamp", SizeHint::small());
                let _ = ctx.place_on(e, 0, lamp, 6);
            }
        }
    }
    for _ in 0..ctx.n(0, 2) {
        let p = ctx.make("pillow", SizeHint::default());
        let _ = ctx.place_on(sofa, 0, p, 8);
    }
    for _ in 0..ctx.n(0, 2) {
        let class = if ctx.chance(0.6) {
            "bookshelf"
        } else {
            "shelf"
        };
        let t = ctx.make(class, SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.5) {
        let lamp = ctx.make("lamp", SizeHint::default());
        let _ = ctx.place_in_corner(lamp, 10);
    }
    if ctx.chance(0.25) {
        let o = ctx.make("ottoman", SizeHint::default());
        let _ = ctx.scatter(o, 10);
    }
    let n = ctx.n(1, 3);
    ctx.pictures(n);
    let plants2 = ctx.n(1, 2);
    let bins2 = ctx.n(0, 1);
    ctx.floor_clutter(plants2, bins2, 0);
    let n = ctx.n(2, 5);
    ctx.clutter_on_supports(n, &["books", "plant", "bottle", "box"]);
    Ok(())
}

/// Base units along one or two walls: fridge, counters, sink, stove, dishwasher;
/// a microwave on a counter; maybe a small table with chairs.
pub fn kitchen(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let walls = ctx.solid_walls();
    let mut order = walls.clone();
    order.extend(ctx.walls_by_length());
    order.dedup();
    let mut units = vec!["fridge", "counter", "sink", "counter", "stove", "counter"];
    if ctx.chance(0.6) {
        units.insert(4, "dishwasher");
    }
    if ctx.chance(0.3) {
        units.push("washing_machine");
    }
    let placed = run_of_units(ctx, &order, &units);
    for must in ["fridge", "sink", "stove"] {
        if !placed.iter().any(|(c, _)| *c == must) {
            return Err(LayoutError::no_room(must));
        }
    }
    let counters: Vec<usize> = placed
        .iter()
        .filter(|(c, _)| *c == "counter")
        .map(|(_, i)| *i)
        .collect();
    for app in ["microwave", "coffee_machine"] {
        if ctx.chance(0.7) && !counters.is_empty() {
            let c = counters[ctx.n(0, counters.len() - 1)];
            let t = ctx.make(app, SizeHint::default());
            let _ = ctx
                .place_on_at(c, 0, t.clone(), Vec2::new(-0.1, 0.0), 0.0)
                .or_else(|| ctx.place_on(c, 0, t, 6));
        }
    }
    if ctx.size().min_element() >= 3.4 && ctx.chance(0.55) {
        let depth2 = ctx.u(0.7, 0.9);
        let width3 = ctx.u(0.8, 1.2);
        let t = ctx.make("table", SizeHint::footprint(depth2, width3));
        let c = ctx.free_center();
        for _ in 0..6 {
            let at = c + Vec2::new(ctx.u(-0.4, 0.4), ctx.u(-0.4, 0.4));
            let yaw = if ctx.chance(0.5) { 0.0 } else { PI / 2.0 };
            if let Some(table) = ctx.place_floor(t.clone(), at, yaw) {
                ctx.chairs_around(table, 1, false);
                break;
            }
        }
    }
    ctx.floor_clutter(0, 1, 0);
    let n = ctx.n(2, 5);
    ctx.clutter_on_supports(n, &["bottle", "bottle", "box", "plant", "books"]);
    Ok(())
}

/// Places `units` side by side along the walls in `sides` order (a kitchen run), moving to
/// the next wall when one is full. Returns what was placed.
pub fn run_of_units(
    ctx: &mut RoomCtx,
    sides: &[Side],
    units: &[&'static str],
) -> Vec<(&'static str, usize)> {
    let mut out = Vec::new();
    let mut si = 0;
    let mut cursor: Option<f32> = None;
    let mut k = 0;
    while k < units.len() && si < sides.len() {
        let side = sides[si];
        let (lo, hi) = ctx.wall_range(side);
        let hint = match units[k] {
            "counter" => SizeHint {
                width_m: Some(ctx.u(0.6, 1.4)),
                ..SizeHint::default()
            },
            _ => SizeHint::default(),
        };
        let t = ctx.make(units[k], hint);
        let start = cursor.unwrap_or(lo + ctx.u(0.0, 0.3));
        let along = start + t.size.y * 0.5;
        if along + t.size.y * 0.5 > hi {
            si += 1;
            cursor = None;
            continue;
        }
        match ctx.place_wall(t.clone(), side, along, 0.0) {
            Some(i) => {
                out.push((units[k], i));
                cursor = Some(along + t.size.y * 0.5 + 0.005);
                k += 1;
            }
            None => {
                // Something (a doorway approach) is in the way: skip ahead a little.
                cursor = Some(start + 0.25);
            }
        }
    }
    out
}

/// Toilet, sink with a mirror above, a bathtub or a shower, towels.
pub fn bathroom(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let mut walls = ctx.solid_walls();
    walls.extend(ctx.walls_by_length());
    let wet = if ctx.chance(0.55) {
        "bathtub"
    } else {
        "shower"
    };
    let mut wet_t = ctx.make(wet, SizeHint::default());
    let mut ok = None;
    'tub: for side in &walls {
        let (lo, hi) = ctx.wall_range(*side);
        for along in [
            lo + wet_t.size.y * 0.5 + 0.01,
            hi - wet_t.size.y * 0.5 - 0.01,
        ] {
            if let Some(i) = ctx.place_wall(wet_t.clone(), *side, along, 0.0) {
                ok = Some(i);
                break 'tub;
            }
        }
        if wet == "bathtub" {
            wet_t = ctx.make("shower", SizeHint::default());
        }
    }
    ok.ok_or_else(|| LayoutError::no_room("bathtub or shower"))?;
    let toilet = ctx.make("toilet", SizeHint::default());
    ctx.place_along_walls(toilet, &[], 0.0, 40)
        .ok_or_else(|| LayoutError::no_room("toilet"))?;
    let sink_t = ctx.make("sink", SizeHint::default());
    let sink = ctx
        .place_along_walls(sink_t, &[], 0.0, 40)
        .ok_or_else(|| LayoutError::no_room("sink"))?;
    // The mirror hangs above the sink on the same wall.
    let s = &ctx.placed[sink];
    let (c, yaw) = (s.bbox.center.truncate(), s.yaw);
    let back = c - Vec2::from_angle(yaw) * (s.template.size.x * 0.5);
    let mirror = ctx.make("mirror", SizeHint::default());
    let at = back + Vec2::from_angle(yaw) * (mirror.size.x * 0.5 + 0.01);
    let bottom = ctx.u(1.15, 1.3);
    let _ = ctx.place(mirror, at, bottom, yaw);
    for _ in 0..ctx.n(1, 2) {
        let towel = ctx.make("towel", SizeHint::default());
        let bottom = ctx.u(0.8, 1.1);
        let _ = ctx.hang(towel, &[], bottom, 12);
    }
    if ctx.chance(0.4) {
        let t = ctx.make("washing_machine", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.35) {
        let width4 = ctx.u(0.5, 0.8);
        let t = ctx.make(
            "cabinet",
            SizeHint {
                width_m: Some(width4),
                ..SizeHint::default()
            },
        );
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let bins3 = ctx.n(0, 1);
    ctx.floor_clutter(0, bins3, 0);
    let n = ctx.n(1, 3);
    ctx.clutter_on_supports(n, &["bottle", "towel", "bottle"]);
    Ok(())
}

/// A table in the middle with chairs around it, a sideboard along a wall.
pub fn dining_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let size = ctx.size();
    let along_x = size.x >= size.y;
    let seats_per_side = ctx.n(2, 3);
    let width = 0.6 * seats_per_side as f32 + ctx.u(0.1, 0.4);
    let depth3 = ctx.u(0.85, 1.0);
    let t = ctx.make("table", SizeHint::footprint(depth3, width));
    let yaw = if along_x { PI / 2.0 } else { 0.0 };
    let mut table = None;
    for _ in 0..10 {
        let at = ctx.center() + Vec2::new(ctx.u(-0.3, 0.3), ctx.u(-0.3, 0.3));
        let yaw_jitter = ctx.u(-0.05, 0.05);
        if let Some(i) = ctx.place_floor(t.clone(), at, yaw + yaw_jitter) {
            table = Some(i);
            break;
        }
    }
    let table = table.ok_or_else(|| LayoutError::no_room("dining table"))?;
    let ends = ctx.chance(0.5);
    if ctx.chairs_around(table, seats_per_side, ends) < 3 {
        return Err(LayoutError::no_room("dining chairs"));
    }
    let class = if ctx.chance(0.5) {
        "cabinet"
    } else {
        "dresser"
    };
    let t = ctx.make(class, SizeHint::default());
    let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    if ctx.chance(0.4) {
        let t = ctx.make("shelf", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let n = ctx.n(1, 2);
    ctx.pictures(n);
    let plants3 = ctx.n(0, 2);
    ctx.floor_clutter(plants3, 0, 0);
    let n = ctx.n(1, 4);
    ctx.clutter_on_supports(n, &["bottle", "plant", "books"]);
    Ok(())
}

/// Pieces along the walls only, leaving the middle lane free: coat rack, a cabinet with
/// the key dish by an apartment's entrance, benches, lockers, a water dispenser, plants.
pub fn corridor(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let home = ctx.building == garvey_core::mission::BuildingKind::Apartment;
    // The lane down the middle stays clear.
    let s = ctx.size();
    let c = ctx.center();
    let lane = if s.x >= s.y {
        Vec2::new(s.x, 0.9)
    } else {
        Vec2::new(0.9, s.y)
    };
    ctx.keep_clear.push((c - lane * 0.5, c + lane * 0.5));
    if home {
        entrance_cabinet(ctx);
        let rack = ctx.make("coat_rack", SizeHint::default());
        let _ = ctx.place_in_corner(rack, 10);
        if ctx.chance(0.5) {
            let width5 = ctx.u(0.8, 1.2);
            let b = ctx.make("bench", SizeHint::footprint(0.35, width5));
            let _ = ctx.place_along_walls(b, &[], 0.0, 20);
        }
    } else {
        for _ in 0..ctx.n(0, 4) {
            let l = ctx.make(
                "locker",
                SizeHint {
                    depth_m: Some(0.4),
                    ..SizeHint::default()
                },
            );
            let _ = ctx.place_along_walls(l, &[], 0.0, 10);
        }
        if ctx.chance(0.6) {
            let w = ctx.make("water_dispenser", SizeHint::default());
            let _ = ctx.place_along_walls(w, &[], 0.0, 20);
        }
        for _ in 0..ctx.n(0, 2) {
            let width6 = ctx.u(1.0, 1.6);
            let b = ctx.make("bench", SizeHint::footprint(0.4, width6));
            let _ = ctx.place_along_walls(b, &[], 0.0, 20);
        }
        if ctx.chance(0.3) {
            let t = ctx.make("coat_rack", SizeHint::default());
            let _ = ctx.place_in_corner(t, 10);
        }
    }
    let n = ctx.n(1, 3);
    ctx.pictures(n);
    let plants4 = ctx.n(0, 2);
    let bins4 = ctx.n(0, 1);
    ctx.floor_clutter(plants4, bins4, 0);
    Ok(())
}

/// A cabinet with the key dish on it by the entrance (apartments). Any room holding the
/// entrance gets one.
pub fn entrance_cabinet(ctx: &mut RoomCtx) -> Option<usize> {
    let e = ctx.entrance?;
    let depth4 = ctx.u(0.35, 0.45);
    let width7 = ctx.u(0.6, 0.9);
    let height = ctx.u(0.8, 1.0);
    let t = ctx.make(
        "cabinet",
        SizeHint {
            depth_m: Some(depth4),
            width_m: Some(width7),
            height_m: Some(height),
            ..SizeHint::default()
        },
    );
    // Nearest walls to the entrance first.
    let mut sides = Side::ALL.to_vec();
    sides.sort_by(|a, b| {
        let d = |s: Side| match s {
            Side::South => e.y - ctx.min.y,
            Side::North => ctx.max.y - e.y,
            Side::West => e.x - ctx.min.x,
            Side::East => ctx.max.x - e.x,
        };
        d(*a).total_cmp(&d(*b))
    });
    for side in sides {
        let along0 = if side.horizontal() { e.x } else { e.y };
        for k in 0..12 {
            let off = (k / 2 + 1) as f32 * 0.3 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let (lo, hi) = ctx.wall_range(side);
            let along = (along0 + off).clamp(lo + t.size.y * 0.5, hi - t.size.y * 0.5);
            if let Some(cab) = ctx.place_wall(t.clone(), side, along, 0.0) {
                let dish = ctx.make("key_dish", SizeHint::default());
                let y = ctx.u(-0.15, 0.15);
                if ctx
                    .place_on_at(cab, 0, dish.clone(), Vec2::new(0.0, y), 0.0)
                    .is_none()
                {
                    let _ = ctx.place_on(cab, 0, dish, 10);
                }
                return Some(cab);
            }
        }
    }
    None
}

/// A ping-pong or pool table in the middle, a sofa and a TV along the walls, stools.
pub fn recreation_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let game = if ctx.chance(0.5) {
        "ping_pong_table"
    } else {
        "pool_table"
    };
    let t = ctx.make(game, SizeHint::default());
    let s = ctx.size();
    let yaw = if s.x >= s.y { PI / 2.0 } else { 0.0 };
    let mut ok = false;
    for _ in 0..10 {
        let at = ctx.center() + Vec2::new(ctx.u(-0.5, 0.5), ctx.u(-0.5, 0.5));
        let yaw_jitter2 = ctx.u(-0.05, 0.05);
        if ctx.place_floor(t.clone(), at, yaw + yaw_jitter2).is_some() {
            ok = true;
            break;
        }
    }
    if !ok {
        return Err(LayoutError::no_room(game));
    }
    let sofa = ctx.make("sofa", SizeHint::default());
    let sofa = ctx.place_along_walls(sofa, &[], 0.0, 30);
    if ctx.chance(0.6) {
        let stand = ctx.make("tv_stand", SizeHint::default());
        let side = sofa.map(|_| ()).and(None::<Side>);
        let sides: Vec<Side> = side.into_iter().collect();
        if let Some(st) = ctx.place_along_walls(stand, &sides, 0.0, 20) {
            let tv = ctx.make("tv", SizeHint::default());
            let _ = ctx.place_on_at(st, 0, tv, Vec2::ZERO, 0.0);
        }
    }
    for _ in 0..ctx.n(1, 3) {
        let t = ctx.make("stool", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 10);
    }
    if ctx.chance(0.5) {
        let t = ctx.make("shelf", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.4) {
        let t = ctx.make("coffee_table", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let n = ctx.n(0, 2);
    ctx.pictures(n);
    let plants5 = ctx.n(0, 2);
    let bins5 = ctx.n(0, 1);
    ctx.floor_clutter(plants5, bins5, 0);
    let n = ctx.n(1, 3);
    ctx.clutter_on_supports(n, &["bottle", "books", "box"]);
    Ok(())
}
