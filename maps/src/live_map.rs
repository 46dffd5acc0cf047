//! A floor map built while the robot drives, for a robot that was given none: each depth
//! frame folded into an [`OccupancyMapper`], the floor round the chair counted free (the
//! camera never sees its own footprint, and a map that leaves the chair in unknown space
//! has no route out), and every so often the map so far cut into rooms whose ids stay
//! those of the rooms they overlap most in the last cut ([`crate::stable::relabel`]).
//!
//! The ROS 2 bridge (`map_from_depth`) and the simulator (`map = "depth"`) both build
//! their maps with it; the bridge segments off its main loop, the simulator in step, so
//! that its runs stay deterministic.

use crate::mapping::{MappingConfig, MappingError, OccupancyMapper};
use crate::{SegmentConfig, Segmentation, segment, stable};
use garvey_core::ecs::{CellState, FloorMap, OccupancyGrid, RgbdFrame};
use garvey_core::frames::Pose2;
use glam::Vec2;

/// The floor within this of the chair's centre counts as free, metres: the disc its
/// 1.1 x 0.7 m rectangle turns in (half its diagonal). The camera does not see the floor
/// just in front of the chair (below the image's lower edge), so with the rectangle alone
/// no route left the start of a map built from depth, and the chair could not turn where
/// it stood (tried: on training seeds 100001-100030 the search then waited for a
/// reachable room for the whole budget). Only cells not seen occupied are marked: when
/// the disc erased what the camera had seen, the chair turned into a door jamb beside it
/// (training seed 100002).
pub const FOOTPRINT_FREE_RADIUS_M: f32 = 0.65;

/// The map being built and when it was last handed over.
#[derive(Debug, Clone)]
pub struct LiveMap {
    mapper: OccupancyMapper,
    /// Stamp of the last frame folded in.
    last_frame_s: Option<f64>,
    /// When the map was last handed over (for segmenting), mission seconds.
    last_handed_s: Option<f64>,
    /// How often the map is handed over, seconds.
    every_s: f64,
}

impl LiveMap {
    /// An empty map, handed over every `every_s` seconds once it holds a frame.
    pub fn new(config: MappingConfig, every_s: f64) -> Self {
        Self {
            mapper: OccupancyMapper::growing(config),
            last_frame_s: None,
            last_handed_s: None,
            every_s,
        }
    }

    /// Folds in a frame not folded before, with the chair at `robot`. Returns whether it
    /// was new; a frame the mapper refuses (bad intrinsics, a pose gone wrong) is an error
    /// and changes nothing else.
    pub fn fold(&mut self, frame: &RgbdFrame, robot: Option<Pose2>) -> Result<bool, MappingError> {
        if self.last_frame_s == Some(frame.stamp_s) {
            return Ok(false);
        }
        self.last_frame_s = Some(frame.stamp_s);
        self.mapper.insert_frame(frame)?;
        if let Some(p) = robot {
            self.mapper
                .mark_free_disc(Vec2::new(p.x, p.y), FOOTPRINT_FREE_RADIUS_M)?;
        }
        Ok(true)
    }

    /// The map so far, when it is due to be handed over at `now_s` (a frame is in, and
    /// `every_s` has passed since the last time); it then counts as handed over.
    pub fn take_due(&mut self, now_s: f64) -> Option<OccupancyGrid> {
        let due = self.last_frame_s.is_some()
            && self.last_handed_s.is_none_or(|t| now_s - t >= self.every_s);
        due.then(|| {
            self.last_handed_s = Some(now_s);
            self.mapper.to_grid()
        })
    }
}

/// `grid` cut into rooms, their ids kept from `previous` (the last cut) where they overlap:
/// the floor map and the segmentation the next cut keeps its ids from. An error when the
/// grid has no free cell or no room.
pub fn segment_after(
    grid: OccupancyGrid,
    config: &SegmentConfig,
    previous: Option<&Segmentation>,
    source: &str,
) -> Result<(FloorMap, Segmentation), String> {
    if !grid.cells.contains(&CellState::Free) {
        return Err(format!(
            "{source}: the map has no free cell, so the chair has nowhere to drive"
        ));
    }
    let next = segment(&grid, config);
    let next = match previous {
        Some(p) => stable::relabel(p, next),
        None => next,
    };
    if next.graph.rooms.is_empty() {
        return Err(format!(
            "{source}: no room found in its free space (is the map all unknown?)"
        ));
    }
    Ok((next.floor_map(grid), next))
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount};

    /// A frame of a wall `depth` ahead everywhere, the chair at `x` facing +x.
    fn frame(stamp_s: f64, x: f32, depth: f32) -> RgbdFrame {
        let k = CameraIntrinsics::zed2_like(160, 120);
        RgbdFrame {
            stamp_s,
            intrinsics: k,
            frames: CameraFrames::new(Pose2::new(x, 0.0, 0.0), &CameraMount::default(), 0.0, 0.0),
            rgb: Vec::new(),
            depth_m: vec![depth; 160 * 120],
        }
    }

    #[test]
    fn frames_fold_in_once_and_the_map_is_handed_over_every_so_often() {
        let mut live = LiveMap::new(MappingConfig::default(), 2.0);
        assert!(live.take_due(0.0).is_none(), "no frame yet");
        assert!(
            live.fold(&frame(0.0, 0.0, 2.0), Some(Pose2::new(0.0, 0.0, 0.0)))
                .unwrap()
        );
        assert!(
            !live
                .fold(&frame(0.0, 0.0, 2.0), Some(Pose2::new(0.0, 0.0, 0.0)))
                .unwrap(),
            "seen"
        );
        let grid = live.take_due(0.0).expect("due with its first frame");
        assert!(live.take_due(1.0).is_none());
        assert!(live.take_due(2.0).is_some());
        let at = |g: &OccupancyGrid, x: f32| g.cell_of(Vec2::new(x, 0.0)).map(|(i, j)| g.get(i, j));
        assert_eq!(at(&grid, 0.0), Some(CellState::Free), "under the chair");
        assert_eq!(at(&grid, 1.0), Some(CellState::Free), "before the wall");
        let (map, seg) = segment_after(grid, &SegmentConfig::default(), None, "test").unwrap();
        assert!(!map.rooms.rooms.is_empty());
        // The chair drives on: the next cut keeps the first room's id where they overlap.
        live.fold(&frame(1.0, 1.0, 2.0), Some(Pose2::new(1.0, 0.0, 0.0)))
            .unwrap();
        let (next, _) = segment_after(
            live.take_due(4.0).unwrap(),
            &SegmentConfig::default(),
            Some(&seg),
            "test",
        )
        .unwrap();
        assert_eq!(
            next.rooms.room_at(Vec2::new(0.5, 0.0)),
            map.rooms.room_at(Vec2::new(0.5, 0.0))
        );
        let blank = OccupancyGrid::filled(Vec2::ZERO, 0.05, 10, 10, CellState::Unknown);
        assert!(
            segment_after(blank, &SegmentConfig::default(), None, "x")
                .unwrap_err()
                .contains("no free cell")
        );
    }
}
