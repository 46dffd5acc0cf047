//! Draws a world's floor plan as a PNG (`garvey sim map`): rooms tinted and labelled with
//! their true scene class, walls, doorways, furniture footprints coloured by class kind,
//! the targets marked and named, the start pose as an arrow, a scale bar and a legend.
//! The font (DejaVu Sans, `assets/fonts/`) is embedded so drawing needs nothing installed.
//!
//! [`draw_floor_plan`] draws the plan and hands back a [`MapCanvas`] so other reports
//! (the mission's `map.png`) can draw paths, beliefs and detections over the same plan.

use crate::world::SimWorld;
use garvey_core::ecs::RoomId;
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use glam::Vec2;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (license in `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT_NAME: &str = "dejavu-sans";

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

/// Draws `world` to a PNG at `path`.
pub fn draw_map(world: &SimWorld, taxonomy: &Taxonomy, path: &Path) -> Result<(), DrawError> {
    draw_floor_plan(world, taxonomy, path, &PlanStyle::default())?.present()
}

/// Draws the floor plan in `style` and returns the canvas, not yet written.
pub fn draw_floor_plan<'a>(
    world: &SimWorld,
    taxonomy: &Taxonomy,
    path: &'a Path,
    style: &PlanStyle,
) -> Result<MapCanvas<'a>, DrawError> {
    let err = |m: String| DrawError {
        path: path.display().to_string(),
        message: m,
    };
    static REGISTER: Once = Once::new();
    let mut font_ok = true;
    REGISTER.call_once(|| {
        font_ok = register_font(FONT_NAME, FontStyle::Normal, FONT).is_ok();
    });
    if !font_ok {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{BuildingSpec, generate};
    use garvey_core::mission::BuildingKind;

    #[test]
    fn draws_a_png_of_a_building() {
        let t = Taxonomy::embedded();
        let dir = tempfile::tempdir().unwrap();
        for (kind, name) in [
            (BuildingKind::Apartment, "apartment.png"),
            (BuildingKind::Office, "office.png"),
        ] {
            let w = generate(&BuildingSpec::new(kind, 1), &t).unwrap();
            let path = std::env::var_os("GARVEY_MAP_OUT")
                .map(|d| std::path::PathBuf::from(d).join(name))
                .unwrap_or_else(|| dir.path().join(name));
            draw_map(&w, &t, &path).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
            assert!(bytes.len() > 20_000, "{} bytes", bytes.len());
        }
        let err = draw_map(
            &generate(&BuildingSpec::new(BuildingKind::Apartment, 1), &t).unwrap(),
            &t,
            Path::new("/nonexistent/dir/map.png"),
        );
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("/nonexistent/dir/map.png")
        );
    }
}
