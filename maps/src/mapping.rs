//! A floor map built as the robot drives: depth images and camera poses folded into a 2D
//! log-odds occupancy grid, the way costmap_2d's obstacle layer and OctoMap's scan insertion
//! do it. For each (subsampled) depth pixel the ray from the camera to the hit is cast in
//! the map plane: cells along it get a "free" update, the hit cell an "occupied" update when
//! the hit is at obstacle height (the chair's height band); a floor hit marks free, a hit
//! above the band marks only the part of the ray below the band's top. Each cell is updated
//! at most once per frame, occupied winning over free (OctoMap's rule), so the result does
//! not depend on how many rays happen to cross a cell. The grid grows with the robot, or
//! keeps a fixed extent.
//!
//! Pure: no ECS, no I/O. The result is core's [`OccupancyGrid`] by two log-odds thresholds.

use garvey_core::ecs::{CellState, OccupancyGrid, RgbdFrame};
use garvey_core::frames::Pose2;
use glam::{I64Vec2, IVec2, Vec2, Vec3};

/// How depth becomes occupancy. The defaults suit the wheelchair (camera about 1.2 m up,
/// obstacles it can hit up to 1.4 m) and a ZED2-like depth range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MappingConfig {
    /// Cell edge, metres.
    pub resolution_m: f32,
    /// Every n-th pixel in each direction is cast (4 casts 1/16 of a 640 x 480 frame).
    pub pixel_stride: usize,
    /// Hits farther than this in the map plane mark free up to this range only, metres:
    /// stereo depth beyond it is too noisy to place a wall.
    pub max_range_m: f32,
    /// Hits lower than this above the floor are floor (free), metres.
    pub obstacle_min_height_m: f32,
    /// Hits higher than this are above anything the chair can hit (mark nothing), metres.
    pub obstacle_max_height_m: f32,
    /// Log-odds added to a hit cell (0.85 is p = 0.7, OctoMap's default).
    pub hit_log_odds: f32,
    /// Log-odds added to a cell a ray passes (-0.4 is p = 0.4, OctoMap's default).
    pub miss_log_odds: f32,
    /// Lowest log-odds a cell can reach, so a cell that becomes an obstacle (a closed door)
    /// flips within a few frames (p = 0.12).
    pub min_log_odds: f32,
    /// Highest log-odds a cell can reach (p = 0.97).
    pub max_log_odds: f32,
    /// Cells at or above this log-odds are occupied (p = 0.65, map_saver's threshold).
    pub occupied_log_odds: f32,
    /// Cells at or below this log-odds are free (p = 0.4: one miss).
    pub free_log_odds: f32,
    /// When the grid grows, it grows this far beyond what a frame needs, metres, so that
    /// it is copied rarely.
    pub grow_margin_m: f32,
    /// A grid larger than this on a side is refused, metres (200 m at 5 cm is 64 MiB of
    /// log-odds): a pose in a bag gone wrong would otherwise allocate without bound.
    pub max_extent_m: f32,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            pixel_stride: 4,
            max_range_m: 4.0,
            obstacle_min_height_m: 0.05,
            obstacle_max_height_m: 1.4,
            hit_log_odds: 0.85,
            miss_log_odds: -0.4,
            min_log_odds: -2.0,
            max_log_odds: 3.5,
            occupied_log_odds: 0.62,
            free_log_odds: -0.4,
            grow_margin_m: 5.0,
            max_extent_m: 200.0,
        }
    }
}

/// Why a frame could not be folded into the map; the map is unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MappingError {
    /// The frame's intrinsics are not usable.
    #[error("intrinsics: {0}")]
    Intrinsics(String),
    /// The depth image does not have `width * height` values.
    #[error("depth_m: {got} values, but the intrinsics say {width} x {height} = {expected}")]
    DepthSize {
        /// Image width from the intrinsics.
        width: u32,
        /// Image height from the intrinsics.
        height: u32,
        /// `width * height`.
        expected: usize,
        /// Values in the depth image.
        got: usize,
    },
    /// The camera pose has a non-finite number.
    #[error("frames: the camera pose is not finite ({0})")]
    Pose(String),
    /// The grid would grow beyond [`MappingConfig::max_extent_m`].
    #[error("frames: the camera at ({x:.1}, {y:.1}) would grow the map beyond {max_m} m on a side")]
    Extent {
        /// Camera position in the map, metres.
        x: f32,
        /// Camera position in the map, metres.
        y: f32,
        /// The limit.
        max_m: f32,
    },
}

/// What one frame contributed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameUpdate {
    /// Pixels cast (valid depth).
    pub rays: u32,
    /// Sampled pixels with no depth (NaN, infinite, zero or negative), skipped.
    pub invalid_depth: u32,
    /// Rays that ended at obstacle height within range.
    pub obstacle_hits: u32,
    /// Rays beyond the range, marked free up to it.
    pub beyond_range: u32,
    /// Cells a ray wanted that lie outside a fixed-extent grid.
    pub outside_grid: u32,
}

/// Whether the grid grows with the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Extent {
    Growing,
    Fixed,
}

/// Per-frame mark of a cell: the update it gets once the frame's rays are cast.
const MARK_NONE: u8 = 0;
const MARK_FREE: u8 = 1;
const MARK_OCCUPIED: u8 = 2;

/// The log-odds occupancy grid being built.
#[derive(Debug, Clone)]
pub struct OccupancyMapper {
    config: MappingConfig,
    extent: Extent,
    /// Map coordinates of cell (0, 0)'s corner; a whole number of cells from the map
    /// origin, so cells keep their place when the grid grows.
    origin: Vec2,
    width: usize,
    height: usize,
    /// Row-major log-odds; 0 is unknown.
    log_odds: Vec<f32>,
    /// This frame's marks, all [`MARK_NONE`] between frames.
    marks: Vec<u8>,
    /// Cells marked this frame.
    touched: Vec<u32>,
}

impl OccupancyMapper {
    /// An empty map that grows to hold whatever the camera sees.
    pub fn growing(config: MappingConfig) -> Self {
        Self {
            config,
            extent: Extent::Growing,
            origin: Vec2::ZERO,
            width: 0,
            height: 0,
            log_odds: Vec::new(),
            marks: Vec::new(),
            touched: Vec::new(),
        }
    }

    /// A map of fixed extent from `min` to `max` (map frame); rays leaving it are cut.
    pub fn with_extent(config: MappingConfig, min: Vec2, max: Vec2) -> Self {
        let mut m = Self::growing(config);
        m.extent = Extent::Fixed;
        let (lo, hi) = m.cell_span(min, max);
        m.resize(lo, hi);
        m
    }

    /// The configuration.
    pub fn config(&self) -> &MappingConfig {
        &self.config
    }

    /// Width and height in cells.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Folds one frame into the map.
    pub fn insert_frame(&mut self, frame: &RgbdFrame) -> Result<FrameUpdate, MappingError> {
        let k = &frame.intrinsics;
        if !k.is_valid() || !k.cx.is_finite() || !k.cy.is_finite() {
            return Err(MappingError::Intrinsics(format!("{k:?} is not usable")));
        }
        let expected = k.width as usize * k.height as usize;
        if frame.depth_m.len() != expected {
            return Err(MappingError::DepthSize {
                width: k.width,
                height: k.height,
                expected,
                got: frame.depth_m.len(),
            });
        }
        let map_from_optical = frame.frames.map_from_optical();
        let camera = map_from_optical.translation;
        if !(camera.is_finite() && map_from_optical.rotation.is_finite()) {
            return Err(MappingError::Pose(format!("{map_from_optical:?}")));
        }
        if self.extent == Extent::Growing {
            self.grow_to_hold(camera.truncate())?;
        }
        let c = self.config;
        let stride = c.pixel_stride.max(1);
        let mut update = FrameUpdate::default();
        let hit_at = |u: usize, v: usize| {
            let d = frame.depth_m[v * k.width as usize + u];
            (d.is_finite() && d > 0.0).then(|| {
                let ray = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
                map_from_optical.transform_point(ray * d)
            })
        };
        for u in (0..k.width as usize).step_by(stride) {
            // Like a laser scan made from depth (depthimage_to_laserscan), a column clears
            // only up to its nearest obstacle: rays that reach the floor under a table, or
            // pass over it, prove nothing about the table's own cells.
            // Each pixel is projected once: the column's hits are kept for the marking pass.
            let hits: Vec<Option<Vec3>> = (0..k.height as usize)
                .step_by(stride)
                .map(|v| hit_at(u, v))
                .collect();
            let clear_to_m = hits
                .iter()
                .flatten()
                .filter(|h| self.is_obstacle(camera, **h))
                .map(|h| (*h - camera).truncate().length())
                .fold(f32::INFINITY, f32::min);
            for hit in hits {
                let Some(hit) = hit else {
                    update.invalid_depth += 1;
                    continue;
                };
                update.rays += 1;
                self.mark_ray(camera, hit, clear_to_m, &mut update);
            }
        }
        self.apply_marks();
        Ok(update)
    }

    /// Whether a hit is an obstacle: within range, at a height the chair can hit.
    fn is_obstacle(&self, camera: Vec3, hit: Vec3) -> bool {
        let c = &self.config;
        (hit - camera).truncate().length() <= c.max_range_m
            && (c.obstacle_min_height_m..=c.obstacle_max_height_m).contains(&hit.z)
    }

    /// Marks the floor under the robot free: the cells whose centres lie in its
    /// `length` x `width` rectangle at `pose` (centred on base_link). The chair stands
    /// there, so nothing else can, though the camera never sees its own footprint. A pose
    /// that is not finite is refused.
    pub fn mark_footprint_free(
        &mut self,
        pose: Pose2,
        length_m: f32,
        width_m: f32,
    ) -> Result<(), MappingError> {
        let center = Vec2::new(pose.x, pose.y);
        if !(center.is_finite() && pose.yaw.is_finite() && length_m > 0.0 && width_m > 0.0) {
            return Err(MappingError::Pose(format!(
                "footprint {length_m} x {width_m} m at {pose:?}"
            )));
        }
        let half = Vec2::new(length_m, width_m) * 0.5;
        let (sin, cos) = pose.yaw.sin_cos();
        self.mark_free_where(center, half.length(), true, |d| {
            Vec2::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y)
                .abs()
                .cmple(half)
                .all()
        })
    }

    /// Marks a disc of floor free (the cells whose centres lie within `radius_m` of
    /// `center`) where nothing was seen in it: room the robot may assume it has, such as
    /// the disc it turns in. Cells already occupied stay so: a door jamb beside the chair,
    /// erased, let it turn into the jamb.
    pub fn mark_free_disc(&mut self, center: Vec2, radius_m: f32) -> Result<(), MappingError> {
        if !(center.is_finite() && radius_m.is_finite() && radius_m > 0.0) {
            return Err(MappingError::Pose(format!(
                "disc at {center} radius {radius_m}"
            )));
        }
        self.mark_free_where(center, radius_m, false, |d| d.length() <= radius_m)
    }

    /// Sets every cell within `reach_m` of `center` whose centre's offset from it passes
    /// `inside` to the free end of the log-odds (growing the grid to hold it); cells with
    /// any evidence of an obstacle (log-odds above 0) too only if `over_occupied`.
    fn mark_free_where(
        &mut self,
        center: Vec2,
        reach_m: f32,
        over_occupied: bool,
        inside: impl Fn(Vec2) -> bool,
    ) -> Result<(), MappingError> {
        if self.extent == Extent::Growing {
            self.grow_to_hold(center)?;
        }
        let c = self.config;
        let r = (reach_m / c.resolution_m).ceil() as i64;
        let q = ((center - self.origin) / c.resolution_m).floor();
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (q.x as i64 + dx, q.y as i64 + dy);
                if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
                    continue;
                }
                let p = self.origin + (Vec2::new(x as f32, y as f32) + 0.5) * c.resolution_m;
                let l = &mut self.log_odds[y as usize * self.width + x as usize];
                if inside(p - center) && (over_occupied || *l <= 0.0) {
                    *l = c.min_log_odds;
                }
            }
        }
        Ok(())
    }

    /// The map as core's grid: free, occupied or unknown by the log-odds thresholds.
    pub fn to_grid(&self) -> OccupancyGrid {
        let c = &self.config;
        let mut grid = OccupancyGrid::filled(
            self.origin,
            c.resolution_m,
            self.width,
            self.height,
            CellState::Unknown,
        );
        for (cell, &l) in grid.cells.iter_mut().zip(&self.log_odds) {
            *cell = if l >= c.occupied_log_odds {
                CellState::Occupied
            } else if l <= c.free_log_odds {
                CellState::Free
            } else {
                CellState::Unknown
            };
        }
        grid
    }

    /// Marks the cells of one ray: free up to the hit (or to where the ray leaves the band,
    /// the range or `clear_to_m`, its column's nearest obstacle, in the map plane), the
    /// hit cell occupied when it is an obstacle ([`Self::is_obstacle`]).
    fn mark_ray(&mut self, camera: Vec3, hit: Vec3, clear_to_m: f32, update: &mut FrameUpdate) {
        let c = self.config;
        let Some((t0, mut t1)) = below_height(camera.z, hit.z, c.obstacle_max_height_m) else {
            return;
        };
        let planar = (hit - camera).truncate().length();
        if planar > c.max_range_m {
            update.beyond_range += 1;
            t1 = t1.min(c.max_range_m / planar);
        }
        let obstacle = self.is_obstacle(camera, hit);
        if planar > clear_to_m {
            t1 = t1.min(clear_to_m / planar);
        }
        let inv = 1.0 / c.resolution_m;
        let cell_of = |t: f32| ((camera + (hit - camera) * t).truncate() - self.origin) * inv;
        let hit_cell = cell_of(1.0).floor().as_ivec2();
        let mut outside = 0;
        if t1 > t0 {
            trace_cells(cell_of(t0), cell_of(t1), |cell| {
                // The hit's own cell is the obstacle; every other cell crossed is free.
                let mark = if obstacle && cell == hit_cell {
                    MARK_OCCUPIED
                } else {
                    MARK_FREE
                };
                if !self.mark(cell, mark) {
                    outside += 1;
                }
            });
        }
        if obstacle && !self.mark(hit_cell, MARK_OCCUPIED) {
            outside += 1;
        }
        update.outside_grid += outside;
        update.obstacle_hits += obstacle as u32;
    }

    /// Sets a cell's mark for this frame, occupied winning; false outside the grid.
    fn mark(&mut self, cell: IVec2, mark: u8) -> bool {
        let (x, y) = (cell.x, cell.y);
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        let i = y as usize * self.width + x as usize;
        let old = self.marks[i];
        if old == MARK_NONE {
            self.touched.push(i as u32);
        }
        self.marks[i] = old.max(mark);
        true
    }

    /// Applies this frame's marks once per cell and clears them.
    fn apply_marks(&mut self) {
        let c = self.config;
        for &i in &self.touched {
            let i = i as usize;
            let step = if self.marks[i] == MARK_OCCUPIED {
                c.hit_log_odds
            } else {
                c.miss_log_odds
            };
            self.log_odds[i] = (self.log_odds[i] + step).clamp(c.min_log_odds, c.max_log_odds);
            self.marks[i] = MARK_NONE;
        }
        self.touched.clear();
    }

    /// Grows the grid so that a disc of the range around the camera fits, with a margin.
    fn grow_to_hold(&mut self, camera: Vec2) -> Result<(), MappingError> {
        let r = Vec2::splat(self.config.max_range_m + self.config.resolution_m);
        let (lo, hi) = self.cell_span(camera - r, camera + r);
        let (cur_lo, cur_hi) = self.cell_bounds();
        if self.width > 0 && lo.cmpge(cur_lo).all() && hi.cmple(cur_hi).all() {
            return Ok(());
        }
        let margin = (self.config.grow_margin_m / self.config.resolution_m).ceil() as i64;
        let (mut new_lo, mut new_hi) = (lo - I64Vec2::splat(margin), hi + I64Vec2::splat(margin));
        if self.width > 0 {
            new_lo = new_lo.min(cur_lo);
            new_hi = new_hi.max(cur_hi);
        }
        let max_cells = (self.config.max_extent_m / self.config.resolution_m) as i64;
        let side = new_hi - new_lo;
        if side.x > max_cells || side.y > max_cells {
            return Err(MappingError::Extent {
                x: camera.x,
                y: camera.y,
                max_m: self.config.max_extent_m,
            });
        }
        self.resize(new_lo, new_hi);
        Ok(())
    }

    /// Cell indices (from the map origin) of the cells holding `min` and one past `max`.
    fn cell_span(&self, min: Vec2, max: Vec2) -> (I64Vec2, I64Vec2) {
        let inv = 1.0 / self.config.resolution_m;
        let lo = (min * inv).floor();
        let hi = (max * inv).floor() + 1.0;
        (
            I64Vec2::new(lo.x as i64, lo.y as i64),
            I64Vec2::new(hi.x as i64, hi.y as i64),
        )
    }

    /// The grid's cells, as indices from the map origin: first and one past the last.
    fn cell_bounds(&self) -> (I64Vec2, I64Vec2) {
        let o = (self.origin / self.config.resolution_m).round();
        let lo = I64Vec2::new(o.x as i64, o.y as i64);
        (lo, lo + I64Vec2::new(self.width as i64, self.height as i64))
    }

    /// Re-allocates the grid to span `lo..hi` (cell indices from the map origin), keeping
    /// every known cell where it is.
    fn resize(&mut self, lo: I64Vec2, hi: I64Vec2) {
        let (old_lo, _) = self.cell_bounds();
        let (w, h) = ((hi.x - lo.x).max(0) as usize, (hi.y - lo.y).max(0) as usize);
        let mut log_odds = vec![0.0; w * h];
        let (dx, dy) = ((old_lo.x - lo.x) as usize, (old_lo.y - lo.y) as usize);
        for y in 0..self.height {
            let src = &self.log_odds[y * self.width..(y + 1) * self.width];
            let start = (y + dy) * w + dx;
            log_odds[start..start + self.width].copy_from_slice(src);
        }
        self.log_odds = log_odds;
        self.marks = vec![MARK_NONE; w * h];
        self.width = w;
        self.height = h;
        self.origin = Vec2::new(lo.x as f32, lo.y as f32) * self.config.resolution_m;
    }
}

/// The part `t0..=t1` of the segment from height `from_z` to `to_z` (t from 0 to 1) that
/// is at or below `top`, or None when none is.
fn below_height(from_z: f32, to_z: f32, top: f32) -> Option<(f32, f32)> {
    let dz = to_z - from_z;
    if dz.abs() < 1e-9 {
        return (from_z <= top).then_some((0.0, 1.0));
    }
    let t = (top - from_z) / dz;
    let (t0, t1) = if dz > 0.0 {
        (0.0, t.min(1.0))
    } else {
        (t.max(0.0), 1.0)
    };
    (t0 <= t1).then_some((t0, t1))
}

/// Visits every cell the segment from `from` to `to` (in cell units) passes through, in
/// order, both ends included: Amanatides and Woo's grid traversal.
fn trace_cells(from: Vec2, to: Vec2, mut visit: impl FnMut(IVec2)) {
    let mut cell = from.floor().as_ivec2();
    let end = to.floor().as_ivec2();
    let d = to - from;
    let step = IVec2::new(d.x.signum() as i32, d.y.signum() as i32);
    // Distance in t to the first boundary crossed along each axis, and between boundaries.
    let next_boundary = |p: f32, s: i32| if s > 0 { p.floor() + 1.0 } else { p.floor() };
    let t_max_along = |p: f32, dp: f32, s: i32| {
        if s == 0 {
            f32::INFINITY
        } else {
            (next_boundary(p, s) - p) / dp
        }
    };
    let mut t_max = Vec2::new(
        t_max_along(from.x, d.x, step.x),
        t_max_along(from.y, d.y, step.y),
    );
    let t_delta = Vec2::new(
        if step.x == 0 {
            f32::INFINITY
        } else {
            1.0 / d.x.abs()
        },
        if step.y == 0 {
            f32::INFINITY
        } else {
            1.0 / d.y.abs()
        },
    );
    // The walk takes exactly one step per boundary crossed; the bound guards against
    // rounding that would otherwise step past `end`.
    let steps = (end - cell).abs();
    visit(cell);
    for _ in 0..steps.x + steps.y {
        if cell == end {
            break;
        }
        if t_max.x < t_max.y {
            cell.x += step.x;
            t_max.x += t_delta.x;
        } else {
            cell.y += step.y;
            t_max.y += t_delta.y;
        }
        visit(cell);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
    use proptest::prelude::*;

    /// A camera 1.2 m up at the origin looking along map x, with a narrow vertical field
    /// (every pixel of a flat 2 m image lands at 1.0-1.4 m, obstacle height).
    fn wall_frame(depth_m: f32) -> RgbdFrame {
        let k = CameraIntrinsics {
            fx: 50.0,
            fy: 50.0,
            cx: 31.5,
            cy: 3.5,
            width: 64,
            height: 8,
        };
        let mount = CameraMount {
            position: Vec3::new(0.0, 0.0, 1.2),
        };
        RgbdFrame {
            stamp_s: 0.0,
            intrinsics: k,
            frames: CameraFrames::new(Pose2::default(), &mount, 0.0, 0.0),
            rgb: vec![0; 64 * 8 * 3],
            depth_m: vec![depth_m; 64 * 8],
        }
    }

    fn one_per_pixel() -> MappingConfig {
        MappingConfig {
            pixel_stride: 1,
            ..MappingConfig::default()
        }
    }

    fn state_at(g: &OccupancyGrid, x: f32, y: f32) -> CellState {
        let (cx, cy) = g.cell_of(Vec2::new(x, y)).expect("inside the grid");
        g.get(cx, cy)
    }

    #[test]
    fn a_wall_at_two_metres_is_occupied_and_the_floor_before_it_free() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        let u = m.insert_frame(&wall_frame(2.02)).unwrap();
        assert_eq!(u.rays, 64 * 8);
        assert_eq!(u.obstacle_hits, 64 * 8);
        assert_eq!(u.invalid_depth, 0);
        let g = m.to_grid();
        // The wall lies at x = 2.02, y within ±2.02 * 32 / 50 = ±1.29.
        for i in -10..=10 {
            let y = i as f32 * 0.1;
            assert_eq!(state_at(&g, 2.025, y), CellState::Occupied, "wall at y {y}");
            for x in [0.1, 0.5, 1.0, 1.5, 1.9] {
                assert_eq!(state_at(&g, x, y * x / 2.02), CellState::Free, "({x}, {y})");
            }
            assert_eq!(state_at(&g, 2.3, y), CellState::Unknown, "behind the wall");
        }
        assert_eq!(
            state_at(&g, -1.0, 0.0),
            CellState::Unknown,
            "behind the camera"
        );
    }

    #[test]
    fn invalid_depth_is_skipped_and_counted() {
        let mut frame = wall_frame(2.02);
        for (i, d) in frame.depth_m.iter_mut().enumerate() {
            *d = match i % 4 {
                0 => f32::NAN,
                1 => 0.0,
                2 => f32::INFINITY,
                _ => *d,
            };
        }
        let mut m = OccupancyMapper::growing(one_per_pixel());
        let u = m.insert_frame(&frame).unwrap();
        assert_eq!(u.invalid_depth, 3 * 64 * 8 / 4);
        assert_eq!(u.rays, 64 * 8 / 4);
        let all_nan = RgbdFrame {
            depth_m: vec![f32::NAN; 64 * 8],
            ..wall_frame(1.0)
        };
        let mut m = OccupancyMapper::growing(MappingConfig::default());
        let u = m.insert_frame(&all_nan).unwrap();
        assert_eq!((u.rays, u.invalid_depth), (0, 16 * 2));
        assert!(m.to_grid().cells.iter().all(|c| *c == CellState::Unknown));
    }

    #[test]
    fn repeated_frames_converge_to_the_clamp() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        let mut grids = Vec::new();
        for _ in 0..30 {
            m.insert_frame(&wall_frame(2.02)).unwrap();
            grids.push(m.to_grid());
        }
        assert_eq!(
            grids[0], grids[29],
            "one frame already classifies every cell it sees"
        );
        let c = m.config;
        let at = |x: f32, y: f32| {
            let (cx, cy) = grids[29].cell_of(Vec2::new(x, y)).unwrap();
            m.log_odds[cy * m.width + cx]
        };
        assert_eq!(at(2.025, 0.0), c.max_log_odds);
        assert_eq!(at(1.0, 0.0), c.min_log_odds);
    }

    #[test]
    fn a_moved_obstacle_flips_to_free_within_a_few_frames() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        for _ in 0..30 {
            m.insert_frame(&wall_frame(2.02)).unwrap();
        }
        let mut frames = 0;
        while state_at(&m.to_grid(), 2.025, 0.0) != CellState::Free {
            m.insert_frame(&wall_frame(3.0)).unwrap();
            frames += 1;
            assert!(frames < 20, "the wall never cleared");
        }
        // From the clamp at 3.5 to -0.4 at -0.4 a frame.
        assert_eq!(frames, 10);
    }

    #[test]
    fn floor_hits_mark_free_and_hits_above_the_band_mark_only_below_it() {
        let mut config = one_per_pixel();
        config.max_range_m = 10.0;
        let mut m = OccupancyMapper::growing(config);
        let mut camera = Vec3::new(0.0, 0.0, 1.2);
        m.grow_to_hold(camera.truncate()).unwrap();
        let mut u = FrameUpdate::default();
        // To the floor at x = 2: free up to and including the hit.
        m.mark_ray(camera, Vec3::new(2.02, 0.01, 0.0), f32::INFINITY, &mut u);
        // Up to 1.6 m at x = 2: below 1.4 m up to x = 1, nothing beyond.
        camera.y = 1.0;
        m.mark_ray(camera, Vec3::new(2.02, 1.01, 1.6), f32::INFINITY, &mut u);
        m.apply_marks();
        let g = m.to_grid();
        assert_eq!(state_at(&g, 2.02, 0.01), CellState::Free);
        assert_eq!(state_at(&g, 0.9, 1.01), CellState::Free);
        assert_eq!(state_at(&g, 1.2, 1.01), CellState::Unknown);
        assert_eq!(u.obstacle_hits, 0);
    }

    #[test]
    fn within_a_frame_occupied_wins_over_free_and_a_cell_is_updated_once() {
        let c = one_per_pixel();
        let camera = Vec3::new(0.0, 0.0, 1.2);
        let near = Vec3::new(1.02, 0.01, 1.0);
        let far = Vec3::new(3.02, 0.03, 1.0);
        // Both orders: the ray that passes the near hit's cell before or after the hit.
        for rays in [[near, far], [far, near]] {
            let mut m = OccupancyMapper::growing(c);
            m.grow_to_hold(camera.truncate()).unwrap();
            let mut u = FrameUpdate::default();
            for hit in rays {
                m.mark_ray(camera, hit, f32::INFINITY, &mut u);
            }
            // A third ray through the same cells: still one update each.
            m.mark_ray(camera, far, f32::INFINITY, &mut u);
            m.apply_marks();
            let g = m.to_grid();
            let (x, y) = g.cell_of(near.truncate()).unwrap();
            assert_eq!(m.log_odds[y * m.width + x], c.hit_log_odds, "{rays:?}");
            let (x, y) = g.cell_of(Vec2::new(2.0, 0.02)).unwrap();
            assert_eq!(m.log_odds[y * m.width + x], c.miss_log_odds, "{rays:?}");
            assert_eq!(u.obstacle_hits, 3);
        }
    }

    #[test]
    fn hits_beyond_the_range_mark_free_up_to_it_only() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        let u = m.insert_frame(&wall_frame(6.0)).unwrap();
        assert_eq!((u.beyond_range, u.obstacle_hits), (64 * 8, 0));
        let g = m.to_grid();
        assert_eq!(state_at(&g, 3.9, 0.0), CellState::Free);
        assert_eq!(state_at(&g, 4.1, 0.0), CellState::Unknown);
        assert!(!g.cells.contains(&CellState::Occupied));
    }

    #[test]
    fn the_grid_grows_and_keeps_what_it_knew() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        m.insert_frame(&wall_frame(2.02)).unwrap();
        let before = m.size();
        let mut far = wall_frame(2.02);
        let mount = CameraMount {
            position: Vec3::new(0.0, 0.0, 1.2),
        };
        far.frames = CameraFrames::new(Pose2::new(-20.0, 15.0, 1.0), &mount, 0.0, 0.0);
        m.insert_frame(&far).unwrap();
        assert!(m.size().0 > before.0 && m.size().1 > before.1);
        let g = m.to_grid();
        assert_eq!(state_at(&g, 2.025, 0.0), CellState::Occupied);
        assert_eq!(state_at(&g, 1.0, 0.0), CellState::Free);
        assert_eq!(
            state_at(&g, -20.0 + 1.0f32.cos(), 15.0 + 1.0f32.sin()),
            CellState::Free
        );
    }

    #[test]
    fn a_pose_far_beyond_the_largest_map_is_refused_and_the_map_kept() {
        let mut m = OccupancyMapper::growing(one_per_pixel());
        m.insert_frame(&wall_frame(2.02)).unwrap();
        let before = m.size();
        let mut far = wall_frame(2.02);
        let mount = CameraMount {
            position: Vec3::new(0.0, 0.0, 1.2),
        };
        // A pose gone wrong 500 m off: growing to it would be 10 000 cells on a side.
        far.frames = CameraFrames::new(Pose2::new(500.0, 0.0, 0.0), &mount, 0.0, 0.0);
        let err = m.insert_frame(&far).unwrap_err();
        assert!(
            matches!(err, MappingError::Extent { max_m, .. } if max_m == 200.0),
            "{err}"
        );
        assert!(err.to_string().contains("beyond 200 m"), "{err}");
        assert_eq!(m.size(), before);
        assert_eq!(state_at(&m.to_grid(), 2.025, 0.0), CellState::Occupied);
    }

    #[test]
    fn a_column_clears_only_up_to_its_nearest_obstacle() {
        // Rows 0.245 rad apart: row 5 looks 0.375 down at a table edge 0.75 m up, rows 6
        // and 7 below it reach the floor under the table, farther away; the rows above
        // see nothing.
        let mut f = wall_frame(2.0);
        f.intrinsics.fy = 4.0;
        let map_from_optical = f.frames.map_from_optical();
        let camera = map_from_optical.translation;
        let mut table_m = 0.0;
        for v in 0..8 {
            for u in 0..64 {
                let ray = Vec3::new((u as f32 - 31.5) / 50.0, (v as f32 - 3.5) / 4.0, 1.0);
                let dir = map_from_optical.transform_vector(ray);
                let d = match v {
                    5 => (camera.z - 0.75) / -dir.z,
                    6 | 7 => camera.z / -dir.z,
                    _ => f32::NAN,
                };
                f.depth_m[v * 64 + u] = d;
                if v == 5 && u == 32 {
                    table_m = (dir * d).truncate().length();
                }
            }
        }
        let mut m = OccupancyMapper::growing(one_per_pixel());
        m.insert_frame(&f).unwrap();
        let g = m.to_grid();
        assert!((1.1..1.3).contains(&table_m), "{table_m}");
        assert_eq!(state_at(&g, 0.6, 0.0), CellState::Free);
        assert_eq!(
            state_at(&g, table_m, 0.0),
            CellState::Occupied,
            "the table edge"
        );
        // Row 6 reaches the floor at 1.9 m and row 7 at 1.4 m, beyond the edge.
        for x in [1.5, 1.8] {
            assert_eq!(
                state_at(&g, x, 0.0),
                CellState::Unknown,
                "under the table at {x}"
            );
        }
    }

    #[test]
    fn a_fixed_extent_cuts_rays_and_counts_the_cells_outside() {
        let mut m =
            OccupancyMapper::with_extent(one_per_pixel(), Vec2::new(-1.0, -1.0), Vec2::splat(1.0));
        let u = m.insert_frame(&wall_frame(2.02)).unwrap();
        assert!(u.outside_grid > 0);
        let g = m.to_grid();
        assert_eq!((g.width, g.height), (41, 41));
        assert_eq!(state_at(&g, 0.5, 0.0), CellState::Free);
        assert!(!g.cells.contains(&CellState::Occupied));
    }

    #[test]
    fn a_bad_frame_is_refused_naming_the_field() {
        let mut m = OccupancyMapper::growing(MappingConfig::default());
        let mut f = wall_frame(2.0);
        f.depth_m.pop();
        let e = m.insert_frame(&f).unwrap_err();
        assert!(e.to_string().starts_with("depth_m: 511 values"), "{e}");
        let mut f = wall_frame(2.0);
        f.intrinsics.fx = 0.0;
        assert!(
            m.insert_frame(&f)
                .unwrap_err()
                .to_string()
                .starts_with("intrinsics")
        );
        // A camera 1e9 m from where the map began.
        m.insert_frame(&wall_frame(2.0)).unwrap();
        let mut f = wall_frame(2.0);
        f.frames.map_from_camera_link.translation.x = 1e9;
        let r = m.insert_frame(&f);
        assert!(matches!(r, Err(MappingError::Extent { .. })), "{r:?}");
    }

    #[test]
    fn traced_cells_are_connected_and_end_at_the_end() {
        let mut cells = Vec::new();
        trace_cells(Vec2::new(0.5, 0.5), Vec2::new(7.3, 2.9), |c| cells.push(c));
        assert_eq!(cells[0], IVec2::new(0, 0));
        assert_eq!(*cells.last().unwrap(), IVec2::new(7, 2));
        assert_eq!(cells.len(), 7 + 2 + 1);
        for w in cells.windows(2) {
            assert_eq!((w[1] - w[0]).abs().element_sum(), 1, "{cells:?}");
        }
        let mut cells = Vec::new();
        trace_cells(Vec2::new(3.5, 3.5), Vec2::new(3.2, 3.9), |c| cells.push(c));
        assert_eq!(cells, vec![IVec2::new(3, 3)]);
        let mut cells = Vec::new();
        trace_cells(Vec2::new(3.5, 3.5), Vec2::new(-1.5, 3.5), |c| cells.push(c));
        assert_eq!(cells.len(), 6);
        assert_eq!(cells[5], IVec2::new(-2, 3));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_poses_and_depth_never_panic(
            x in -60.0f32..60.0,
            y in -60.0f32..60.0,
            yaw in -7.0f32..7.0,
            pan in -3.2f32..3.2,
            tilt in -1.6f32..1.6,
            w in 1u32..24,
            h in 1u32..24,
            stride in 0usize..5,
            depth in proptest::collection::vec(
                prop_oneof![
                    Just(f32::NAN), Just(f32::INFINITY), Just(0.0f32), Just(-1.0f32),
                    Just(1e9f32), 0.01f32..20.0
                ],
                1..600,
            ),
        ) {
            let config = MappingConfig { pixel_stride: stride, ..MappingConfig::default() };
            let mut m = OccupancyMapper::growing(config);
            let k = CameraIntrinsics::zed2_like(w, h);
            let n = (w * h) as usize;
            let frame = RgbdFrame {
                stamp_s: 0.0,
                intrinsics: k,
                frames: CameraFrames::new(Pose2::new(x, y, yaw), &CameraMount::default(), pan, tilt),
                rgb: Vec::new(),
                depth_m: depth.iter().copied().cycle().take(n).collect(),
            };
            for _ in 0..2 {
                let u = m.insert_frame(&frame).unwrap();
                prop_assert_eq!(u.rays + u.invalid_depth, (w as usize).div_ceil(stride.max(1)) as u32 * (h as usize).div_ceil(stride.max(1)) as u32);
            }
            let g = m.to_grid();
            prop_assert_eq!(g.cells.len(), g.width * g.height);
        }
    }

    #[test]
    fn the_footprint_is_marked_free_and_a_bad_one_refused() {
        let mut m = OccupancyMapper::growing(MappingConfig::default());
        // The chair at (1, 2) facing +y: 1.1 m along y, 0.7 m along x.
        let pose = Pose2::new(1.0, 2.0, std::f32::consts::FRAC_PI_2);
        m.mark_footprint_free(pose, 1.1, 0.7).unwrap();
        let g = m.to_grid();
        let at = |x: f32, y: f32| {
            let (i, j) = g.cell_of(Vec2::new(x, y)).unwrap();
            g.get(i, j)
        };
        assert_eq!(at(1.0, 2.0), CellState::Free);
        assert_eq!(at(1.0, 2.5), CellState::Free, "along its length");
        assert_eq!(at(1.3, 2.0), CellState::Free, "across its width");
        assert_eq!(at(1.45, 2.0), CellState::Unknown, "beside it: not touched");
        assert_eq!(at(1.0, 2.65), CellState::Unknown, "beyond its front");
        // A disc round it (the floor it turns in) reaches beside it too, but leaves what
        // was seen there: a jamb at (1.0, 1.4), a hint of one at (0.5, 2.0).
        let (i, j) = g.cell_of(Vec2::new(1.0, 1.4)).unwrap();
        m.log_odds[j * m.width + i] = m.config.occupied_log_odds;
        let (i, j) = g.cell_of(Vec2::new(0.5, 2.0)).unwrap();
        m.log_odds[j * m.width + i] = 0.1;
        m.mark_free_disc(Vec2::new(1.0, 2.0), 0.65).unwrap();
        let g = m.to_grid();
        let at = |x: f32, y: f32| {
            let (i, j) = g.cell_of(Vec2::new(x, y)).unwrap();
            g.get(i, j)
        };
        assert_eq!(at(1.5, 2.0), CellState::Free);
        assert_eq!(at(1.0, 1.4), CellState::Occupied, "seen: kept");
        assert!(m.log_odds[j * m.width + i] > 0.0, "a hint kept too");
        // The chair standing on it is proof enough that it is free.
        m.mark_footprint_free(Pose2::new(1.0, 1.6, 0.0), 1.1, 0.7)
            .unwrap();
        assert_eq!(
            {
                let g = m.to_grid();
                let (i, j) = g.cell_of(Vec2::new(1.0, 1.4)).unwrap();
                g.get(i, j)
            },
            CellState::Free
        );
        assert!(m.mark_free_disc(Vec2::ZERO, f32::NAN).is_err());
        assert!(
            m.mark_footprint_free(Pose2::new(f32::NAN, 0.0, 0.0), 1.1, 0.7)
                .is_err()
        );
    }
}
