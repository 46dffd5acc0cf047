//! Frontiers of a map being built (Yamauchi's frontier exploration): free cells next to
//! unknown ones, grouped into connected stretches, each with a drivable pose near it to
//! look from. Where the map grows as the chair drives, the search runner explores the
//! nearest frontier when no room or surface is left to search, and drives towards the
//! frontier nearest a target it saw but has no route to yet.
//!
//! The same frontiers over what the camera has had in view ([`unseen_floor`]) are where
//! the geometry-only `frontier` planner drives to, on any map.

use garvey_core::coverage::CoverageGrid;
use garvey_core::ecs::{CellState, OccupancyGrid};
use garvey_nav::nav_grid::{Cell, DistanceField, NavGrid};
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// How frontiers are picked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrontierConfig {
    /// A stretch shorter than this is noise (a gap between two depth rays), metres of
    /// frontier cells.
    pub min_length_m: f32,
    /// Longer stretches are explored in pieces of at most this, metres: the edge of a
    /// cone of floor seen through a doorway runs from the doorway deep into the room, and
    /// its middle, seen from the doorway's side, looked at the same cone again.
    pub max_length_m: f32,
    /// The pose to look from is a reachable drivable cell within this much beyond
    /// `turn_clearance_m` of the frontier: the nearest with room to turn in place, else
    /// (2 m counted against it) the nearest, metres. From 2.7 m the camera still sees
    /// through a doorway, where a pose squeezed into it had no route.
    pub reach_m: f32,
    /// A frontier within this of one explored before is not explored again (the camera
    /// could not see past it from there: under furniture, beyond its range), metres.
    pub explored_radius_m: f32,
}

impl Default for FrontierConfig {
    fn default() -> Self {
        Self {
            min_length_m: 0.5,
            max_length_m: 2.0,
            reach_m: 2.0,
            explored_radius_m: 1.0,
        }
    }
}

/// One stretch of frontier and where to look at it from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frontier {
    /// Its cell nearest its centroid, map metres.
    pub center: Vec2,
    /// Its length, metres (cells times the resolution).
    pub length_m: f32,
    /// The drivable, reachable pose to look from: position, and the heading facing
    /// `center`.
    pub goal: Vec2,
    /// Heading from `goal` to `center`, radians.
    pub yaw: f32,
    /// Travel to `goal`, metres (the distance field's).
    pub travel_m: f32,
}

/// Free cells with an unknown 4-neighbour.
fn is_frontier(grid: &OccupancyGrid, x: usize, y: usize) -> bool {
    if grid.get(x, y) != CellState::Free {
        return false;
    }
    let unknown = |dx: i64, dy: i64| {
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        nx >= 0
            && ny >= 0
            && (nx as usize) < grid.width
            && (ny as usize) < grid.height
            && grid.get(nx as usize, ny as usize) == CellState::Unknown
    };
    unknown(1, 0) || unknown(-1, 0) || unknown(0, 1) || unknown(0, -1)
}

/// The 8-connected stretches of frontier cells.
pub fn stretches(grid: &OccupancyGrid) -> Vec<Vec<(usize, usize)>> {
    let (w, h) = (grid.width, grid.height);
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if seen[y * w + x] || !is_frontier(grid, x, y) {
                continue;
            }
            seen[y * w + x] = true;
            let mut cells = Vec::new();
            let mut queue = VecDeque::from([(x, y)]);
            while let Some((cx, cy)) = queue.pop_front() {
                cells.push((cx, cy));
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
                        if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                            continue;
                        }
                        let (nx, ny) = (nx as usize, ny as usize);
                        if !seen[ny * w + nx] && is_frontier(grid, nx, ny) {
                            seen[ny * w + nx] = true;
                            queue.push_back((nx, ny));
                        }
                    }
                }
            }
            out.push(cells);
        }
    }
    out
}

/// Whether no occupied cell of `grid` lies on the segment from `a` to `b`.
fn in_sight(grid: &OccupancyGrid, a: Vec2, b: Vec2) -> bool {
    let steps = (a.distance(b) / (0.5 * grid.resolution_m)).ceil().max(1.0) as usize;
    (0..=steps).all(|i| {
        let q = a.lerp(b, i as f32 / steps as f32);
        grid.cell_of(q)
            .is_none_or(|(x, y)| grid.get(x, y) != CellState::Occupied)
    })
}

/// The reachable drivable cell within `radius_m` of `p` that sees it, nearest it, a cell
/// without `turn_clearance_m` of room to turn in counting 2 m farther: a goal the route
/// planner's footprint can reach and turn at (goals squeezed beside a doorway had no
/// route).
fn look_from(
    grid: &OccupancyGrid,
    nav: &NavGrid,
    field: &DistanceField,
    p: Vec2,
    radius_m: f32,
    turn_clearance_m: f32,
) -> Option<Cell> {
    let c0 = nav.cell_of(p)?;
    let r = (radius_m / nav.resolution_m).ceil() as i64;
    let mut best: Option<(f32, Cell)> = None;
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (c0.0 as i64 + dx, c0.1 as i64 + dy);
            if x < 0 || y < 0 {
                continue;
            }
            let c = (x as usize, y as usize);
            let d = nav.center_of(c).distance(p);
            if d > radius_m || !nav.is_drivable(c) || field.to_cell(c).is_none() {
                continue;
            }
            let cramped = nav.obstacle_distance(c) < turn_clearance_m;
            let score = d + if cramped { 2.0 } else { 0.0 };
            if best.is_none_or(|(s, _)| score < s) && in_sight(grid, nav.center_of(c), p) {
                best = Some((score, c));
            }
        }
    }
    best.map(|(_, c)| c)
}

/// `stretch` (in breadth-first order) cut into pieces of at most `max_cells`, a short
/// last piece joined to the one before it.
fn pieces(
    stretch: Vec<(usize, usize)>,
    max_cells: usize,
    min_cells: usize,
) -> Vec<Vec<(usize, usize)>> {
    let mut out: Vec<Vec<(usize, usize)>> = stretch
        .chunks(max_cells.max(1))
        .map(<[_]>::to_vec)
        .collect();
    if out.len() > 1 && out.last().is_some_and(|p| p.len() < min_cells) {
        let last = out.pop().unwrap_or_default();
        if let Some(prev) = out.last_mut() {
            prev.extend(last);
        }
    }
    out
}

/// The frontiers of `grid` long enough to explore, each with a reachable pose to look
/// from (with `turn_clearance_m` of room to turn where there is any), not within
/// `explored_radius_m` of `explored`; nearest (by travel) first.
pub fn frontiers(
    grid: &OccupancyGrid,
    nav: &NavGrid,
    field: &DistanceField,
    explored: &[Vec2],
    cfg: &FrontierConfig,
    turn_clearance_m: f32,
) -> Vec<Frontier> {
    let mut out = Vec::new();
    let cells_of = |m: f32| (m / grid.resolution_m).round() as usize;
    let (max_cells, min_cells) = (cells_of(cfg.max_length_m), cells_of(cfg.min_length_m));
    for cells in stretches(grid)
        .into_iter()
        .filter(|s| s.len() >= min_cells)
        .flat_map(|s| pieces(s, max_cells, min_cells))
    {
        let length_m = cells.len() as f32 * grid.resolution_m;
        if length_m < cfg.min_length_m {
            continue;
        }
        let points: Vec<Vec2> = cells.iter().map(|&(x, y)| grid.center_of(x, y)).collect();
        let mean = points.iter().copied().sum::<Vec2>() / points.len() as f32;
        let center = points
            .iter()
            .copied()
            .min_by(|a, b| a.distance(mean).total_cmp(&b.distance(mean)))
            .unwrap_or(mean);
        if explored
            .iter()
            .any(|e| e.distance(center) < cfg.explored_radius_m)
        {
            continue;
        }
        let radius_m = turn_clearance_m.max(nav.clearance_m) + cfg.reach_m;
        let Some(cell) = look_from(grid, nav, field, center, radius_m, turn_clearance_m) else {
            continue;
        };
        let Some(travel_m) = field.to_cell(cell) else {
            continue;
        };
        let goal = nav.center_of(cell);
        let d = center - goal;
        out.push(Frontier {
            center,
            length_m,
            goal,
            yaw: d.y.atan2(d.x),
            travel_m,
        });
    }
    out.sort_by(|a, b| a.travel_m.total_cmp(&b.travel_m));
    out
}

/// `known` with every free cell of some room's floor whose floor the camera has not had
/// in view (`coverage`) marked unknown: its frontiers are the edges of the floor seen so
/// far, where a coverage explorer looks next. Free cells outside every room (no coverage
/// cell can ever see them) stay free, or they would be frontiers for ever.
pub fn unseen_floor(known: &OccupancyGrid, coverage: &CoverageGrid) -> OccupancyGrid {
    let mut out = known.clone();
    for y in 0..known.height {
        for x in 0..known.width {
            let p = known.center_of(x, y);
            if known.get(x, y) == CellState::Free
                && coverage.room_floor_at(p)
                && !coverage.seen_at(p)
            {
                out.set(x, y, CellState::Unknown);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 x 4 m grid at 0.1 m: known free for x < 3 m, unknown beyond, with a wall
    /// along y = 0.
    fn half_known() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(Vec2::ZERO, 0.1, 60, 40, CellState::Unknown);
        for y in 0..40 {
            for x in 0..30 {
                g.set(
                    x,
                    y,
                    if y == 0 {
                        CellState::Occupied
                    } else {
                        CellState::Free
                    },
                );
            }
        }
        g
    }

    #[test]
    fn the_edge_of_the_known_floor_is_one_frontier_looked_at_from_inside() {
        let g = half_known();
        let nav = NavGrid::new(&g, 0.35, false);
        let field = nav.distance_field(Vec2::new(1.0, 2.0), 0.5).unwrap();
        let whole = FrontierConfig {
            max_length_m: 5.0,
            ..Default::default()
        };
        let f = frontiers(&g, &nav, &field, &[], &whole, 0.72);
        assert_eq!(f.len(), 1, "{f:?}");
        let f = f[0];
        // The column x = 2.95 m, y from 0.15 to 3.95 m.
        assert!((f.center.x - 2.95).abs() < 1e-3, "{f:?}");
        assert!((f.length_m - 3.9).abs() < 0.05, "{f:?}");
        // Looked at from inside the known floor, with room to turn, facing +x.
        assert!(f.goal.x < 2.95 && f.goal.x > 2.95 - 0.72 - 2.0, "{f:?}");
        assert!(nav.obstacle_distance_at(f.goal) >= 0.72, "{f:?}");
        assert!(f.yaw.abs() < 0.3, "{f:?}");
        assert!(f.travel_m > 1.0, "{f:?}");
        // By default in pieces of at most 2 m, each looked at from near its own middle.
        let f = frontiers(&g, &nav, &field, &[], &FrontierConfig::default(), 0.72);
        assert_eq!(f.len(), 2, "{f:?}");
        let mut ys: Vec<f32> = f.iter().map(|f| f.center.y).collect();
        ys.sort_by(f32::total_cmp);
        assert!(ys[0] < 1.5 && ys[1] > 2.5, "{f:?}");
        assert!(f.iter().all(|f| f.length_m <= 2.0 + 1e-3), "{f:?}");
    }

    #[test]
    fn explored_short_and_unreachable_frontiers_are_left_out() {
        let g = half_known();
        let nav = NavGrid::new(&g, 0.35, false);
        let field = nav.distance_field(Vec2::new(1.0, 2.0), 0.5).unwrap();
        let cfg = FrontierConfig {
            max_length_m: 5.0,
            ..Default::default()
        };
        let center = frontiers(&g, &nav, &field, &[], &cfg, 0.72)[0].center;
        assert!(frontiers(&g, &nav, &field, &[center + Vec2::Y * 0.5], &cfg, 0.72).is_empty());
        // Longer than the whole stretch: nothing.
        let long = FrontierConfig {
            min_length_m: 5.0,
            ..cfg
        };
        assert!(frontiers(&g, &nav, &field, &[], &long, 0.72).is_empty());
        // A wall at x = 1.5 m cuts the chair off from the frontier (and hides it).
        let mut walled = g.clone();
        for y in 0..40 {
            walled.set(15, y, CellState::Occupied);
        }
        let nav = NavGrid::new(&walled, 0.35, false);
        let field = nav.distance_field(Vec2::new(0.7, 2.0), 0.5).unwrap();
        assert!(frontiers(&walled, &nav, &field, &[], &cfg, 0.72).is_empty());
    }

    #[test]
    fn the_floor_not_yet_in_view_has_a_frontier_at_the_edge_of_what_was_seen() {
        use garvey_core::detection_model::{CameraView, DetectionModel};
        use garvey_core::ecs::CameraIntrinsics;
        use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
        let map = garvey_core::testing::two_room_map();
        let mut coverage = CoverageGrid::new(&map, 0.2);
        let nav = NavGrid::new(&map.grid, 0.35, false);
        let field = nav.distance_field(Vec2::new(1.0, 2.0), 0.5).unwrap();
        // Nothing seen yet: all the room floor is unknown, and no free cell borders it.
        let none = unseen_floor(&map.grid, &coverage);
        assert!(stretches(&none).is_empty());
        // A camera in room 0 at (1, 2) facing room 1 across the doorway.
        let camera = CameraView {
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            map_from_optical: CameraFrames::new(
                Pose2::new(1.0, 2.0, 0.0),
                &CameraMount::default(),
                0.0,
                -0.3,
            )
            .map_from_optical(),
        };
        coverage.observe(&camera, None, &DetectionModel::default());
        let grid = unseen_floor(&map.grid, &coverage);
        assert_eq!(grid.get(0, 0), map.grid.get(0, 0), "walls stay walls");
        let f = frontiers(&grid, &nav, &field, &[], &FrontierConfig::default(), 0.72);
        assert!(!f.is_empty());
        // Each one lies on floor in view, next to floor out of it, and is looked at from
        // drivable floor.
        for f in &f {
            assert!(coverage.seen_at(f.center), "{f:?}");
            assert!(nav.is_drivable(nav.cell_of(f.goal).unwrap()), "{f:?}");
        }
        // The near edge of the view in room 0 (the floor at the camera's feet and behind
        // it is unseen), and the far side of the doorway in room 1.
        assert!(f.iter().any(|f| f.center.x < 2.5), "{f:?}");
        assert!(f.iter().any(|f| f.center.x > 4.0), "{f:?}");
    }

    #[test]
    fn stretches_split_where_the_frontier_breaks_and_a_fully_known_map_has_none() {
        let mut g = half_known();
        // Occupied cells at x = 2.9 m for y in 1.5..2.5 m break the column in two.
        for y in 15..25 {
            g.set(29, y, CellState::Occupied);
        }
        assert_eq!(stretches(&g).len(), 2);
        let known = OccupancyGrid::filled(Vec2::ZERO, 0.1, 10, 10, CellState::Free);
        assert!(stretches(&known).is_empty());
    }
}
