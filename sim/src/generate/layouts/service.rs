//! Grammars of the office floor's service rooms: printer room, office kitchen, rest
//! space, lab.

use super::home::run_of_units;
use super::work::fill_shelf;
use super::{LayoutError, RoomCtx};
use crate::generate::furniture::SizeHint;
use glam::Vec2;
use std::f32::consts::{FRAC_PI_2, PI};

/// One or two floor printers against the walls, shelves and cabinets of paper, boxes.
pub fn printer_room(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let n = ctx.n(1, 2);
    let mut printers = 0;
    for _ in 0..n {
        let t = ctx.make("printer", SizeHint::default());
        if ctx.place_along_walls(t, &[], 0.0, 30).is_some() {
            printers += 1;
        }
    }
    if printers == 0 {
        return Err(LayoutError::no_room("printer"));
    }
    for _ in 0..ctx.n(1, 2) {
        let class = ["shelf", "cabinet", "file_cabinet"][ctx.n(0, 2)];
        let t = ctx.make(class, SizeHint::default());
        if let Some(i) = ctx.place_along_walls(t, &[], 0.0, 20)
            && class == "shelf"
        {
            fill_shelf(ctx, i);
        }
    }
    if ctx.chance(0.4) {
        let depth = ctx.u(0.6, 0.8);
        let width = ctx.u(1.0, 1.4);
        let t = ctx.make("table", SizeHint::footprint(depth, width));
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let boxes = ctx.n(1, 3);
    ctx.floor_clutter(0, 1, boxes);
    let n = ctx.n(1, 3);
    ctx.clutter_on_supports(n, &["box", "books", "bottle"]);
    Ok(())
}

/// A counter run with sink, fridge, microwave and coffee machine, a water dispenser,
/// tables with chairs; a vending machine now and then.
pub fn office_kitchen(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let mut order = ctx.solid_walls();
    order.extend(ctx.walls_by_length());
    order.dedup();
    let mut units = vec!["fridge", "counter", "sink", "counter"];
    if ctx.chance(0.5) {
        units.push("dishwasher");
    }
    let placed = run_of_units(ctx, &order[..order.len().min(2)], &units);
    if !placed.iter().any(|(c, _)| *c == "sink") {
        return Err(LayoutError::no_room("kitchen sink"));
    }
    let counters: Vec<usize> = placed
        .iter()
        .filter(|(c, _)| *c == "counter")
        .map(|(_, i)| *i)
        .collect();
    for app in ["microwave", "coffee_machine"] {
        if !counters.is_empty() && ctx.chance(0.85) {
            let c = counters[ctx.n(0, counters.len() - 1)];
            let t = ctx.make(app, SizeHint::default());
            let _ = ctx.place_on(c, 0, t, 8);
        }
    }
    if ctx.chance(0.6) {
        let t = ctx.make("water_dispenser", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.35) {
        let t = ctx.make("vending_machine", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let tables = ctx.n(1, 2);
    for _ in 0..tables {
        let round = ctx.chance(0.4);
        let hint = if round {
            SizeHint::round(ctx.u(0.8, 1.0))
        } else {
            SizeHint::footprint(ctx.u(0.75, 0.9), ctx.u(1.0, 1.4))
        };
        let t = ctx.make("table", hint);
        for _ in 0..10 {
            let m = 1.2;
            let at = Vec2::new(
                ctx.u(ctx.min.x + m, ctx.max.x - m),
                ctx.u(ctx.min.y + m, ctx.max.y - m),
            );
            let yaw = if ctx.chance(0.5) { 0.0 } else { FRAC_PI_2 };
            if let Some(i) = ctx.place_floor(t.clone(), at, yaw) {
                if round {
                    let n = ctx.n(2, 4);
                    ctx.chairs_around_round(i, n);
                } else {
                    let pick = ctx.n(1, 2);
                    ctx.chairs_around(i, pick, false);
                }
                break;
            }
        }
    }
    let plants = ctx.n(0, 1);
    ctx.floor_clutter(plants, 1, 0);
    let n = ctx.n(2, 4);
    ctx.clutter_on_supports(n, &["bottle", "bottle", "box", "plant"]);
    Ok(())
}

/// Sofas and armchairs around a coffee table, plants, maybe a TV or a vending machine.
pub fn rest_space(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let ct = ctx.make("coffee_table", SizeHint::default());
    let mut table = None;
    for _ in 0..12 {
        let at = ctx.center() + Vec2::new(ctx.u(-0.6, 0.6), ctx.u(-0.6, 0.6));
        let yaw = if ctx.chance(0.5) { 0.0 } else { FRAC_PI_2 };
        if let Some(i) = ctx.place_floor(ct.clone(), at, yaw) {
            table = Some(i);
            break;
        }
    }
    let table = table.ok_or_else(|| LayoutError::no_room("coffee table"))?;
    let tb = ctx.placed[table].bbox;
    let c = tb.center.truncate();
    let (ax, ay) = tb.axes_2d();
    let mut seats = 0;
    // Sofas on the table's long sides, armchairs at its ends, all facing it.
    for s in [-1.0f32, 1.0] {
        let class = if seats == 0 || ctx.chance(0.5) {
            "sofa"
        } else {
            "sofa_chair"
        };
        let t = ctx.make(class, SizeHint::default());
        let at = c + ax * s * (tb.half_extents.x + 0.45 + t.size.x * 0.5);
        let yaw = (c - at).to_angle();
        if ctx.place_floor(t, at, yaw).is_some() {
            seats += 1;
        }
    }
    for s in [-1.0f32, 1.0] {
        if ctx.chance(0.6) {
            let t = ctx.make("sofa_chair", SizeHint::default());
            let at = c + ay * s * (tb.half_extents.y + 0.4 + t.size.x * 0.5);
            let yaw = (c - at).to_angle() + ctx.u(-0.2, 0.2);
            if ctx.place_floor(t, at, yaw).is_some() {
                seats += 1;
            }
        }
    }
    if seats == 0 {
        return Err(LayoutError::no_room("rest space seating"));
    }
    for i in ctx.of_class("sofa") {
        if ctx.chance(0.6) {
            let p = ctx.make("pillow", SizeHint::default());
            let _ = ctx.place_on(i, 0, p, 6);
        }
    }
    if ctx.chance(0.4) {
        let t = ctx.make("vending_machine", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.3) {
        let t = ctx.make("tv_stand", SizeHint::default());
        if let Some(st) = ctx.place_along_walls(t, &[], 0.0, 20) {
            let tv = ctx.make("tv", SizeHint::default());
            let _ = ctx.place_on_at(st, 0, tv, Vec2::ZERO, 0.0);
        }
    }
    if ctx.chance(0.5) {
        let t = ctx.make("end_table", SizeHint::default());
        let _ = ctx.place_in_corner(t, 10);
    }
    let plants2 = ctx.n(1, 3);
    let bins = ctx.n(0, 1);
    ctx.floor_clutter(plants2, bins, 0);
    let n = ctx.n(1, 2);
    ctx.pictures(n);
    let n = ctx.n(1, 3);
    ctx.clutter_on_supports(n, &["books", "bottle", "plant"]);
    Ok(())
}

/// Lab benches (long tables) along the walls with stools, a central island, cabinets and
/// shelves, computers on some benches, bottles everywhere.
pub fn lab(ctx: &mut RoomCtx) -> Result<(), LayoutError> {
    let mut benches = Vec::new();
    for side in ctx.walls_by_length().into_iter().take(3) {
        let (lo, hi) = ctx.wall_range(side);
        let w = ctx.u(1.6, 2.2);
        let mut along = lo + 0.2 + w * 0.5;
        while along + w * 0.5 < hi - 0.2 {
            let depth2 = ctx.u(0.7, 0.85);
            let height = ctx.u(0.88, 0.95);
            let t = ctx.make(
                "table",
                SizeHint {
                    depth_m: Some(depth2),
                    width_m: Some(w),
                    height_m: Some(height),
                    ..SizeHint::default()
                },
            );
            match ctx.place_wall(t, side, along, 0.0) {
                Some(i) => {
                    benches.push(i);
                    along += w + 0.02;
                }
                None => along += 0.3,
            }
        }
    }
    if benches.len() < 2 {
        return Err(LayoutError::no_room("lab benches"));
    }
    // A central island when the room is wide enough.
    let s = ctx.size();
    let along_x = s.x >= s.y;
    let depth3 = ctx.u(0.9, 1.2);
    let island = ctx.make(
        "counter",
        SizeHint {
            width_m: Some((if along_x { s.x } else { s.y }) * 0.4),
            depth_m: Some(depth3),
            ..SizeHint::default()
        },
    );
    let yaw = if along_x { FRAC_PI_2 } else { 0.0 };
    let island = ctx.place_floor(island, ctx.center(), yaw);
    for &b in &benches {
        if ctx.chance(0.6) {
            let height2 = ctx.u(0.6, 0.7);
            let t = ctx.make(
                "stool",
                SizeHint {
                    height_m: Some(height2),
                    ..SizeHint::default()
                },
            );
            let p = &ctx.placed[b];
            let at = p.bbox.center.truncate()
                + Vec2::from_angle(p.yaw) * (p.template.size.x * 0.5 + 0.3);
            let jitter = ctx.u(-PI, PI);
            let _ = ctx.place_floor(t, at, jitter);
        }
        if ctx.chance(0.35) {
            let m = ctx.make("monitor", SizeHint::default());
            let _ = ctx.place_on(b, 0, m, 6);
        }
        for _ in 0..ctx.n(0, 3) {
            let t = ctx.make("bottle", SizeHint::default());
            let _ = ctx.place_on(b, 0, t, 6);
        }
        if ctx.chance(0.25) {
            let t = ctx.make("box", SizeHint::small());
            let _ = ctx.place_on(b, 0, t, 6);
        }
    }
    if let Some(i) = island {
        for _ in 0..ctx.n(1, 4) {
            let t = ctx.make("bottle", SizeHint::default());
            let _ = ctx.place_on(i, 0, t, 6);
        }
    }
    for _ in 0..ctx.n(0, 2) {
        let class = if ctx.chance(0.5) { "cabinet" } else { "shelf" };
        let t = ctx.make(class, SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    if ctx.chance(0.4) {
        let t = ctx.make("sink", SizeHint::default());
        let _ = ctx.place_along_walls(t, &[], 0.0, 20);
    }
    let boxes2 = ctx.n(0, 2);
    ctx.floor_clutter(0, 1, boxes2);
    Ok(())
}
