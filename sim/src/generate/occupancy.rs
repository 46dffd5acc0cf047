//! The robot's-eye floor map of a world (occupancy grid of walls and furniture, room
//! regions and doorways, no room classes) and the reachability of its floor for a
//! wheelchair, plus the sanity checks every world description passes.

use crate::world::SimWorld;
use garvey_core::ecs::{CellState, FloorMap, OccupancyGrid, RoomGraph, RoomRegion};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::Taxonomy;
use glam::{Vec2, Vec3};

/// Objects whose bottom is above this are out of the chair's reach (pictures, mirrors and
/// boards hung high) and do not block the floor; a towel hung at 0.8 m is in the map, or
/// the map would lead the chair into it.
const FLOOR_OBJECT_MAX_BOTTOM_M: f32 = super::CHAIR_HEIGHT_M + super::CHAIR_HEIGHT_MARGIN_M;

impl SimWorld {
    /// The map a robot would have after SLAM: walls and furniture footprints occupied,
    /// room floors and doorway openings free, everything outside unknown; room regions
    /// and doorways, without room classes.
    pub fn floor_map(&self, resolution_m: f32) -> FloorMap {
        let res = if resolution_m.is_finite() && resolution_m > 0.0 {
            resolution_m
        } else {
            0.1
        };
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for r in &self.rooms {
            lo = lo.min(r.min);
            hi = hi.max(r.max);
        }
        for w in &self.walls {
            lo = lo.min(w.a.min(w.b));
            hi = hi.max(w.a.max(w.b));
        }
        if !lo.is_finite() {
            lo = Vec2::ZERO;
            hi = Vec2::ONE;
        }
        let origin = lo - Vec2::splat(0.5);
        let size = hi - lo + Vec2::splat(1.0);
        let (w, h) = (
            (size.x / res).ceil() as usize,
            (size.y / res).ceil() as usize,
        );
        let mut grid = OccupancyGrid::filled(origin, res, w, h, CellState::Unknown);
        let fill_rect = |grid: &mut OccupancyGrid, a: Vec2, b: Vec2, state: CellState| {
            let (x0, y0) = cell_floor(grid, a);
            let (x1, y1) = cell_ceil(grid, b);
            for y in y0..y1 {
                for x in x0..x1 {
                    let c = grid.center_of(x, y);
                    if c.cmpge(a).all() && c.cmple(b).all() {
                        grid.set(x, y, state);
                    }
                }
            }
        };
        for r in &self.rooms {
            fill_rect(&mut grid, r.min, r.max, CellState::Free);
        }
        for d in &self.doorways {
            let half = Vec2::splat(d.width_m * 0.5);
            fill_rect(&mut grid, d.center - half, d.center + half, CellState::Free);
        }
        let mut blockers: Vec<OrientedBox> = self.walls.iter().map(|w| w.as_box()).collect();
        blockers.extend(
            self.objects
                .iter()
                .filter(|o| {
                    o.on.is_none()
                        && o.bbox.center.z - o.bbox.half_extents.z < FLOOR_OBJECT_MAX_BOTTOM_M
                })
                .map(|o| o.bbox),
        );
        for b in &blockers {
            paint_box(&mut grid, b, CellState::Occupied);
        }
        let rooms = RoomGraph {
            rooms: self
                .rooms
                .iter()
                .map(|r| RoomRegion {
                    id: r.id,
                    polygon: r.polygon(),
                })
                .collect(),
            doorways: self.doorways.clone(),
            // The plan's rooms run wall to wall, furniture and all.
            floor_only: false,
        };
        FloorMap { grid, rooms }
    }

    /// Checks what a world description must satisfy: finite poses and sizes, class ids
    /// inside the taxonomy, objects in existing rooms, `on` pointing at an object.
    pub fn validate(&self, taxonomy: &Taxonomy) -> Result<(), String> {
        if !self.start.is_finite() {
            return Err(format!(
                "the start pose ({}, {}, {})",
                self.start.x, self.start.y, self.start.yaw
            ));
        }
        if !(self.ceiling_m.is_finite() && self.ceiling_m > 0.0) {
            return Err(format!("ceiling height {}", self.ceiling_m));
        }
        for r in &self.rooms {
            if !(r.min.is_finite() && r.max.is_finite()) || r.max.cmple(r.min).any() {
                return Err(format!(
                    "room {} rectangle {:?}..{:?}",
                    r.id.0, r.min, r.max
                ));
            }
            if r.scene.0 as usize >= taxonomy.num_scenes() {
                return Err(format!("room {} scene class id {}", r.id.0, r.scene.0));
            }
        }
        for w in &self.walls {
            if !(w.a.is_finite()
                && w.b.is_finite()
                && w.thickness_m.is_finite()
                && w.height_m.is_finite())
            {
                return Err(format!("wall {:?}–{:?}", w.a, w.b));
            }
        }
        for o in &self.objects {
            // The class first: the messages below name it.
            if o.class.0 as usize >= taxonomy.num_objects() {
                return Err(format!("object {} class id {}", o.id.0, o.class.0));
            }
            let b = &o.bbox;
            if !(b.center.is_finite() && b.half_extents.is_finite() && b.yaw.is_finite()) {
                return Err(format!(
                    "object {} ({}) box",
                    o.id.0,
                    taxonomy.object_name(o.class)
                ));
            }
            if o.class.0 as usize >= taxonomy.num_objects() {
                return Err(format!("object {} class id {}", o.id.0, o.class.0));
            }
            if o.room.0 as usize >= self.rooms.len() {
                return Err(format!("object {} room {}", o.id.0, o.room.0));
            }
            if o.on.is_some_and(|s| s.0 as usize >= self.objects.len()) {
                return Err(format!("object {} lies on a missing object", o.id.0));
            }
            for p in &o.parts {
                if !(p.pose.translation.is_finite() && p.pose.rotation.is_finite()) {
                    return Err(format!("object {} part pose", o.id.0));
                }
            }
        }
        Ok(())
    }

    /// Which cells of `map` a wheelchair's centre can reach from the start pose, keeping
    /// `clearance_m` from anything occupied or unknown (row-major, like the grid).
    pub fn reachable_cells(&self, map: &FloorMap, clearance_m: f32) -> Vec<bool> {
        let g = &map.grid;
        let blocked = inflate(g, clearance_m);
        let mut seen = vec![false; g.width * g.height];
        let Some((sx, sy)) = g.cell_of(Vec2::new(self.start.x, self.start.y)) else {
            return seen;
        };
        let mut stack = vec![(sx, sy)];
        if blocked[sy * g.width + sx] {
            return seen;
        }
        seen[sy * g.width + sx] = true;
        while let Some((x, y)) = stack.pop() {
            let mut visit = |nx: usize, ny: usize| {
                let i = ny * g.width + nx;
                if !blocked[i] && !seen[i] {
                    seen[i] = true;
                    stack.push((nx, ny));
                }
            };
            if x > 0 {
                visit(x - 1, y);
            }
            if x + 1 < g.width {
                visit(x + 1, y);
            }
            if y > 0 {
                visit(x, y - 1);
            }
            if y + 1 < g.height {
                visit(x, y + 1);
            }
        }
        seen
    }
}

fn cell_floor(g: &OccupancyGrid, p: Vec2) -> (usize, usize) {
    let c = ((p - g.origin) / g.resolution_m).floor().max(Vec2::ZERO);
    ((c.x as usize).min(g.width), (c.y as usize).min(g.height))
}

fn cell_ceil(g: &OccupancyGrid, p: Vec2) -> (usize, usize) {
    let c = ((p - g.origin) / g.resolution_m).ceil().max(Vec2::ZERO);
    ((c.x as usize).min(g.width), (c.y as usize).min(g.height))
}

/// Marks every cell whose centre lies in the box's footprint (and cells it touches when it
/// is thinner than a cell).
fn paint_box(g: &mut OccupancyGrid, b: &OrientedBox, state: CellState) {
    let half_cell = g.resolution_m * 0.5;
    let grown = OrientedBox {
        half_extents: b.half_extents.max(Vec3::new(half_cell, half_cell, 0.0)),
        ..*b
    };
    let aabb = grown.aabb();
    let (x0, y0) = cell_floor(g, aabb.min.truncate());
    let (x1, y1) = cell_ceil(g, aabb.max.truncate());
    for y in y0..y1 {
        for x in x0..x1 {
            let c = g.center_of(x, y);
            if grown.contains(c.extend(grown.center.z)) {
                g.set(x, y, state);
            }
        }
    }
}

/// Cells within `clearance_m` of an occupied or unknown cell (or the grid's edge).
pub(crate) fn inflate(g: &OccupancyGrid, clearance_m: f32) -> Vec<bool> {
    let (w, h) = (g.width, g.height);
    let mut blocked = vec![false; w * h];
    let r = (clearance_m / g.resolution_m).ceil() as i64;
    let r2 = (clearance_m / g.resolution_m).powi(2);
    let mut offsets = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            if ((dx * dx + dy * dy) as f32) <= r2 {
                offsets.push((dx, dy));
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            if g.get(x, y) == CellState::Free {
                continue;
            }
            // Only the border of an obstacle matters for inflation.
            let border = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|(dx, dy)| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    nx >= 0
                        && ny >= 0
                        && (nx as usize) < w
                        && (ny as usize) < h
                        && g.get(nx as usize, ny as usize) == CellState::Free
                });
            blocked[y * w + x] = true;
            if !border {
                continue;
            }
            for (dx, dy) in &offsets {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                    blocked[ny as usize * w + nx as usize] = true;
                }
            }
        }
    }
    blocked
}
