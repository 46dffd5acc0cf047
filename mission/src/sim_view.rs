//! What a simulated mission adds to its report: the ground truth the simulator knows (true
//! room classes, where the target really is) and `map.png`, the floor plan with the
//! robot's beliefs, path, view cones and detections drawn over it.

use crate::report::{GroundTruth, MissionReport};
use bevy_ecs::prelude::World;
use garvey_core::ecs::{RoomId, SearchGoal};
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::map_drawing::{DrawError, MapCanvas, PlanStyle, draw_floor_plan};
use garvey_sim::plugin::SimTruth;
use glam::Vec2;
use plotters::prelude::*;
use std::path::Path;

/// The simulator's truth for the report; empty when the world is not simulated.
pub fn ground_truth(world: &World) -> GroundTruth {
    let Some(truth) = world.get_resource::<SimTruth>() else {
        return GroundTruth::default();
    };
    let taxonomy = world.resource::<Taxonomy>();
    let target = world.get_resource::<SearchGoal>().map(|g| g.target);
    GroundTruth {
        room_classes: truth
            .world
            .rooms
            .iter()
            .map(|r| (r.id.0, taxonomy.scene_name(r.scene).to_string()))
            .collect(),
        target_position: target
            .and_then(|t| truth.world.objects.iter().find(|o| o.class == t))
            .map(|o| o.bbox.center.to_array()),
        target_reachable: None,
    }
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
    let Some(truth) = world.get_resource::<SimTruth>() else {
        return Ok(());
    };
    let sim = &truth.world;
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
    for r in &report.rooms {
        let believed = r.believed_class.as_deref();
        if let Some(class) = believed.and_then(|b| taxonomy.scene_id(b).ok()) {
            style
                .room_tints
                .insert(RoomId(r.id), scene_tint(class.0 as usize));
        }
        let truth = r.true_class.as_deref().unwrap_or("?");
        let label = match believed {
            Some(b) if Some(b) == r.true_class.as_deref() => {
                format!("{}: {b} ({:.2}) ✓", r.id, r.confidence)
            }
            Some(b) => format!("{}: {b} ({:.2}) / true {truth}", r.id, r.confidence),
            None => format!("{}: unseen / true {truth}", r.id),
        };
        style.room_labels.insert(RoomId(r.id), label);
    }
    let canvas: MapCanvas = draw_floor_plan(sim, taxonomy, path, &style)?;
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
