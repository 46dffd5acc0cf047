//! The one map drawer: a building's floor plan from its ground truth ([`BuildingTruth`])
//! as a PNG, for `garvey sim map` ([`draw_map`]) and, with the mission drawn over it, for
//! a simulated mission's `map.png` ([`draw_mission_map`]); and the map the robot planned on
//! where that was not the truth, `robot_map.png` ([`draw_robot_map`]).
//!
//! The plan: rooms tinted and labelled with their true scene class, walls, doorways,
//! furniture footprints coloured by class kind, the targets marked and named, the start
//! pose as an arrow, a scale bar and a legend. [`draw_floor_plan`] draws it and hands
//! back a [`MapCanvas`] for further layers; the mission's map adds the rooms' beliefs,
//! the path driven, the view cones, the detections and where the target was found.

use crate::fonts::{FONT_NAME, register_font_once};
use crate::report::MissionReport;
use bevy_ecs::prelude::World;
use garvey_core::ecs::{BuildingTruth, CellState, FloorMap, RoomId, WorldTruth};
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use glam::Vec2;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Why a map could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing the map to {path}: {message}")]
pub struct DrawError {
    /// The output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn kind_colour(kind: ObjectKind) -> RGBColor {
    match kind {
        ObjectKind::Furniture => RGBColor(150, 105, 60),
        ObjectKind::Fixture => RGBColor(60, 120, 200),
        ObjectKind::Appliance => RGBColor(110, 110, 120),
        ObjectKind::Clutter => RGBColor(70, 160, 80),
        ObjectKind::Target => RGBColor(220, 30, 30),
    }
}

const ROOM_TINTS: &[RGBColor] = &[
    RGBColor(250, 244, 230),
    RGBColor(232, 242, 250),
    RGBColor(236, 248, 236),
    RGBColor(250, 236, 240),
    RGBColor(244, 240, 252),
    RGBColor(252, 250, 226),
];

/// What to show on a floor plan besides walls and furniture.
#[derive(Debug, Clone)]
pub struct PlanStyle {
    /// Title line; the default names the building, seed and counts.
    pub title: Option<String>,
    /// Per-room fill colour; rooms not listed get a neutral tint.
    pub room_tints: BTreeMap<RoomId, RGBColor>,
    /// Per-room label; rooms not listed are labelled with id and true class.
    pub room_labels: BTreeMap<RoomId, String>,
    /// Mark and name the targets' true positions.
    pub show_targets: bool,
}

impl Default for PlanStyle {
    fn default() -> Self {
        Self {
            title: None,
            room_tints: BTreeMap::new(),
            room_labels: BTreeMap::new(),
            show_targets: true,
        }
    }
}

/// A drawn floor plan, ready for more layers: map coordinates to pixels, and the area.
pub struct MapCanvas<'a> {
    /// The image being drawn.
    pub root: DrawingArea<BitMapBackend<'a>, Shift>,
    lo: Vec2,
    hi: Vec2,
    scale: f32,
    margin: f32,
    title_h: f32,
    path: String,
}

impl MapCanvas<'_> {
    /// Pixel of a map point (map y points up, image y down).
    pub fn px(&self, p: Vec2) -> (i32, i32) {
        let x = self.margin + (p.x - self.lo.x) * self.scale;
        let y = self.title_h + self.margin + (self.hi.y - p.y) * self.scale;
        (x.round() as i32, y.round() as i32)
    }

    /// Pixels per metre.
    pub fn pixels_per_m(&self) -> f32 {
        self.scale
    }

    /// The embedded font's name, for `(name, size).into_font()`.
    pub fn font_name(&self) -> &'static str {
        FONT_NAME
    }

    /// A drawing error for this canvas's file.
    pub fn error(&self, message: impl std::fmt::Display) -> DrawError {
        DrawError {
            path: self.path.clone(),
            message: message.to_string(),
        }
    }

    /// Writes the PNG.
    pub fn present(self) -> Result<(), DrawError> {
        self.root.present().map_err(|e| DrawError {
            path: self.path.clone(),
            message: e.to_string(),
        })
    }
}

/// Draws the building to a PNG at `path` (`garvey sim map`).
pub fn draw_map(world: &BuildingTruth, taxonomy: &Taxonomy, path: &Path) -> Result<(), DrawError> {
    draw_floor_plan(world, taxonomy, path, &PlanStyle::default())?.present()
}

/// Draws the floor plan in `style` and returns the canvas, not yet written.
pub fn draw_floor_plan<'a>(
    world: &BuildingTruth,
    taxonomy: &Taxonomy,
    path: &'a Path,
    style: &PlanStyle,
) -> Result<MapCanvas<'a>, DrawError> {
    let err = |m: String| DrawError {
        path: path.display().to_string(),
        message: m,
    };
    if !register_font_once() {
        return Err(err("the embedded font could not be loaded".into()));
    }
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for w in &world.walls {
        lo = lo.min(w.a.min(w.b));
        hi = hi.max(w.a.max(w.b));
    }
    for r in &world.rooms {
        lo = lo.min(r.min);
        hi = hi.max(r.max);
    }
    if !lo.is_finite() {
        return Err(err("the world has no rooms or walls".into()));
    }
    let extent = hi - lo;
    let scale = (1800.0 / extent.x)
        .min(1300.0 / extent.y)
        .clamp(20.0, 120.0);
    let margin = 40.0;
    let legend_h = 70.0;
    let title_h = 36.0;
    let width = (extent.x * scale + 2.0 * margin) as u32;
    let height = (extent.y * scale + 2.0 * margin + legend_h + title_h) as u32;
    // Map y points up; image y points down.
    let px = |p: Vec2| -> (i32, i32) {
        let x = margin + (p.x - lo.x) * scale;
        let y = title_h + margin + (hi.y - p.y) * scale;
        (x.round() as i32, y.round() as i32)
    };
    let root = BitMapBackend::new(path, (width.max(400), height.max(300))).into_drawing_area();
    let e = |x: &dyn std::fmt::Display| err(x.to_string());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let font = |size: f64| (FONT_NAME, size).into_font();
    let title = style.title.clone().unwrap_or_else(|| {
        format!(
            "{:?} seed {}: {} rooms, {} objects",
            world.kind,
            world.seed,
            world.rooms.len(),
            world.objects.len()
        )
    });
    root.draw(&Text::new(
        title,
        (margin as i32, 10),
        font(20.0).color(&BLACK),
    ))
    .map_err(|x| e(&x))?;
    for (i, r) in world.rooms.iter().enumerate() {
        let tint = style
            .room_tints
            .get(&r.id)
            .copied()
            .unwrap_or(ROOM_TINTS[i % ROOM_TINTS.len()]);
        root.draw(&Rectangle::new(
            [
                px(Vec2::new(r.min.x, r.max.y)),
                px(Vec2::new(r.max.x, r.min.y)),
            ],
            tint.filled(),
        ))
        .map_err(|x| e(&x))?;
    }
    // Floor objects first, then things on them, so small things stay visible.
    let mut order: Vec<usize> = (0..world.objects.len()).collect();
    order.sort_by_key(|&i| {
        (
            world.objects[i].on.is_some(),
            world.objects[i].bbox.center.z > 1.0,
        )
    });
    for i in order {
        let o = &world.objects[i];
        let kind = taxonomy.object(o.class).kind;
        if kind == ObjectKind::Target {
            continue;
        }
        let fp: Vec<(i32, i32)> = o.bbox.footprint().iter().map(|c| px(*c)).collect();
        let c = kind_colour(kind);
        let fill = if o.on.is_some() {
            c.mix(0.9)
        } else {
            c.mix(0.45)
        };
        root.draw(&Polygon::new(fp.clone(), fill.filled()))
            .map_err(|x| e(&x))?;
        let mut outline = fp.clone();
        outline.push(fp[0]);
        root.draw(&PathElement::new(outline, c.stroke_width(1)))
            .map_err(|x| e(&x))?;
        // The front edge, so a reader sees which way chairs and beds face.
        if o.on.is_none() && o.bbox.half_extents.x > 0.15 {
            let (ax, ay) = o.bbox.axes_2d();
            let ctr = o.bbox.center.truncate() + ax * o.bbox.half_extents.x;
            let a = px(ctr - ay * o.bbox.half_extents.y * 0.8);
            let b = px(ctr + ay * o.bbox.half_extents.y * 0.8);
            root.draw(&PathElement::new(
                vec![a, b],
                BLACK.mix(0.6).stroke_width(2),
            ))
            .map_err(|x| e(&x))?;
        }
        // Name the big pieces.
        let size = o.bbox.size();
        if o.on.is_none() && size.x.max(size.y) * scale > 70.0 && size.x.min(size.y) * scale > 18.0
        {
            let (x, y) = px(o.bbox.center.truncate());
            let name = taxonomy.object_name(o.class);
            let w = (name.len() as f64 * 6.0) as i32;
            root.draw(&Text::new(
                name.to_string(),
                (x - w / 2, y - 6),
                font(11.0).color(&BLACK.mix(0.8)),
            ))
            .map_err(|x| e(&x))?;
        }
    }
    for w in &world.walls {
        let fp: Vec<(i32, i32)> = w.as_box().footprint().iter().map(|c| px(*c)).collect();
        // Low walls are the tiers of a lecture theatre.
        let colour = if w.height_m < 1.0 {
            RGBColor(150, 150, 160).mix(0.5)
        } else {
            RGBColor(40, 40, 45).mix(1.0)
        };
        root.draw(&Polygon::new(fp, colour.filled()))
            .map_err(|x| e(&x))?;
    }
    for d in &world.doorways {
        let (x, y) = px(d.center);
        root.draw(&Circle::new(
            (x, y),
            (d.width_m * scale * 0.5) as i32,
            RGBColor(255, 150, 0).stroke_width(2),
        ))
        .map_err(|x| e(&x))?;
    }
    for r in &world.rooms {
        let c = (r.min + r.max) * 0.5;
        let (x, y) = px(Vec2::new(c.x, r.max.y));
        let label = style
            .room_labels
            .get(&r.id)
            .cloned()
            .unwrap_or_else(|| format!("{} {}", r.id.0, taxonomy.scene_name(r.scene)));
        let w = (label.len() as f64 * 8.5) as i32;
        root.draw(&Rectangle::new(
            [(x - w / 2 - 4, y + 4), (x + w / 2 + 4, y + 26)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(|x| e(&x))?;
        root.draw(&Text::new(
            label,
            (x - w / 2, y + 6),
            font(16.0).color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
    }
    for o in world.objects.iter().filter(|_| style.show_targets) {
        if taxonomy.object(o.class).kind != ObjectKind::Target {
            continue;
        }
        let (x, y) = px(o.bbox.center.truncate());
        let red = kind_colour(ObjectKind::Target);
        root.draw(&Circle::new((x, y), 7, red.filled()))
            .map_err(|x| e(&x))?;
        root.draw(&Circle::new((x, y), 9, WHITE.stroke_width(2)))
            .map_err(|x| e(&x))?;
        root.draw(&Text::new(
            taxonomy.object_name(o.class).to_string(),
            (x + 11, y - 8),
            font(14.0).color(&red),
        ))
        .map_err(|x| e(&x))?;
    }
    // The start pose.
    let s = world.start;
    let a = px(Vec2::new(s.x, s.y));
    let tip = px(Vec2::new(s.x, s.y) + Vec2::from_angle(s.yaw) * 0.7);
    root.draw(&Circle::new(a, 8, RGBColor(0, 90, 200).filled()))
        .map_err(|x| e(&x))?;
    root.draw(&PathElement::new(
        vec![a, tip],
        RGBColor(0, 90, 200).stroke_width(4),
    ))
    .map_err(|x| e(&x))?;
    root.draw(&Text::new(
        "start".to_string(),
        (a.0 - 16, a.1 + 10),
        font(13.0).color(&RGBColor(0, 90, 200)),
    ))
    .map_err(|x| e(&x))?;
    // Legend and scale bar.
    let ly = (height - legend_h as u32 + 10) as i32;
    let mut lx = margin as i32;
    for (name, kind) in [
        ("furniture", ObjectKind::Furniture),
        ("fixture", ObjectKind::Fixture),
        ("appliance", ObjectKind::Appliance),
        ("clutter", ObjectKind::Clutter),
        ("target", ObjectKind::Target),
    ] {
        root.draw(&Rectangle::new(
            [(lx, ly), (lx + 18, ly + 18)],
            kind_colour(kind).mix(0.7).filled(),
        ))
        .map_err(|x| e(&x))?;
        root.draw(&Text::new(
            name.to_string(),
            (lx + 24, ly + 1),
            font(15.0).color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
        lx += 130;
    }
    root.draw(&Circle::new(
        (lx + 9, ly + 9),
        9,
        RGBColor(255, 150, 0).stroke_width(2),
    ))
    .map_err(|x| e(&x))?;
    root.draw(&Text::new(
        "doorway".to_string(),
        (lx + 24, ly + 1),
        font(15.0).color(&BLACK),
    ))
    .map_err(|x| e(&x))?;
    lx += 130;
    let bar = (scale * 1.0) as i32;
    root.draw(&PathElement::new(
        vec![(lx, ly + 9), (lx + bar, ly + 9)],
        BLACK.stroke_width(3),
    ))
    .map_err(|x| e(&x))?;
    root.draw(&Text::new(
        "1 m".to_string(),
        (lx + bar + 6, ly + 1),
        font(15.0).color(&BLACK),
    ))
    .map_err(|x| e(&x))?;
    root.draw(&Text::new(
        "black bar on a piece = its front; grey bands = raised tiers".to_string(),
        (margin as i32, ly + 30),
        font(13.0).color(&BLACK.mix(0.7)),
    ))
    .map_err(|x| e(&x))?;
    Ok(MapCanvas {
        root,
        lo,
        hi,
        scale,
        margin,
        title_h,
        path: path.display().to_string(),
    })
}

/// Colour of a scene class: a fixed hue per class so maps of different runs agree.
fn scene_tint(class_index: usize) -> RGBColor {
    let hue = (class_index as f64 * 0.618_033_988_75).fract();
    let (r, g, b) = hsl_to_rgb(hue, 0.55, 0.88);
    RGBColor(r, g, b)
}

fn hsl_to_rgb(h: f64, s: f64, l: f64) -> (u8, u8, u8) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let x = c * (1.0 - ((h * 6.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h * 6.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    (
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    )
}

/// The plan's room of each room of the robot's floor map (the same id on the plan itself;
/// the plan's room holding most of it on a map garvey segmented); every plan room its own
/// where the world has no floor map.
fn plan_rooms_of_map_rooms(world: &World, building: &BuildingTruth) -> BTreeMap<u16, RoomId> {
    match world.get_resource::<FloorMap>() {
        Some(map) if !map.rooms.floor_only => {
            map.rooms.rooms.iter().map(|r| (r.id.0, r.id)).collect()
        }
        Some(map) => map
            .rooms
            .rooms
            .iter()
            .filter_map(|r| Some((r.id.0, building.room_matching(r)?.id)))
            .collect(),
        None => building.rooms.iter().map(|r| (r.id.0, r.id)).collect(),
    }
}

/// Draws `map.png`: rooms coloured by believed class and labelled "believed / true",
/// walls and furniture, the path driven, the pan-tilt view cones at decision points,
/// detected objects as boxes, the target's true position and where it was found.
/// Without a simulated world there is nothing to draw the plan from, and nothing is written.
pub fn draw_mission_map(
    world: &World,
    report: &MissionReport,
    taxonomy: &Taxonomy,
    path: &Path,
) -> Result<(), DrawError> {
    let Some(truth) = world.get_resource::<WorldTruth>() else {
        return Ok(());
    };
    let building = &truth.building;
    let mut style = PlanStyle {
        show_targets: false,
        ..PlanStyle::default()
    };
    style.title = Some(format!(
        "{} seed {}: {} — {:.0} s, {:.1} m driven",
        report.scenario,
        report.seed,
        if report.found {
            format!("{} found", report.target)
        } else {
            format!("{} not found", report.target)
        },
        report.time_s,
        report.path_m
    ));
    let plan_room = plan_rooms_of_map_rooms(world, building);
    for r in &report.rooms {
        // The plan is drawn: a room garvey segmented is shown on the plan's room that
        // holds most of it.
        let Some(&plan_id) = plan_room.get(&r.id) else {
            continue;
        };
        let believed = r.believed_class.as_deref();
        if let Some(class) = believed.and_then(|b| taxonomy.scene_id(b).ok()) {
            style
                .room_tints
                .entry(plan_id)
                .or_insert(scene_tint(class.0 as usize));
        }
        let truth = r.true_class.as_deref().unwrap_or("?");
        let label = match believed {
            Some(b) if Some(b) == r.true_class.as_deref() => {
                format!("{}: {b} ({:.2}) ✓", r.id, r.confidence)
            }
            Some(b) => format!("{}: {b} ({:.2}) / true {truth}", r.id, r.confidence),
            None => format!("{}: unseen / true {truth}", r.id),
        };
        style
            .room_labels
            .entry(plan_id)
            .and_modify(|l| *l = format!("{l}; {label}"))
            .or_insert(label);
    }
    let canvas: MapCanvas = draw_floor_plan(building, taxonomy, path, &style)?;
    let font = |size: f64| (canvas.font_name(), size).into_font();
    // Detected objects: their boxes, outlined.
    for o in &report.objects {
        let b = garvey_core::geometry::OrientedBox::new(o.center.into(), o.size.into(), o.yaw);
        let mut fp: Vec<(i32, i32)> = b.footprint().iter().map(|c| canvas.px(*c)).collect();
        fp.push(fp[0]);
        canvas
            .root
            .draw(&PathElement::new(fp, RGBColor(200, 0, 160).stroke_width(2)))
            .map_err(|e| canvas.error(e))?;
    }
    // View cones at decision points: the camera's horizontal field of view, 2.5 m long.
    let half_fov = 55f32.to_radians();
    for d in &report.trace.decisions {
        let o = Vec2::new(d.pose.x, d.pose.y);
        let heading = d.pose.yaw + d.pan_rad;
        let a = o + Vec2::from_angle(heading - half_fov) * 2.5;
        let b = o + Vec2::from_angle(heading + half_fov) * 2.5;
        let cone = vec![canvas.px(o), canvas.px(a), canvas.px(b)];
        canvas
            .root
            .draw(&Polygon::new(
                cone,
                RGBColor(255, 200, 0).mix(0.25).filled(),
            ))
            .map_err(|e| canvas.error(e))?;
    }
    // The path driven.
    let points: Vec<(i32, i32)> = report
        .trace
        .samples
        .iter()
        .map(|s| canvas.px(Vec2::new(s.pose.x, s.pose.y)))
        .collect();
    if points.len() > 1 {
        canvas
            .root
            .draw(&PathElement::new(
                points,
                RGBColor(0, 90, 200).stroke_width(3),
            ))
            .map_err(|e| canvas.error(e))?;
    }
    // The target's true position, and where it was found.
    if let Some(p) = report.target_position {
        let (x, y) = canvas.px(Vec2::new(p[0], p[1]));
        canvas
            .root
            .draw(&Circle::new((x, y), 8, RGBColor(220, 30, 30).filled()))
            .map_err(|e| canvas.error(e))?;
        canvas
            .root
            .draw(&Text::new(
                format!("{} (true)", report.target),
                (x + 11, y - 8),
                font(15.0).color(&RGBColor(220, 30, 30)),
            ))
            .map_err(|e| canvas.error(e))?;
    }
    if let Some(f) = report.found_at {
        let (x, y) = canvas.px(Vec2::new(f.position[0], f.position[1]));
        canvas
            .root
            .draw(&Cross::new(
                (x, y),
                10,
                ShapeStyle::from(&BLACK).stroke_width(3),
            ))
            .map_err(|e| canvas.error(e))?;
        canvas
            .root
            .draw(&Text::new(
                format!("found at {:.0} s", f.time_s),
                (x + 11, y + 6),
                font(15.0).color(&BLACK),
            ))
            .map_err(|e| canvas.error(e))?;
    }
    canvas.present()
}

/// Draws the floor map the robot planned on at the end of the mission (`robot_map.png`):
/// its free floor tinted by the room garvey put it in, occupied cells black, unknown
/// grey, the doorways, the path driven and where the target was found. Nothing is
/// written, and `Ok(false)` returned, when that map is the simulator's truth (`map.png`
/// shows it) or there is none.
pub fn draw_robot_map(
    world: &World,
    report: &MissionReport,
    path: &Path,
) -> Result<bool, DrawError> {
    let err = |m: String| DrawError {
        path: path.display().to_string(),
        message: m,
    };
    let Some(map) = world.get_resource::<FloorMap>() else {
        return Ok(false);
    };
    if report.map.as_ref().is_none_or(|m| m.simulator_truth) {
        return Ok(false);
    }
    if !register_font_once() {
        return Err(err("the embedded font could not be loaded".into()));
    }
    let g = &map.grid;
    // The known cells and 0.5 m round them (a map grown from depth is mostly unknown).
    let known = (0..g.height)
        .flat_map(|y| (0..g.width).map(move |x| (x, y)))
        .filter(|&(x, y)| g.get(x, y) != CellState::Unknown);
    let (mut lo, mut hi) = ((g.width, g.height), (0, 0));
    for (x, y) in known {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    if lo.0 > hi.0 {
        (lo, hi) = (
            (0, 0),
            (g.width.saturating_sub(1), g.height.saturating_sub(1)),
        );
    }
    let pad = (0.5 / g.resolution_m).ceil() as usize;
    let (x0, y0) = (lo.0.saturating_sub(pad), lo.1.saturating_sub(pad));
    let (x1, y1) = (
        (hi.0 + pad).min(g.width.saturating_sub(1)),
        (hi.1 + pad).min(g.height.saturating_sub(1)),
    );
    let (cols, rows) = (x1 + 1 - x0, y1 + 1 - y0);
    // Whole pixels per cell, the picture at most about 1200 pixels across.
    let k = (1200 / cols.max(rows).max(1)).clamp(1, 8) as i32;
    let (margin, title_h) = (20, 36);
    let (w, h) = (cols as i32 * k, rows as i32 * k);
    let corner = g.origin + Vec2::new(x0 as f32, y0 as f32) * g.resolution_m;
    let root = BitMapBackend::new(
        path,
        ((w + 2 * margin) as u32, (h + 2 * margin + title_h) as u32),
    )
    .into_drawing_area();
    let e = |x: &dyn std::fmt::Display| err(x.to_string());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let px = |p: Vec2| -> (i32, i32) {
        let c = (p - corner) / g.resolution_m;
        (
            margin + (c.x * k as f32).round() as i32,
            title_h + margin + h - (c.y * k as f32).round() as i32,
        )
    };
    for y in y0..=y1 {
        for x in x0..=x1 {
            let colour = match g.get(x, y) {
                CellState::Occupied => RGBColor(25, 25, 25),
                CellState::Unknown => RGBColor(170, 170, 170),
                CellState::Free => match map.rooms.room_at(g.center_of(x, y)) {
                    Some(r) => ROOM_TINTS[r.0 as usize % ROOM_TINTS.len()],
                    None => WHITE,
                },
            };
            let (px0, py0) = (
                margin + (x - x0) as i32 * k,
                title_h + margin + h - ((y - y0) as i32 + 1) * k,
            );
            root.draw(&Rectangle::new(
                [(px0, py0), (px0 + k, py0 + k)],
                colour.filled(),
            ))
            .map_err(|x| e(&x))?;
        }
    }
    let font = |size: f64| (FONT_NAME, size).into_font();
    for d in &map.rooms.doorways {
        root.draw(&Circle::new(
            px(d.center),
            3 * k,
            RGBColor(240, 140, 0).stroke_width(2),
        ))
        .map_err(|x| e(&x))?;
    }
    for r in &map.rooms.rooms {
        let (x, y) = px(r.centroid());
        root.draw(&Text::new(
            format!("{}", r.id.0),
            (x, y),
            font(14.0).color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
    }
    let points: Vec<(i32, i32)> = report
        .trace
        .samples
        .iter()
        .map(|s| px(Vec2::new(s.pose.x, s.pose.y)))
        .collect();
    if points.len() > 1 {
        root.draw(&PathElement::new(
            points,
            RGBColor(0, 90, 200).stroke_width(2),
        ))
        .map_err(|x| e(&x))?;
    }
    if let Some(f) = report.found_at {
        let at = px(Vec2::new(f.position[0], f.position[1]));
        root.draw(&Cross::new(at, 8, ShapeStyle::from(&RED).stroke_width(3)))
            .map_err(|x| e(&x))?;
    }
    let origin = report.map.as_ref().map_or("", |m| m.description.as_str());
    root.draw(&Text::new(
        format!(
            "{} seed {}: the robot's map at the end ({origin}), {} rooms",
            report.scenario,
            report.seed,
            map.rooms.rooms.len()
        ),
        (margin, 10),
        font(18.0).color(&BLACK),
    ))
    .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{Doorway, ObjectTruth, RoomPlan, TruthObjectId, WallTruth};
    use garvey_core::frames::Pose2;
    use garvey_core::geometry::OrientedBox;
    use garvey_core::mission::BuildingKind;
    use glam::Vec3;

    /// Two rooms with a doorway, a table with the keys on it.
    fn building(t: &Taxonomy) -> BuildingTruth {
        let room = |id: u16, scene: &str, x: f32| RoomPlan {
            id: RoomId(id),
            scene: t.scene_id(scene).unwrap(),
            min: Vec2::new(x, 0.0),
            max: Vec2::new(x + 4.0, 3.0),
        };
        let wall = |a: Vec2, b: Vec2| WallTruth {
            a,
            b,
            thickness_m: 0.1,
            height_m: 2.7,
        };
        let object =
            |id: u32, class: &str, center: Vec3, size: Vec3, on: Option<u32>| ObjectTruth {
                id: TruthObjectId(id),
                class: t.object_id(class).unwrap(),
                room: RoomId(0),
                bbox: OrientedBox::new(center, size, 0.0),
                on: on.map(TruthObjectId),
            };
        BuildingTruth {
            seed: 1,
            kind: BuildingKind::Apartment,
            rooms: vec![room(0, "corridor", 0.0), room(1, "kitchen", 4.1)],
            walls: vec![
                wall(Vec2::new(0.0, 0.0), Vec2::new(8.1, 0.0)),
                wall(Vec2::new(0.0, 3.0), Vec2::new(8.1, 3.0)),
                wall(Vec2::new(4.05, 0.0), Vec2::new(4.05, 1.0)),
                wall(Vec2::new(4.05, 2.0), Vec2::new(4.05, 3.0)),
            ],
            doorways: vec![Doorway {
                a: RoomId(0),
                b: RoomId(1),
                center: Vec2::new(4.05, 1.5),
                width_m: 1.0,
            }],
            objects: vec![
                object(
                    0,
                    "table",
                    Vec3::new(2.0, 1.5, 0.37),
                    Vec3::new(1.2, 0.8, 0.74),
                    None,
                ),
                object(
                    1,
                    "keys",
                    Vec3::new(2.0, 1.5, 0.76),
                    Vec3::new(0.08, 0.05, 0.02),
                    Some(0),
                ),
            ],
            start: Pose2::new(0.8, 1.5, 0.0),
        }
    }

    #[test]
    fn segmented_rooms_are_drawn_on_the_plan_room_that_holds_them() {
        use garvey_core::ecs::{RoomGraph, RoomRegion};
        let t = Taxonomy::embedded();
        let plan = building(&t);
        let rect = |id: u16, x: f32| RoomRegion {
            id: RoomId(id),
            polygon: vec![
                Vec2::new(x + 0.2, 0.2),
                Vec2::new(x + 3.8, 0.2),
                Vec2::new(x + 3.8, 2.8),
                Vec2::new(x + 0.2, 2.8),
            ],
        };
        // garvey's room 0 is the kitchen (the plan's 1), its room 1 the corridor.
        let mut map = FloorMap::open(3.0);
        map.rooms = RoomGraph {
            rooms: vec![rect(0, 4.1), rect(1, 0.0)],
            doorways: vec![],
            floor_only: true,
        };
        let mut world = World::new();
        world.insert_resource(map.clone());
        let found = plan_rooms_of_map_rooms(&world, &plan);
        assert_eq!(found, BTreeMap::from([(0, RoomId(1)), (1, RoomId(0))]));
        // Rooms that are the plan's own keep their ids.
        map.rooms.floor_only = false;
        world.insert_resource(map);
        let same = plan_rooms_of_map_rooms(&world, &plan);
        assert_eq!(same, BTreeMap::from([(0, RoomId(0)), (1, RoomId(1))]));
    }

    #[test]
    fn the_robots_own_map_is_drawn_and_the_truth_is_not() {
        use garvey_core::ecs::{FloorMap, MapOrigin};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("robot_map.png");
        let mut world = World::new();
        world.insert_resource(FloorMap::open(3.0));
        let mut report = crate::plots::tests::synthetic_report();
        report.map = Some(MapOrigin {
            description: "a map built from depth by garvey".into(),
            simulator_truth: false,
            grows: true,
        });
        assert!(draw_robot_map(&world, &report, &path).unwrap());
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_file(&path).unwrap();
        report.map.as_mut().unwrap().simulator_truth = true;
        assert!(!draw_robot_map(&world, &report, &path).unwrap());
        assert!(!path.exists());
    }

    #[test]
    fn draws_a_png_of_a_building_and_names_the_file_it_could_not_write() {
        let t = Taxonomy::embedded();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plan.png");
        draw_map(&building(&t), &t, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let err = draw_map(&building(&t), &t, Path::new("/nonexistent/dir/map.png"));
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("/nonexistent/dir/map.png")
        );
    }
}
