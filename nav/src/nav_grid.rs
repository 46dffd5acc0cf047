//! Where the wheelchair can drive: the occupancy grid inflated by a clearance radius,
//! obstacle distances (per cell, and interpolated for the footprint), and Dijkstra
//! distance fields for travel-cost estimates. Routes the chair drives are planned with
//! its real shape in [`crate::route`].
//!
//! The robot is treated as a disc of radius `clearance_m` around base_link: a cell is
//! drivable when it is free and no occupied (or unknown, if asked) cell is nearer than
//! that. Costs also carry a small penalty near obstacles so travel estimates prefer the
//! middle of corridors and doorways.

use garvey_core::ecs::{CellState, OccupancyGrid};
use glam::Vec2;

/// A grid cell, (x, y).
pub type Cell = (usize, usize);

/// Errors from path planning.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavError {
    /// The start is inside an obstacle and no drivable cell is near it.
    #[error(
        "start pose ({x:.2}, {y:.2}) is not drivable: no free cell within {radius_m} m with {clearance_m} m clearance"
    )]
    StartBlocked {
        /// Map x.
        x: f32,
        /// Map y.
        y: f32,
        /// Search radius used.
        radius_m: f32,
        /// Clearance used.
        clearance_m: f32,
    },
    /// No path joins start and goal.
    #[error("no path from ({sx:.2}, {sy:.2}) to ({gx:.2}, {gy:.2}) with {clearance_m} m clearance")]
    Unreachable {
        /// Start x.
        sx: f32,
        /// Start y.
        sy: f32,
        /// Goal x.
        gx: f32,
        /// Goal y.
        gy: f32,
        /// Clearance used.
        clearance_m: f32,
    },
}

/// The inflated grid.
#[derive(Debug, Clone)]
pub struct NavGrid {
    /// Map coordinates of the corner of cell (0, 0).
    pub origin: Vec2,
    /// Cell edge, metres.
    pub resolution_m: f32,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Robot radius the grid was inflated by, metres.
    pub clearance_m: f32,
    /// Distance from each cell centre to the nearest obstacle, metres (chamfer estimate).
    obstacle_distance_m: Vec<f32>,
    /// Obstacle cells: the map's, plus the live ones (`set_live_obstacles`).
    blocked: Vec<bool>,
    /// The map's obstacle cells alone (the static layer).
    map_blocked: Vec<bool>,
}

/// The 8-neighbourhood: cell steps and their lengths in cells.
pub(crate) const NEIGHBOURS_8: [(i64, i64, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

/// Extra cost per metre for driving at zero obstacle margin; fades out over `MARGIN_M`.
const NEAR_OBSTACLE_PENALTY: f32 = 3.0;
/// Margin beyond the clearance over which the penalty fades, metres.
const MARGIN_M: f32 = 0.4;

impl NavGrid {
    /// Inflates `grid` by `clearance_m`. Unknown cells count as obstacles unless
    /// `unknown_is_free`.
    pub fn new(grid: &OccupancyGrid, clearance_m: f32, unknown_is_free: bool) -> Self {
        let (w, h) = (grid.width, grid.height);
        let mut blocked = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                blocked[y * w + x] = match grid.get(x, y) {
                    CellState::Free => false,
                    CellState::Occupied => true,
                    CellState::Unknown => !unknown_is_free,
                };
            }
        }
        let mut nav = Self {
            origin: grid.origin,
            resolution_m: grid.resolution_m,
            width: w,
            height: h,
            clearance_m,
            obstacle_distance_m: Vec::new(),
            map_blocked: blocked.clone(),
            blocked,
        };
        nav.update_distances();
        nav
    }

    /// Replaces the live obstacles (cells of this grid, e.g. an
    /// [`crate::obstacle_layer::ObstacleLayer`]'s) on top of the map's; returns whether
    /// any cell changed. The distances are recomputed only then.
    pub fn set_live_obstacles(&mut self, cells: impl IntoIterator<Item = Cell>) -> bool {
        let mut blocked = self.map_blocked.clone();
        for (x, y) in cells {
            if x < self.width && y < self.height {
                blocked[y * self.width + x] = true;
            }
        }
        if blocked == self.blocked {
            return false;
        }
        self.blocked = blocked;
        self.update_distances();
        true
    }

    /// [`NavGrid::set_live_obstacles`] from map points (e.g. another grid's cell centres).
    pub fn set_live_obstacle_points(&mut self, points: &[Vec2]) -> bool {
        let cells: Vec<Cell> = points.iter().filter_map(|p| self.cell_of(*p)).collect();
        self.set_live_obstacles(cells)
    }

    /// Recomputes the obstacle distances from `blocked`.
    fn update_distances(&mut self) {
        let (w, h) = (self.width, self.height);
        let big = f32::MAX / 4.0;
        let mut d: Vec<f32> = self
            .blocked
            .iter()
            .map(|&b| if b { 0.0 } else { big })
            .collect();
        // Two-pass 3x3 chamfer distance transform (in cells), then to metres. The grid
        // border counts as an obstacle one cell outside.
        let (a, b) = (1.0f32, std::f32::consts::SQRT_2);
        for y in 0..h {
            for x in 0..w {
                let mut v = d[y * w + x];
                let edge = (x as f32 + 1.0).min(y as f32 + 1.0);
                v = v.min(edge);
                if x > 0 {
                    v = v.min(d[y * w + x - 1] + a);
                }
                if y > 0 {
                    v = v.min(d[(y - 1) * w + x] + a);
                    if x > 0 {
                        v = v.min(d[(y - 1) * w + x - 1] + b);
                    }
                    if x + 1 < w {
                        v = v.min(d[(y - 1) * w + x + 1] + b);
                    }
                }
                d[y * w + x] = v;
            }
        }
        for y in (0..h).rev() {
            for x in (0..w).rev() {
                let mut v = d[y * w + x];
                let edge = ((w - x) as f32).min((h - y) as f32);
                v = v.min(edge);
                if x + 1 < w {
                    v = v.min(d[y * w + x + 1] + a);
                }
                if y + 1 < h {
                    v = v.min(d[(y + 1) * w + x] + a);
                    if x + 1 < w {
                        v = v.min(d[(y + 1) * w + x + 1] + b);
                    }
                    if x > 0 {
                        v = v.min(d[(y + 1) * w + x - 1] + b);
                    }
                }
                d[y * w + x] = v;
            }
        }
        // Cell centres to the nearest obstacle cell's edge: subtract half a cell.
        let res = self.resolution_m;
        self.obstacle_distance_m = d.into_iter().map(|c| ((c - 0.5).max(0.0)) * res).collect();
    }

    /// The cell holding a map point, if inside.
    pub fn cell_of(&self, p: Vec2) -> Option<Cell> {
        let c = (p - self.origin) / self.resolution_m;
        (c.x >= 0.0 && c.y >= 0.0 && (c.x as usize) < self.width && (c.y as usize) < self.height)
            .then_some((c.x as usize, c.y as usize))
    }

    /// The centre of a cell.
    pub fn center_of(&self, c: Cell) -> Vec2 {
        self.origin + (Vec2::new(c.0 as f32, c.1 as f32) + 0.5) * self.resolution_m
    }

    /// Distance from a cell to the nearest obstacle, metres (0 outside the grid).
    pub fn obstacle_distance(&self, c: Cell) -> f32 {
        if c.0 < self.width && c.1 < self.height {
            self.obstacle_distance_m[c.1 * self.width + c.0]
        } else {
            0.0
        }
    }

    /// Distance from a map point to the nearest obstacle, metres.
    pub fn obstacle_distance_at(&self, p: Vec2) -> f32 {
        self.cell_of(p).map_or(0.0, |c| self.obstacle_distance(c))
    }

    /// Distance from a map point to the nearest obstacle, metres, interpolated between
    /// cell centres (obstacle cells count half a cell inside), so it is exact to about a
    /// centimetre for walls along the grid instead of stepping by a whole cell. Negative
    /// inside obstacles; 0 outside the grid.
    pub fn obstacle_distance_smooth(&self, p: Vec2) -> f32 {
        let q = (p - self.origin) / self.resolution_m - Vec2::splat(0.5);
        // `f32::floor` is a libm call on the x86-64 baseline, and route planning asks
        // this for every footprint sample (a fifth of an oracle episode's time).
        let (x0, y0) = (floor_fast(q.x), floor_fast(q.y));
        let (fx, fy) = (q.x - x0, q.y - y0);
        let half = -0.5 * self.resolution_m;
        let at = |x: f32, y: f32| -> f32 {
            if x < 0.0 || y < 0.0 || x as usize >= self.width || y as usize >= self.height {
                return half;
            }
            let i = y as usize * self.width + x as usize;
            if self.blocked[i] {
                half
            } else {
                self.obstacle_distance_m[i]
            }
        };
        let (a, b) = (at(x0, y0), at(x0 + 1.0, y0));
        let (c, d) = (at(x0, y0 + 1.0), at(x0 + 1.0, y0 + 1.0));
        let v = (a * (1.0 - fx) + b * fx) * (1.0 - fy) + (c * (1.0 - fx) + d * fx) * fy;
        if self.cell_of(p).is_none() { 0.0 } else { v }
    }

    /// Whether the map's own obstacles (walls, mapped furniture; not the live ones) hold
    /// the cell at `p`; false outside the grid.
    pub fn map_blocked_at(&self, p: Vec2) -> bool {
        self.cell_of(p)
            .is_some_and(|(x, y)| self.map_blocked[y * self.width + x])
    }

    /// Whether the robot disc fits at a cell.
    pub fn is_drivable(&self, c: Cell) -> bool {
        self.obstacle_distance(c) >= self.clearance_m
    }

    /// Whether the robot disc fits at a map point.
    pub fn is_drivable_at(&self, p: Vec2) -> bool {
        self.cell_of(p).is_some_and(|c| self.is_drivable(c))
    }

    /// The drivable cell nearest to `p` within `radius_m` (breadth-first by distance).
    pub fn nearest_drivable(&self, p: Vec2, radius_m: f32) -> Option<Cell> {
        let c0 = self.cell_of(p).or_else(|| {
            // Outside the grid: clamp in.
            let q = ((p - self.origin) / self.resolution_m).max(Vec2::ZERO);
            Some((
                (q.x as usize).min(self.width.saturating_sub(1)),
                (q.y as usize).min(self.height.saturating_sub(1)),
            ))
        })?;
        if self.is_drivable(c0) {
            return Some(c0);
        }
        let r = (radius_m / self.resolution_m).ceil() as i64;
        let mut best: Option<(f32, Cell)> = None;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (c0.0 as i64 + dx, c0.1 as i64 + dy);
                if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
                    continue;
                }
                let c = (x as usize, y as usize);
                let dist = self.center_of(c).distance(p);
                if dist <= radius_m && self.is_drivable(c) && best.is_none_or(|(bd, _)| dist < bd) {
                    best = Some((dist, c));
                }
            }
        }
        best.map(|(_, c)| c)
    }

    /// Neighbours of a drivable cell with their step cost (millimetre-ish integer units).
    fn successors(&self, c: Cell) -> impl Iterator<Item = (Cell, u32)> + '_ {
        NEIGHBOURS_8.iter().filter_map(move |&(dx, dy, len)| {
            let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
            if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
                return None;
            }
            let n = (x as usize, y as usize);
            if !self.is_drivable(n) {
                return None;
            }
            Some((n, self.step_cost(n, len)))
        })
    }

    fn step_cost(&self, n: Cell, len_cells: f32) -> u32 {
        let margin = self.obstacle_distance(n) - self.clearance_m;
        let penalty = NEAR_OBSTACLE_PENALTY * (1.0 - (margin / MARGIN_M).clamp(0.0, 1.0));
        (len_cells * self.resolution_m * (1.0 + penalty) * 1000.0) as u32
    }

    /// Travel distances (metres, with the near-obstacle penalty) from `start` to every
    /// reachable cell: a Dijkstra flood for costing many goals at once.
    pub fn distance_field(
        &self,
        start: Vec2,
        escape_radius_m: f32,
    ) -> Result<DistanceField, NavError> {
        let s = self
            .nearest_drivable(start, escape_radius_m)
            .ok_or(NavError::StartBlocked {
                x: start.x,
                y: start.y,
                radius_m: escape_radius_m,
                clearance_m: self.clearance_m,
            })?;
        let mut dist = vec![u32::MAX; self.width * self.height];
        let mut heap = std::collections::BinaryHeap::new();
        dist[s.1 * self.width + s.0] = 0;
        heap.push(std::cmp::Reverse((0u32, s)));
        while let Some(std::cmp::Reverse((d, c))) = heap.pop() {
            if d > dist[c.1 * self.width + c.0] {
                continue;
            }
            for (n, step) in self.successors(c) {
                let nd = d + step;
                let slot = &mut dist[n.1 * self.width + n.0];
                if nd < *slot {
                    *slot = nd;
                    heap.push(std::cmp::Reverse((nd, n)));
                }
            }
        }
        Ok(DistanceField {
            start: s,
            width: self.width,
            dist_mm: dist,
            escape_m: self.center_of(s).distance(start),
        })
    }
}

/// Travel costs from one start to every cell.
#[derive(Debug, Clone)]
pub struct DistanceField {
    /// The start cell.
    pub start: Cell,
    width: usize,
    dist_mm: Vec<u32>,
    escape_m: f32,
}

impl DistanceField {
    /// Travel cost to a cell, metres, or `None` when unreachable.
    pub fn to_cell(&self, c: Cell) -> Option<f32> {
        let d = *self.dist_mm.get(c.1 * self.width + c.0)?;
        (d != u32::MAX).then(|| d as f32 / 1000.0 + self.escape_m)
    }
}

/// `x.floor()` without the libm call: exact for |x| < 2^31 (a grid index), and the
/// library's answer for anything else (NaN, infinities, huge values).
#[inline(always)]
fn floor_fast(x: f32) -> f32 {
    if x.abs() < 2_147_483_520.0 {
        let t = x as i32 as f32;
        if t > x { t - 1.0 } else { t }
    } else {
        x.floor()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use garvey_core::testing::two_rooms;

    #[test]
    fn the_fast_floor_is_the_floor() {
        let mut xs = vec![
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            3.999_999_8,
            -3.000_000_2,
            1e9,
            -1e9,
        ];
        xs.extend([
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            3e9,
            -3e9,
        ]);
        xs.extend((-20_000..20_000).map(|i| i as f32 * 0.013_7));
        for x in xs {
            assert_eq!(floor_fast(x), x.floor(), "{x}");
        }
        assert!(floor_fast(f32::NAN).is_nan());
    }

    #[test]
    fn distance_field_agrees_with_geometry() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let f = nav.distance_field(Vec2::new(1.0, 2.0), 0.5).unwrap();
        let same_room = f
            .to_cell(nav.cell_of(Vec2::new(3.0, 2.0)).unwrap())
            .unwrap();
        // Costs are path length plus the near-obstacle penalty: at least the distance.
        assert!((1.95..2.6).contains(&same_room), "{same_room}");
        let other = f
            .to_cell(nav.cell_of(Vec2::new(6.0, 2.0)).unwrap())
            .unwrap();
        assert!(other > 4.9 && other < 8.0, "{other}");
        // Inside the wall: unreachable.
        assert!(
            f.to_cell(nav.cell_of(Vec2::new(4.0, 0.5)).unwrap())
                .is_none()
        );
    }

    #[test]
    fn smooth_distance_is_exact_along_a_wall_between_cell_centres() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        // The south wall's cells end at y = 0.0 (their centres are below it).
        for y in [0.3f32, 0.312, 0.337, 0.5] {
            let d = nav.obstacle_distance_smooth(Vec2::new(2.0, y));
            assert!((d - y).abs() < 0.015, "at y = {y}: {d}");
        }
        assert!(nav.obstacle_distance_smooth(Vec2::new(2.0, -0.1)) < 0.0);
    }

    #[test]
    fn a_start_near_a_wall_escapes_to_the_nearest_drivable_cell() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let start = Vec2::new(0.15, 0.15);
        assert!(!nav.is_drivable_at(start));
        let f = nav.distance_field(start, 0.6).unwrap();
        assert!(nav.is_drivable(f.start));
        assert!(nav.center_of(f.start).distance(start) <= 0.6);
        let err = nav.distance_field(Vec2::new(-5.0, -5.0), 0.3).unwrap_err();
        assert!(matches!(err, NavError::StartBlocked { .. }), "{err}");
    }

    #[test]
    fn live_obstacles_replace_each_other_and_never_erase_the_map() {
        let mut nav = NavGrid::new(&two_rooms(), 0.35, false);
        let at = Vec2::new(2.0, 2.0);
        let before = nav.obstacle_distance_at(at);
        let cell = nav.cell_of(at).unwrap();
        assert!(nav.set_live_obstacles([cell]));
        assert_eq!(nav.obstacle_distance_at(at), 0.0);
        assert!(!nav.set_live_obstacles([cell]), "the same cells: no change");
        // A new set replaces the old one: the cell is free again, the walls stay.
        assert!(nav.set_live_obstacles(std::iter::empty()));
        assert_eq!(nav.obstacle_distance_at(at), before);
        assert!(!nav.is_drivable_at(Vec2::new(0.15, 0.15)));
        assert!(
            !nav.set_live_obstacle_points(&[Vec2::new(-9.0, -9.0)]),
            "off the grid"
        );
    }
}
