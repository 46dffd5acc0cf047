//! The live obstacle layer: what the depth camera sees that the static map lacks (a
//! moved chair, a box on the floor, a person), as Nav2's costmap obstacle layer keeps it
//! beside the static layer.
//!
//! - **Marking.** A depth pixel whose point lies at a height the chair can hit
//!   (0.12-1.35 m), within range, marks its cell with the time and the point's height,
//!   unless the static map already holds an obstacle there or the cell lies under the
//!   chair.
//! - **Clearing.** A marked cell is cleared when the camera sees through it: the point
//!   that marked it last projects into the image, and the depth there lies beyond it. Projecting marks into the image instead of tracing rays
//!   through the grid gives the same answer for what is in view, and leaves alone a
//!   table whose top was seen while the rays below it reached the floor.
//! - **Decay.** A mark not seen again for `decay_s` is forgotten, whatever the camera
//!   looked at meanwhile (a person who walked out of view).
//!
//! The layer is pure data: the navigation plugin feeds it frames and hands its cells to
//! the grids the footprint guard and the route planner use ([`NavGrid::set_live_obstacles`]).

use crate::nav_grid::{Cell, NavGrid};
use garvey_core::ecs::RgbdFrame;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Settings of the layer (`[plugins.navigation] live_obstacles`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleLayerConfig {
    /// A mark not seen again for this long is forgotten, seconds.
    pub decay_s: f32,
    /// Every n-th pixel each way is looked at.
    pub pixel_stride: usize,
    /// Depth beyond this marks nothing, metres (stereo depth grows noisy).
    pub max_range_m: f32,
    /// Lowest point height that is an obstacle, metres (below: the floor, a rug).
    pub min_height_m: f32,
    /// Highest point height that is an obstacle, metres (the chair and its rider).
    pub max_height_m: f32,
    /// Nothing is marked this close to the chair's centre, metres (its own footrests and
    /// the rider's feet in view).
    pub robot_radius_m: f32,
    /// Points this close to an obstacle of the static map belong to it, metres.
    pub map_margin_m: f32,
    /// A mark is cleared when the depth at its pixel lies this far beyond it, metres.
    pub see_through_m: f32,
}

impl Default for ObstacleLayerConfig {
    fn default() -> Self {
        Self {
            decay_s: 10.0,
            pixel_stride: 6,
            max_range_m: 3.0,
            min_height_m: 0.12,
            max_height_m: 1.35,
            robot_radius_m: 0.75,
            map_margin_m: 0.1,
            see_through_m: 0.2,
        }
    }
}

impl ObstacleLayerConfig {
    /// The first setting that is out of range, as (field, why).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        for (field, v) in [
            ("decay_s", self.decay_s),
            ("max_range_m", self.max_range_m),
            ("see_through_m", self.see_through_m),
        ] {
            if !positive(v) {
                return Err((field, format!("must be positive, got {v}")));
            }
        }
        if self.pixel_stride == 0 || self.pixel_stride > 64 {
            return Err((
                "pixel_stride",
                format!("must be within 1..64, got {}", self.pixel_stride),
            ));
        }
        if !(self.min_height_m.is_finite()
            && self.max_height_m.is_finite()
            && self.min_height_m >= 0.0
            && self.min_height_m < self.max_height_m)
        {
            return Err((
                "min_height_m",
                format!(
                    "must be 0 or more and below max_height_m, got {} and {}",
                    self.min_height_m, self.max_height_m
                ),
            ));
        }
        for (field, v) in [
            ("robot_radius_m", self.robot_radius_m),
            ("map_margin_m", self.map_margin_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((field, format!("must be 0 or more, got {v}")));
            }
        }
        Ok(())
    }
}

/// One marked cell.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mark {
    /// When it was last seen, mission seconds.
    seen_s: f64,
    /// The point that marked it last, map metres: a point on the obstacle's surface, so
    /// that seen again it projects onto the obstacle, not past its edge.
    at: Vec3,
}

/// What one update did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LayerUpdate {
    /// Cells marked that were not before.
    pub marked: usize,
    /// Cells the camera saw through.
    pub cleared: usize,
    /// Cells forgotten for age.
    pub decayed: usize,
}

impl LayerUpdate {
    /// Whether the set of cells changed.
    pub fn changed(&self) -> bool {
        self.marked + self.cleared + self.decayed > 0
    }
}

/// The layer, on the cells of the grid it was made for.
#[derive(Debug, Clone)]
pub struct ObstacleLayer {
    config: ObstacleLayerConfig,
    origin: Vec2,
    resolution_m: f32,
    width: usize,
    height: usize,
    /// Cells within `map_margin_m` of an obstacle of the static map.
    near_map: Vec<bool>,
    marks: BTreeMap<usize, Mark>,
}

impl ObstacleLayer {
    /// An empty layer over `nav`'s cells; `nav` is taken as the static map.
    pub fn new(nav: &NavGrid, config: ObstacleLayerConfig) -> Self {
        let mut near_map = vec![false; nav.width * nav.height];
        for y in 0..nav.height {
            for x in 0..nav.width {
                near_map[y * nav.width + x] = nav.obstacle_distance((x, y)) < config.map_margin_m;
            }
        }
        Self {
            config,
            origin: nav.origin,
            resolution_m: nav.resolution_m,
            width: nav.width,
            height: nav.height,
            near_map,
            marks: BTreeMap::new(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &ObstacleLayerConfig {
        &self.config
    }

    /// The marked cells, in index order.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.marks.keys().map(|i| (i % self.width, i / self.width))
    }

    /// The centres of the marked cells, map metres.
    pub fn points(&self) -> Vec<Vec2> {
        self.cells()
            .map(|(x, y)| self.origin + (Vec2::new(x as f32, y as f32) + 0.5) * self.resolution_m)
            .collect()
    }

    /// How many cells are marked.
    pub fn len(&self) -> usize {
        self.marks.len()
    }

    /// Whether no cell is marked.
    pub fn is_empty(&self) -> bool {
        self.marks.is_empty()
    }

    fn index_of(&self, p: Vec2) -> Option<usize> {
        let c = (p - self.origin) / self.resolution_m;
        (c.x >= 0.0 && c.y >= 0.0 && (c.x as usize) < self.width && (c.y as usize) < self.height)
            .then(|| c.y as usize * self.width + c.x as usize)
    }

    /// Folds one frame in (taken at mission time `now_s`, the chair at `robot`): clears
    /// what the camera sees through, marks what it hits, forgets what is too old. A frame
    /// whose depth does not match its intrinsics, or whose pose is not finite, only ages
    /// the marks.
    pub fn update(&mut self, frame: &RgbdFrame, robot: Vec2, now_s: f64) -> LayerUpdate {
        let mut update = LayerUpdate::default();
        let k = frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let map_from_optical = frame.frames.map_from_optical();
        let usable = frame.depth_m.len() == w * h
            && k.fx.is_finite()
            && k.fy.is_finite()
            && k.fx > 0.0
            && k.fy > 0.0
            && map_from_optical.translation.is_finite()
            && map_from_optical.rotation.is_finite();
        if usable {
            update.cleared = self.clear_seen_through(frame);
            update.marked = self.mark_hits(frame, robot, now_s);
        }
        update.decayed = self.forget_older_than(now_s - self.config.decay_s as f64);
        update
    }

    /// Removes the marks the frame sees through; returns how many.
    fn clear_seen_through(&mut self, frame: &RgbdFrame) -> usize {
        let k = frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let optical_from_map = frame.frames.map_from_optical().inverse();
        let margin = self.config.see_through_m;
        let seen_through: Vec<usize> = self
            .marks
            .iter()
            .filter(|&(_, m)| {
                let q = optical_from_map.transform_point(m.at);
                if q.z <= 0.1 || q.z > self.config.max_range_m {
                    return false;
                }
                // Pixel centres sit at whole coordinates (as the marking pass reads them).
                let u = (k.fx * q.x / q.z + k.cx).round();
                let v = (k.fy * q.y / q.z + k.cy).round();
                if !(u >= 0.0 && v >= 0.0 && (u as usize) < w && (v as usize) < h) {
                    return false;
                }
                let d = frame.depth_m[v as usize * w + u as usize];
                // No depth proves nothing; only depth beyond the mark does.
                d.is_finite() && d > q.z + margin
            })
            .map(|(&i, _)| i)
            .collect();
        for i in &seen_through {
            self.marks.remove(i);
        }
        seen_through.len()
    }

    /// Marks (or refreshes) the cells of the frame's obstacle points; returns how many
    /// were new.
    fn mark_hits(&mut self, frame: &RgbdFrame, robot: Vec2, now_s: f64) -> usize {
        let c = self.config;
        let k = frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let map_from_optical = frame.frames.map_from_optical();
        let mut added = 0;
        for v in (0..h).step_by(c.pixel_stride) {
            for u in (0..w).step_by(c.pixel_stride) {
                let d = frame.depth_m[v * w + u];
                if !(d.is_finite() && d > 0.0 && d <= c.max_range_m) {
                    continue;
                }
                let p = map_from_optical.transform_point(Vec3::new(
                    (u as f32 - k.cx) * d / k.fx,
                    (v as f32 - k.cy) * d / k.fy,
                    d,
                ));
                if !(c.min_height_m..=c.max_height_m).contains(&p.z)
                    || p.truncate().distance(robot) < c.robot_radius_m
                {
                    continue;
                }
                let Some(i) = self.index_of(p.truncate()) else {
                    continue;
                };
                if self.near_map[i] {
                    continue;
                }
                let mark = Mark {
                    seen_s: now_s,
                    at: p,
                };
                if self.marks.insert(i, mark).is_none() {
                    added += 1;
                }
            }
        }
        added
    }

    /// Removes marks last seen before `t_s`; returns how many.
    fn forget_older_than(&mut self, t_s: f64) -> usize {
        let before = self.marks.len();
        self.marks.retain(|_, m| m.seen_s >= t_s);
        before - self.marks.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{CameraIntrinsics, CellState, OccupancyGrid};
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};

    /// A 10 x 10 m free room with walls around it, 5 cm cells.
    fn room() -> NavGrid {
        let mut g = OccupancyGrid::filled(Vec2::ZERO, 0.05, 200, 200, CellState::Free);
        for i in 0..200 {
            for (x, y) in [(i, 0), (i, 199), (0, i), (199, i)] {
                g.set(x, y, CellState::Occupied);
            }
        }
        NavGrid::new(&g, 0.4, false)
    }

    /// A camera at the chair's default mount, the chair at (2, 5) facing +x, and a depth
    /// image where `depth(point)` is the depth of the ray through each pixel.
    fn frame(depth: impl Fn(Vec3, Vec3) -> f32) -> RgbdFrame {
        let k = CameraIntrinsics::zed2_like(160, 120);
        let frames = CameraFrames::new(
            Pose2::new(2.0, 5.0, 0.0),
            &CameraMount::default(),
            0.0,
            -0.3,
        );
        let m = frames.map_from_optical();
        let mut depth_m = Vec::with_capacity(160 * 120);
        for v in 0..120 {
            for u in 0..160 {
                let ray = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
                let origin = m.transform_point(Vec3::ZERO);
                let dir = m.transform_point(ray) - origin;
                depth_m.push(depth(origin, dir));
            }
        }
        RgbdFrame {
            stamp_s: 0.0,
            intrinsics: k,
            frames,
            rgb: Vec::new(),
            depth_m,
        }
    }

    /// Depth of the floor (z = 0) along the ray, or of a box x in 3.5..3.9, y in
    /// 4.6..5.4, 0..0.8 m high, whichever is nearer, when `with_box`.
    fn scene(with_box: bool) -> impl Fn(Vec3, Vec3) -> f32 {
        move |o: Vec3, d: Vec3| {
            let floor = if d.z < 0.0 { -o.z / d.z } else { f32::INFINITY };
            let mut t = floor;
            if with_box && d.x > 0.0 {
                let tb = (3.5 - o.x) / d.x;
                let p = o + d * tb;
                if (4.6..=5.4).contains(&p.y) && (0.0..=0.8).contains(&p.z) {
                    t = t.min(tb);
                }
            }
            // Optical depth is the distance along the optical axis: `d` has z = 1 there.
            t
        }
    }

    #[test]
    fn an_unmapped_box_is_marked_and_cleared_once_the_camera_sees_through_it() {
        let nav = room();
        let mut layer = ObstacleLayer::new(&nav, ObstacleLayerConfig::default());
        let robot = Vec2::new(2.0, 5.0);
        let u = layer.update(&frame(scene(true)), robot, 0.0);
        assert!(u.marked > 0 && layer.len() == u.marked, "{u:?}");
        for p in layer.points() {
            assert!(
                (3.45..=3.6).contains(&p.x) && (4.55..=5.45).contains(&p.y),
                "a mark off the box's face: {p}"
            );
        }
        // Seen again: refreshed, nothing new.
        let again = layer.update(&frame(scene(true)), robot, 1.0);
        assert_eq!((again.marked, again.cleared), (0, 0), "{again:?}");
        // The box is gone: the floor behind it is seen, every mark is cleared.
        let gone = layer.update(&frame(scene(false)), robot, 2.0);
        assert_eq!(gone.cleared, u.marked, "{gone:?}");
        assert!(layer.is_empty());
    }

    #[test]
    fn marks_out_of_view_decay_and_the_static_map_and_the_chair_are_never_marked() {
        let nav = room();
        let cfg = ObstacleLayerConfig {
            decay_s: 5.0,
            ..ObstacleLayerConfig::default()
        };
        let mut layer = ObstacleLayer::new(&nav, cfg);
        let robot = Vec2::new(2.0, 5.0);
        layer.update(&frame(scene(true)), robot, 0.0);
        let n = layer.len();
        assert!(n > 0);
        // No depth at all (a blind frame): nothing is cleared; age alone forgets.
        let blind = frame(|_, _| f32::NAN);
        assert_eq!(layer.update(&blind, robot, 4.0).decayed, 0);
        assert_eq!(layer.update(&blind, robot, 5.5).decayed, n);
        // The chair standing right at the box: nothing within its radius is marked.
        let close = layer.update(&frame(scene(true)), Vec2::new(3.3, 5.0), 6.0);
        assert_eq!(close.marked, 0, "{close:?}");
        // A wall of the static map seen in depth is not marked either.
        let wall = frame(|o: Vec3, d: Vec3| {
            let t = (9.95 - o.x) / d.x;
            if d.x > 0.0 && t < 3.0 {
                t
            } else {
                f32::INFINITY
            }
        });
        let mut far = ObstacleLayer::new(&nav, cfg);
        assert_eq!(far.update(&wall, Vec2::new(7.5, 5.0), 0.0).marked, 0);
    }

    #[test]
    fn a_frame_whose_depth_does_not_fit_its_size_changes_nothing_but_age() {
        let nav = room();
        let mut layer = ObstacleLayer::new(&nav, ObstacleLayerConfig::default());
        let mut f = frame(scene(true));
        f.depth_m.truncate(10);
        assert_eq!(
            layer.update(&f, Vec2::new(2.0, 5.0), 0.0),
            LayerUpdate::default()
        );
        assert!(ObstacleLayerConfig::default().check().is_ok());
        let bad = ObstacleLayerConfig {
            decay_s: f32::NAN,
            ..ObstacleLayerConfig::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "decay_s");
    }
}
