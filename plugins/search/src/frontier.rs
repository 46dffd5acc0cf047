//! Frontiers of a map being built (Yamauchi's frontier exploration): free cells next to
//! unknown ones, grouped into connected stretches, each with a drivable pose near it to
//! look from. Where the map grows as the chair drives, the search runner explores the
//! nearest frontier when no room or surface is left to search, and drives towards the
//! frontier nearest a target it saw but has no route to yet.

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
    /// The pose to look from is the reachable drivable cell nearest the frontier within
    /// this much beyond the chair's clearance, metres.
    pub reach_m: f32,
    /// A frontier within this of one explored before is not explored again (the camera
    /// could not see past it from there: under furniture, beyond its range), metres.
    pub explored_radius_m: f32,
}

impl Default for FrontierConfig {
    fn default() -> Self {
        Self {
            min_length_m: 0.5,
            reach_m: 1.0,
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

/// The reachable drivable cell nearest `p` within `radius_m`.
fn nearest_reachable(nav: &NavGrid, field: &DistanceField, p: Vec2, radius_m: f32) -> Option<Cell> {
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
            if d > radius_m || best.is_some_and(|(bd, _)| d >= bd) {
                continue;
            }
            if nav.is_drivable(c) && field.to_cell(c).is_some() {
                best = Some((d, c));
            }
        }
    }
    best.map(|(_, c)| c)
}

/// The frontiers of `grid` long enough to explore, each with a reachable pose to look
/// from, not within `explored_radius_m` of `explored`; nearest (by travel) first.
pub fn frontiers(
    grid: &OccupancyGrid,
    nav: &NavGrid,
    field: &DistanceField,
    explored: &[Vec2],
    cfg: &FrontierConfig,
) -> Vec<Frontier> {
    let mut out = Vec::new();
    for cells in stretches(grid) {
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
        let Some(cell) = nearest_reachable(nav, field, center, nav.clearance_m + cfg.reach_m)
        else {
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
        let f = frontiers(&g, &nav, &field, &[], &FrontierConfig::default());
        assert_eq!(f.len(), 1, "{f:?}");
        let f = f[0];
        // The column x = 2.95 m, y from 0.15 to 3.95 m.
        assert!((f.center.x - 2.95).abs() < 1e-3, "{f:?}");
        assert!((f.length_m - 3.9).abs() < 0.05, "{f:?}");
        // Looked at from a drivable cell inside the known floor, facing +x.
        assert!(f.goal.x < 2.95 && f.goal.x > 2.95 - 0.35 - 1.0, "{f:?}");
        assert!(nav.is_drivable_at(f.goal));
        assert!(f.yaw.abs() < 0.3, "{f:?}");
        assert!(f.travel_m > 1.0, "{f:?}");
    }

    #[test]
    fn explored_short_and_unreachable_frontiers_are_left_out() {
        let g = half_known();
        let nav = NavGrid::new(&g, 0.35, false);
        let field = nav.distance_field(Vec2::new(1.0, 2.0), 0.5).unwrap();
        let cfg = FrontierConfig::default();
        let center = frontiers(&g, &nav, &field, &[], &cfg)[0].center;
        assert!(frontiers(&g, &nav, &field, &[center + Vec2::Y * 0.5], &cfg).is_empty());
        // Longer than the whole stretch: nothing.
        let long = FrontierConfig {
            min_length_m: 5.0,
            ..cfg
        };
        assert!(frontiers(&g, &nav, &field, &[], &long).is_empty());
        // A wall at x = 1.5 m cuts the chair off from the frontier.
        let mut walled = g.clone();
        for y in 0..40 {
            walled.set(15, y, CellState::Occupied);
        }
        let nav = NavGrid::new(&walled, 0.35, false);
        let field = nav.distance_field(Vec2::new(0.7, 2.0), 0.5).unwrap();
        assert!(frontiers(&walled, &nav, &field, &[], &cfg).is_empty());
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
