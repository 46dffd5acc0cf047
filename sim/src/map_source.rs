//! The floor map the simulator hands the robot: the map a robot would have (`map =
//! "robot"`: the building rasterised, walls and furniture occupied, with SLAM-like
//! defects), in which garvey finds its own rooms and doorways (garvey-maps'
//! segmentation), as it must on the real chair; or the generator's own plan, exact rooms
//! and doorways (`map = "truth"`), named as "simulator truth" in reports.
//!
//! The default is `robot`: scenarios and suites find their own rooms, as on the chair, and
//! `truth` is the ablation (figures for both in docs/DESIGN.md, "Maps and rooms").

use crate::world::SimWorld;
use garvey_core::ecs::{FloorMap, MapOrigin, OccupancyGrid};
use garvey_maps::holes::{MAX_HOLE_M2, fill_small_holes};
use garvey_maps::robot_map::{RobotMapDefects, degrade};
use garvey_maps::{SegmentConfig, segment};
use serde::{Deserialize, Serialize};

/// Where the robot's floor map comes from (`[plugins.world] map`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSource {
    /// The map a robot would have after SLAM, with `map_defects`; rooms and doorways are
    /// segmented from it (`rooms`). The default.
    #[default]
    Robot,
    /// The generator's plan: its walls, room rectangles and doorways, exact: an ablation,
    /// like the oracle detector.
    Truth,
    /// No map at all: garvey builds one from the camera's depth as the chair drives
    /// (`garvey_maps::live_map`), and cuts it into rooms again every 2 s.
    Depth,
}

impl MapSource {
    /// Its name in settings (`robot`, `truth`).
    pub fn name(self) -> &'static str {
        match self {
            MapSource::Robot => "robot",
            MapSource::Truth => "truth",
            MapSource::Depth => "depth",
        }
    }

    /// How reports name it.
    pub fn describe(self) -> &'static str {
        match self {
            MapSource::Robot => "robot map, rooms segmented by garvey",
            MapSource::Truth => "simulator truth",
            MapSource::Depth => "a map built from depth by garvey, rooms segmented by garvey",
        }
    }

    /// The [`MapOrigin`] reports show.
    pub fn origin(self) -> MapOrigin {
        MapOrigin {
            description: self.describe().into(),
            simulator_truth: self == MapSource::Truth,
            grows: self == MapSource::Depth,
        }
    }
}

/// The defects of the default robot map: obstacle edges a little ragged (5 % of the free
/// cells along walls and furniture read occupied) and a few small patches never seen;
/// doors open. `map_defects` in a mission's world settings replaces them.
pub fn default_defects() -> RobotMapDefects {
    RobotMapDefects {
        noise_cells: 0.05,
        missing: 0.002,
        missing_blob_radius_m: 0.1,
        ..RobotMapDefects::default()
    }
}

/// The robot's floor map of `world` at `resolution_m`: the generator's plan for
/// [`MapSource::Truth`], the rasterised building with `defects` (seeded by `seed`) and the
/// rooms [`segment`] finds in it for [`MapSource::Robot`]; none for [`MapSource::Depth`],
/// whose map the robot builds as it drives.
pub fn robot_floor_map(
    world: &SimWorld,
    source: MapSource,
    defects: &RobotMapDefects,
    rooms: &SegmentConfig,
    resolution_m: f32,
    seed: u64,
) -> Option<FloorMap> {
    floor_map_from_plan(world.floor_map(resolution_m), source, defects, rooms, seed)
}

/// [`robot_floor_map`] from the plan already rasterised (`world.floor_map`), for callers
/// that keep the plan too (the kinematic world counts collisions on it).
pub fn floor_map_from_plan(
    plan: FloorMap,
    source: MapSource,
    defects: &RobotMapDefects,
    rooms: &SegmentConfig,
    seed: u64,
) -> Option<FloorMap> {
    match source {
        MapSource::Truth => Some(plan),
        MapSource::Robot => {
            let mut grid = robot_grid(&plan, defects, seed);
            fill_small_holes(&mut grid, MAX_HOLE_M2);
            Some(segment(&grid, rooms).floor_map(grid))
        }
        MapSource::Depth => None,
    }
}

/// The grid a robot's SLAM would have made of `plan`: its walls and furniture with
/// `defects`, seeded by `seed`.
pub fn robot_grid(plan: &FloorMap, defects: &RobotMapDefects, seed: u64) -> OccupancyGrid {
    degrade(&plan.grid, &plan.rooms.doorways, defects, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{BuildingSpec, generate};
    use garvey_core::mission::BuildingKind;
    use garvey_core::taxonomy::Taxonomy;

    #[test]
    fn truth_is_the_generators_plan_and_robot_rooms_are_segmented() {
        let world = generate(
            &BuildingSpec::new(BuildingKind::Apartment, 100_003),
            &Taxonomy::embedded(),
        )
        .unwrap();
        let plan = world.floor_map(0.05);
        let defects = default_defects();
        let rooms = SegmentConfig::default();
        let truth = robot_floor_map(&world, MapSource::Truth, &defects, &rooms, 0.05, 1).unwrap();
        assert_eq!(truth, plan);
        let robot = robot_floor_map(&world, MapSource::Robot, &defects, &rooms, 0.05, 1).unwrap();
        assert_ne!(robot.grid, plan.grid, "the robot's map has defects");
        let (found, real) = (robot.rooms.rooms.len(), plan.rooms.rooms.len());
        assert!(
            found + 1 >= real && found <= real + 1,
            "{found} rooms of {real}"
        );
        assert!(MapSource::Truth.origin().simulator_truth);
        assert!(!MapSource::Robot.origin().simulator_truth);
        assert!(robot_floor_map(&world, MapSource::Depth, &defects, &rooms, 0.05, 1).is_none());
        assert_eq!(
            Some(robot),
            robot_floor_map(&world, MapSource::Robot, &defects, &rooms, 0.05, 1),
            "seeded: the same map every run"
        );
    }
}
