//! Floor plans: a spine room (the corridor, or the living room of a small apartment)
//! with the other rooms on both sides of it, each opening onto the spine by a doorway and
//! now and then onto its neighbour. Rooms have their own depths, so the outline is not a
//! plain rectangle. Walls are merged along shared lines and cut at the doorways, so two
//! rooms never get two walls between them.
//!
//! Coordinates are snapped to whole centimetres while walls are merged, which keeps the
//! merge exact and the plan identical for a seed on every machine.

use super::layouts::{Side, size_range, wall_material};
use crate::world::{Material, Wall};
use garvey_core::ecs::{Doorway, RoomId};
use garvey_core::frames::Pose2;
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Wall thickness, metres.
pub const WALL_THICKNESS_M: f32 = 0.1;
/// Clear width of every doorway, metres (wheelchair accessible).
pub const DOOR_WIDTH_M: f32 = 1.0;

/// A room of the plan: the rectangle between its wall centre lines.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRoom {
    /// Scene class name.
    pub scene: String,
    /// Min corner (wall centre lines).
    pub min: Vec2,
    /// Max corner.
    pub max: Vec2,
}

impl PlannedRoom {
    /// The clear floor inside the walls.
    pub fn interior(&self) -> (Vec2, Vec2) {
        let h = Vec2::splat(WALL_THICKNESS_M * 0.5);
        (self.min + h, self.max - h)
    }
}

/// A generated floor plan.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorPlan {
    /// Rooms; index 0 is the spine.
    pub rooms: Vec<PlannedRoom>,
    /// Wall pieces.
    pub walls: Vec<Wall>,
    /// Doorways.
    pub doorways: Vec<Doorway>,
    /// Where the robot starts: just inside the building at the spine's west end.
    pub start: Pose2,
}

fn snap(rng: &mut ChaCha8Rng, lo: f32, hi: f32) -> f32 {
    // Whole decimetres.
    let a = (lo * 10.0).round() as i32;
    let b = (hi * 10.0).round() as i32;
    rng.random_range(a..=b.max(a)) as f32 / 10.0
}

/// Lays out `scenes` (index 0 becomes the spine). Each room gets a size from its class's
/// range; the spine is at least as long as its own grammar needs. The rooms of
/// `together` (scene indices) go on one side of the spine, in order, so each is the
/// next one's neighbour.
pub fn plan(
    scenes: &[String],
    together: std::ops::Range<usize>,
    rng: &mut ChaCha8Rng,
) -> FloorPlan {
    let t = WALL_THICKNESS_M;
    let spine = &scenes[0];
    let (sw0, _sw1, sd0, sd1) = size_range(spine);
    let spine_depth = snap(rng, sd0, sd1) + t;
    // Room sizes (centre-line rectangles are the clear size plus one wall thickness).
    let mut south: Vec<(usize, f32, f32)> = Vec::new();
    let mut north: Vec<(usize, f32, f32)> = Vec::new();
    let (mut len_s, mut len_n) = (0.0f32, 0.0f32);
    for (i, scene) in scenes.iter().enumerate().skip(1) {
        let (w0, w1, d0, d1) = size_range(scene);
        let w = snap(rng, w0, w1) + t;
        let d = snap(rng, d0, d1) + t;
        let follows = together.contains(&i) && i != together.start;
        let south_side = if follows {
            south.last().is_some_and(|r| r.0 == i - 1)
        } else {
            len_s <= len_n
        };
        if south_side {
            south.push((i, w, d));
            len_s += w;
        } else {
            north.push((i, w, d));
            len_n += w;
        }
    }
    let len = len_s.max(len_n).max(sw0 + t);
    let mut rooms = vec![
        PlannedRoom {
            scene: String::new(),
            min: Vec2::ZERO,
            max: Vec2::ZERO,
        };
        scenes.len()
    ];
    rooms[0] = PlannedRoom {
        scene: spine.clone(),
        min: Vec2::ZERO,
        max: Vec2::new(len, spine_depth),
    };
    // The shorter side's last room stretches so both sides end flush with the spine.
    for (side, list, total) in [
        (Side::South, &mut south, len_s),
        (Side::North, &mut north, len_n),
    ] {
        if let Some(last) = list.last_mut() {
            last.1 += len - total;
        }
        let mut x = 0.0;
        for &(i, w, d) in list.iter() {
            let (y0, y1) = match side {
                Side::South => (-d, 0.0),
                _ => (spine_depth, spine_depth + d),
            };
            rooms[i] = PlannedRoom {
                scene: scenes[i].clone(),
                min: Vec2::new(x, y0),
                max: Vec2::new(x + w, y1),
            };
            x += w;
        }
    }
    // Doorways: every side room onto the spine; neighbours now and then onto each other.
    let mut doorways = Vec::new();
    let dw = DOOR_WIDTH_M;
    for (i, r) in rooms.iter().enumerate().skip(1) {
        let lo = r.min.x + 0.25 + dw * 0.5;
        let hi = r.max.x - 0.25 - dw * 0.5;
        let x = if hi > lo {
            lo + (hi - lo) * rng.random::<f32>()
        } else {
            (r.min.x + r.max.x) * 0.5
        };
        let x = (x * 100.0).round() / 100.0;
        let y = if r.max.y <= 0.0 { 0.0 } else { spine_depth };
        doorways.push(Doorway {
            a: RoomId(0),
            b: RoomId(i as u16),
            center: Vec2::new(x, y),
            width_m: dw,
        });
    }
    for list in [&south, &north] {
        for pair in list.windows(2) {
            let (a, b) = (&rooms[pair[0].0], &rooms[pair[1].0]);
            let y0 = a.min.y.max(b.min.y);
            let y1 = a.max.y.min(b.max.y);
            let private = |s: &str| matches!(s, "bathroom" | "bedroom" | "lecture_theatre");
            if y1 - y0 > dw + 1.0
                && !private(&a.scene)
                && !private(&b.scene)
                && rng.random_bool(0.3)
            {
                // Keep it away from the spine wall so its approach does not meet the other door's.
                let (lo, hi) = if a.max.y <= 0.0 {
                    (y0 + 0.3 + dw * 0.5, y1 - 1.4 - dw * 0.5)
                } else {
                    (y0 + 1.4 + dw * 0.5, y1 - 0.3 - dw * 0.5)
                };
                if hi > lo {
                    let y = ((lo + (hi - lo) * rng.random::<f32>()) * 100.0).round() / 100.0;
                    doorways.push(Doorway {
                        a: RoomId(pair[0].0 as u16),
                        b: RoomId(pair[1].0 as u16),
                        center: Vec2::new(a.max.x, y),
                        width_m: dw,
                    });
                }
            }
        }
    }
    let material = wall_material(rng);
    let walls = build_walls(&rooms, &doorways, material);
    let (smin, smax) = rooms[0].interior();
    let start = Pose2::new(smin.x + 0.8, (smin.y + smax.y) * 0.5, 0.0);
    FloorPlan {
        rooms,
        walls,
        doorways,
        start,
    }
}

/// Wall height of every generated building, metres.
pub const WALL_HEIGHT_M: f32 = 2.7;

/// Merges the rooms' edges into wall lines and cuts the doorways out of them.
fn build_walls(rooms: &[PlannedRoom], doorways: &[Doorway], material: Material) -> Vec<Wall> {
    let cm = |v: f32| (v * 100.0).round() as i64;
    // (horizontal?, line coordinate) -> intervals along the line, in cm.
    let mut lines: BTreeMap<(bool, i64), Vec<(i64, i64)>> = BTreeMap::new();
    for r in rooms {
        let (x0, y0, x1, y1) = (cm(r.min.x), cm(r.min.y), cm(r.max.x), cm(r.max.y));
        lines.entry((true, y0)).or_default().push((x0, x1));
        lines.entry((true, y1)).or_default().push((x0, x1));
        lines.entry((false, x0)).or_default().push((y0, y1));
        lines.entry((false, x1)).or_default().push((y0, y1));
    }
    let mut walls = Vec::new();
    for ((horizontal, at), mut spans) in lines {
        spans.sort();
        let mut merged: Vec<(i64, i64)> = Vec::new();
        for (a, b) in spans {
            match merged.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        // Cut doorway gaps lying on this line.
        for d in doorways {
            let (dl, dc) = if horizontal {
                (cm(d.center.y), cm(d.center.x))
            } else {
                (cm(d.center.x), cm(d.center.y))
            };
            if dl != at {
                continue;
            }
            let half = cm(d.width_m * 0.5);
            let (g0, g1) = (dc - half, dc + half);
            let mut out = Vec::new();
            for (a, b) in merged {
                if g1 <= a || g0 >= b {
                    out.push((a, b));
                } else {
                    if g0 > a {
                        out.push((a, g0));
                    }
                    if g1 < b {
                        out.push((g1, b));
                    }
                }
            }
            merged = out;
        }
        let h = cm(WALL_THICKNESS_M * 0.5);
        for (a, b) in merged {
            // Extend each piece by half a thickness at both ends so corners close, except
            // at doorway gaps, where the opening keeps its full width.
            let at_gap = |v: i64| {
                doorways.iter().any(|d| {
                    let (dl, dc) = if horizontal {
                        (cm(d.center.y), cm(d.center.x))
                    } else {
                        (cm(d.center.x), cm(d.center.y))
                    };
                    dl == at && (dc - v).abs() == cm(d.width_m * 0.5)
                })
            };
            let a2 = if at_gap(a) { a } else { a - h };
            let b2 = if at_gap(b) { b } else { b + h };
            if b2 - a2 < 1 {
                continue;
            }
            let f = |v: i64| v as f32 / 100.0;
            let (pa, pb) = if horizontal {
                (Vec2::new(f(a2), f(at)), Vec2::new(f(b2), f(at)))
            } else {
                (Vec2::new(f(at), f(a2)), Vec2::new(f(at), f(b2)))
            };
            walls.push(Wall {
                a: pa,
                b: pb,
                thickness_m: WALL_THICKNESS_M,
                height_m: WALL_HEIGHT_M,
                material,
            });
        }
    }
    walls
}

/// A shut door: a wooden panel, wall high, across the opening of a doorway of `room`.
pub fn door_panel(d: &Doorway, room: &PlannedRoom) -> Wall {
    let (lo, hi) = room.interior();
    let along = if door_side(lo, hi, d.center).horizontal() {
        Vec2::X
    } else {
        Vec2::Y
    };
    // A little longer than the gap so it closes flush with the wall ends.
    let half = along * (d.width_m * 0.5 + 0.02);
    Wall {
        a: d.center - half,
        b: d.center + half,
        thickness_m: WALL_THICKNESS_M * 0.6,
        height_m: WALL_HEIGHT_M,
        material: Material {
            albedo: [0.42, 0.28, 0.16],
            texture: crate::world::Texture::Stripes {
                period_m: 0.05,
                contrast: 0.12,
            },
        },
    }
}

/// Which wall of the room with clear floor `[min, max]` a doorway at `center` is in.
pub fn door_side(min: Vec2, max: Vec2, center: Vec2) -> Side {
    let d = [
        (Side::South, (center.y - min.y).abs()),
        (Side::North, (center.y - max.y).abs()),
        (Side::West, (center.x - min.x).abs()),
        (Side::East, (center.x - max.x).abs()),
    ];
    d.iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
        .unwrap_or(Side::South)
}
