//! How well each part of each room's floor has been seen: per coarse cell, the best
//! detection probability any frame so far achieved for a target lying there.
//!
//! This is the negative evidence for the part of the target belief that is not on a
//! known surface (the floor, or surfaces not yet discovered), and it tells the viewpoint
//! selector which directions still show something new.

use crate::detection_model::{CameraView, DetectionModel};
use crate::ecs::{CellState, FloorMap, RoomId};
use glam::{Vec2, Vec3};

/// Per-cell best detection probability over a room-labelled floor grid.
#[derive(Debug, Clone)]
pub struct CoverageGrid {
    /// Map coordinates of the corner of cell (0, 0).
    pub origin: Vec2,
    /// Cell edge, metres.
    pub resolution_m: f32,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// The room of each cell, `None` for walls, furniture and outside.
    room_of: Vec<Option<RoomId>>,
    /// Best detection probability so far.
    best_pd: Vec<f32>,
    /// Free cells per room index (RoomId.0), for coverage fractions.
    cells_per_room: Vec<usize>,
    /// Sum of best_pd per room index.
    pd_sum_per_room: Vec<f32>,
    /// Whether the cell's floor was ever in view (in the image, in range, not occluded):
    /// furniture standing there would have been detected.
    seen: Vec<bool>,
    /// Seen cells per room index.
    seen_per_room: Vec<usize>,
}

/// Range within which furniture is detected for sure, metres (a table is big).
pub const FURNITURE_RANGE_M: f32 = 5.0;

/// Height above the floor at which a target on the floor is evaluated, metres.
const FLOOR_TARGET_Z_M: f32 = 0.03;

impl CoverageGrid {
    /// A grid of `resolution_m` cells over the map; a cell belongs to a room when its
    /// centre is inside the room and the occupancy cell there is free.
    pub fn new(map: &FloorMap, resolution_m: f32) -> Self {
        let g = &map.grid;
        let extent = Vec2::new(g.width as f32, g.height as f32) * g.resolution_m;
        let width = (extent.x / resolution_m).ceil() as usize;
        let height = (extent.y / resolution_m).ceil() as usize;
        let n_rooms = map
            .rooms
            .rooms
            .iter()
            .map(|r| r.id.0 as usize + 1)
            .max()
            .unwrap_or(0);
        let mut room_of = vec![None; width * height];
        let mut cells_per_room = vec![0usize; n_rooms];
        for y in 0..height {
            for x in 0..width {
                let c = g.origin + (Vec2::new(x as f32, y as f32) + 0.5) * resolution_m;
                let free = g
                    .cell_of(c)
                    .is_some_and(|(cx, cy)| g.get(cx, cy) == CellState::Free);
                if !free {
                    continue;
                }
                if let Some(r) = map.rooms.room_at(c) {
                    room_of[y * width + x] = Some(r);
                    cells_per_room[r.0 as usize] += 1;
                }
            }
        }
        Self {
            origin: g.origin,
            resolution_m,
            width,
            height,
            room_of,
            best_pd: vec![0.0; width * height],
            cells_per_room,
            pd_sum_per_room: vec![0.0; n_rooms],
            seen: vec![false; width * height],
            seen_per_room: vec![0; n_rooms],
        }
    }

    /// This coverage carried over to an updated map (a `/map` update, a map that grew):
    /// a grid over the new map whose cells take what the old cell under their centre had
    /// seen, by map point, so the grid may have grown or moved its origin. Cells the old
    /// map did not cover start unseen.
    pub fn carried_over(&self, map: &FloorMap) -> Self {
        let mut next = Self::new(map, self.resolution_m);
        for y in 0..next.height {
            for x in 0..next.width {
                let i = y * next.width + x;
                let p = next.center_of(x, y);
                let (pd, seen) = (self.best_pd_at(p), self.seen_at(p));
                next.best_pd[i] = pd;
                next.seen[i] = seen;
                if let Some(r) = next.room_of[i] {
                    next.pd_sum_per_room[r.0 as usize] += pd;
                    next.seen_per_room[r.0 as usize] += seen as usize;
                }
            }
        }
        next
    }

    /// Centre of a cell, map frame.
    pub fn center_of(&self, x: usize, y: usize) -> Vec2 {
        self.origin + (Vec2::new(x as f32, y as f32) + 0.5) * self.resolution_m
    }

    /// Folds in one frame: every room cell within the model's range whose floor point is
    /// in the image and not occluded gets its best detection probability raised.
    pub fn observe(
        &mut self,
        camera: &CameraView,
        depth_m: Option<&[f32]>,
        model: &DetectionModel,
    ) {
        let cam = camera.position();
        let r = model.max_range_m.max(FURNITURE_RANGE_M);
        let lo = ((Vec2::new(cam.x, cam.y) - Vec2::splat(r) - self.origin) / self.resolution_m)
            .max(Vec2::ZERO);
        let hi = (Vec2::new(cam.x, cam.y) + Vec2::splat(r) - self.origin) / self.resolution_m;
        let (x1, y1) = (
            (hi.x.max(0.0) as usize + 1).min(self.width),
            (hi.y.max(0.0) as usize + 1).min(self.height),
        );
        for y in lo.y as usize..y1 {
            for x in lo.x as usize..x1 {
                let i = y * self.width + x;
                let Some(room) = self.room_of[i] else {
                    continue;
                };
                let p = self.center_of(x, y).extend(FLOOR_TARGET_Z_M);
                if !self.seen[i] {
                    let near = p.distance(cam) <= FURNITURE_RANGE_M;
                    let in_image = camera.project(p).is_some_and(|(uv, _)| camera.in_image(uv));
                    // Furniture stands up from the floor: a point half a metre up counts.
                    let up = p + Vec3::Z * 0.5;
                    let visible = depth_m.map_or(1.0, |d| model.visible_fraction(camera, d, &[up]));
                    if near && in_image && visible > 0.0 {
                        self.seen[i] = true;
                        self.seen_per_room[room.0 as usize] += 1;
                    }
                }
                let visible = match depth_m {
                    Some(d) => model.visible_fraction(camera, d, &[p]),
                    None => 1.0,
                };
                if visible <= 0.0 {
                    continue;
                }
                let pd = model.probability(camera, p, Vec3::Z, visible);
                if pd > self.best_pd[i] {
                    self.pd_sum_per_room[room.0 as usize] += pd - self.best_pd[i];
                    self.best_pd[i] = pd;
                }
            }
        }
    }

    /// Doubts what was seen: every cell's best detection probability is scaled by `keep`
    /// and no floor counts as in view any more (a second search pass after the planner
    /// ran out of worthwhile actions: the detection model is only a model).
    pub fn forget(&mut self, keep: f32) {
        let keep = keep.clamp(0.0, 1.0);
        for v in &mut self.best_pd {
            *v *= keep;
        }
        for v in &mut self.pd_sum_per_room {
            *v *= keep;
        }
        self.seen.fill(false);
        self.seen_per_room.fill(0);
    }

    /// Mean best detection probability over a room's free floor, 0..1.
    pub fn room_coverage(&self, room: RoomId) -> f32 {
        let i = room.0 as usize;
        match self.cells_per_room.get(i) {
            Some(&n) if n > 0 => self.pd_sum_per_room[i] / n as f32,
            _ => 0.0,
        }
    }

    /// Fraction of a room's free floor that has been in view, 0..1.
    pub fn room_seen_fraction(&self, room: RoomId) -> f32 {
        let i = room.0 as usize;
        match self.cells_per_room.get(i) {
            Some(&n) if n > 0 => self.seen_per_room[i] as f32 / n as f32,
            _ => 0.0,
        }
    }

    /// Whether a map point's floor has been in view.
    pub fn seen_at(&self, p: Vec2) -> bool {
        let c = (p - self.origin) / self.resolution_m;
        if c.x < 0.0 || c.y < 0.0 || c.x as usize >= self.width || c.y as usize >= self.height {
            return false;
        }
        self.seen[c.y as usize * self.width + c.x as usize]
    }

    /// Whether a map point is some room's free floor (the cells [`Self::seen_at`] can
    /// ever turn true in).
    pub fn room_floor_at(&self, p: Vec2) -> bool {
        let c = (p - self.origin) / self.resolution_m;
        if c.x < 0.0 || c.y < 0.0 || c.x as usize >= self.width || c.y as usize >= self.height {
            return false;
        }
        self.room_of[c.y as usize * self.width + c.x as usize].is_some()
    }

    /// Best detection probability at a map point so far.
    pub fn best_pd_at(&self, p: Vec2) -> f32 {
        let c = (p - self.origin) / self.resolution_m;
        if c.x < 0.0 || c.y < 0.0 || c.x as usize >= self.width || c.y as usize >= self.height {
            return 0.0;
        }
        self.best_pd[c.y as usize * self.width + c.x as usize]
    }

    /// Cells of a room with their best detection probability so far (for view selection).
    pub fn room_cells(&self, room: RoomId) -> impl Iterator<Item = (Vec2, f32)> + '_ {
        (0..self.width * self.height)
            .filter(move |&i| self.room_of[i] == Some(room))
            .map(move |i| {
                (
                    self.center_of(i % self.width, i / self.width),
                    self.best_pd[i],
                )
            })
    }

    /// Cells of a room with whether each has been in view.
    pub fn room_cells_seen(&self, room: RoomId) -> impl Iterator<Item = (Vec2, bool)> + '_ {
        (0..self.width * self.height)
            .filter(move |&i| self.room_of[i] == Some(room))
            .map(move |i| (self.center_of(i % self.width, i / self.width), self.seen[i]))
    }

    /// Every room cell with its room and best detection probability.
    pub fn cells(&self) -> impl Iterator<Item = (Vec2, RoomId, f32)> + '_ {
        (0..self.width * self.height).filter_map(move |i| {
            self.room_of[i].map(|r| {
                (
                    self.center_of(i % self.width, i / self.width),
                    r,
                    self.best_pd[i],
                )
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::CameraIntrinsics;
    use crate::frames::{CameraFrames, CameraMount, Pose2};
    use crate::testing::two_room_map;

    /// A 320x240 camera at (2, 2) in room 0, facing +x, tilted down 0.6 rad.
    fn camera_in_room_0() -> CameraView {
        CameraView {
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            map_from_optical: CameraFrames::new(
                Pose2::new(2.0, 2.0, 0.0),
                &CameraMount::default(),
                0.0,
                -0.6,
            )
            .map_from_optical(),
        }
    }

    #[test]
    fn looking_covers_the_room_in_view_only() {
        let map = two_room_map();
        let mut cov = CoverageGrid::new(&map, 0.2);
        let model = DetectionModel::default();
        let cam = camera_in_room_0();
        assert_eq!(cov.room_coverage(RoomId(0)), 0.0);
        cov.observe(&cam, None, &model);
        let c0 = cov.room_coverage(RoomId(0));
        assert!(c0 > 0.05, "{c0}");
        // Behind the camera is not seen.
        assert_eq!(cov.best_pd_at(Vec2::new(0.5, 2.0)), 0.0);
        let seen = cov.room_seen_fraction(RoomId(0));
        assert!(
            seen > c0,
            "furniture-sized things are seen further: {seen} vs {c0}"
        );
        assert!(!cov.seen_at(Vec2::new(0.5, 2.0)), "behind the camera");
        // Looking again from the same place changes nothing.
        cov.observe(&cam, None, &model);
        assert!((cov.room_coverage(RoomId(0)) - c0).abs() < 1e-6);
    }

    #[test]
    fn coverage_carries_over_to_a_map_that_grew_by_map_point() {
        let map = two_room_map();
        let mut cov = CoverageGrid::new(&map, 0.2);
        let cam = camera_in_room_0();
        cov.observe(&cam, None, &DetectionModel::default());
        // The same rooms on a grid that grew 1 m to the west (its origin moved).
        let mut grown = map.clone();
        let g = &map.grid;
        let mut grid = crate::ecs::OccupancyGrid::filled(
            g.origin - Vec2::new(1.0, 0.0),
            g.resolution_m,
            g.width + 20,
            g.height,
            CellState::Unknown,
        );
        for y in 0..g.height {
            for x in 0..g.width {
                grid.set(x + 20, y, g.get(x, y));
            }
        }
        grown.grid = grid;
        let next = cov.carried_over(&grown);
        assert_eq!(next.origin, grown.grid.origin);
        for room in [RoomId(0), RoomId(1)] {
            let (a, b) = (cov.room_coverage(room), next.room_coverage(room));
            assert!((a - b).abs() < 0.02, "room {room:?}: {a} then {b}");
            let (a, b) = (cov.room_seen_fraction(room), next.room_seen_fraction(room));
            assert!((a - b).abs() < 0.02, "room {room:?} seen: {a} then {b}");
        }
        assert!(next.room_coverage(RoomId(0)) > 0.05);
        assert_eq!(
            next.best_pd_at(Vec2::new(-0.5, 2.0)),
            0.0,
            "new floor: unseen"
        );
    }
}
