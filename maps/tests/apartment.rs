//! End to end: a synthetic three-room apartment (4 x 4, 3 x 5 and 5 x 3 m rooms, 0.9 m
//! doors, furniture) is segmented and scored against its true rooms, on the true grid and
//! on a robot-like map of it.

use garvey_core::ecs::{CellState, Doorway, OccupancyGrid, RoomGraph, RoomId, RoomRegion};
use garvey_maps::robot_map::{RobotMapDefects, degrade};
use garvey_maps::score::{SegmentationScore, score};
use garvey_maps::{SegmentConfig, segment};
use glam::Vec2;

const RES: f32 = 0.05;
/// Rooms `[x0, y0, x1, y1]`, metres: A 4 x 4, B 3 x 5, C 5 x 3, 0.1 m walls.
const ROOMS: [[f32; 4]; 3] = [
    [0.2, 1.2, 4.2, 5.2],
    [4.3, 0.2, 7.3, 5.2],
    [1.5, 5.3, 6.5, 8.3],
];
/// Door openings through the walls: A-B, A-C, B-C, each 0.9 m.
const DOORS: [[f32; 4]; 3] = [
    [4.1, 2.5, 4.4, 3.4],
    [2.0, 5.1, 2.9, 5.4],
    [4.5, 5.1, 5.4, 5.4],
];
const DOOR_ROOMS: [(u16, u16); 3] = [(0, 1), (0, 2), (1, 2)];
/// A free-standing table in A, a wardrobe in A's corner, a shelf and a wardrobe against
/// B's walls, a sofa and a side table against C's top wall.
const FURNITURE: [[f32; 4]; 6] = [
    [1.8, 2.8, 2.6, 3.6],
    [3.6, 4.0, 4.2, 5.2],
    [4.3, 0.2, 4.7, 1.8],
    [6.7, 0.2, 7.3, 1.7],
    [2.5, 7.5, 4.5, 8.3],
    [5.9, 7.7, 6.5, 8.3],
];

fn fill(g: &mut OccupancyGrid, r: [f32; 4], state: CellState) {
    for y in 0..g.height {
        for x in 0..g.width {
            let c = g.center_of(x, y);
            if c.x > r[0] && c.x < r[2] && c.y > r[1] && c.y < r[3] {
                g.set(x, y, state);
            }
        }
    }
}

/// Unknown around the building, walls occupied, rooms and doors free, furniture occupied.
fn apartment() -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(Vec2::new(-0.5, -0.5), RES, 170, 190, CellState::Unknown);
    fill(&mut g, [0.0, 0.0, 7.5, 8.5], CellState::Occupied);
    ROOMS
        .iter()
        .chain(&DOORS)
        .for_each(|r| fill(&mut g, *r, CellState::Free));
    FURNITURE
        .iter()
        .for_each(|r| fill(&mut g, *r, CellState::Occupied));
    g
}

fn truth() -> RoomGraph {
    let rect = |id: usize| {
        let [x0, y0, x1, y1] = ROOMS[id];
        let v = Vec2::new;
        RoomRegion {
            id: RoomId(id as u16),
            polygon: vec![v(x0, y0), v(x1, y0), v(x1, y1), v(x0, y1)],
        }
    };
    let door = |k: usize| {
        let [x0, y0, x1, y1] = DOORS[k];
        Doorway {
            a: RoomId(DOOR_ROOMS[k].0),
            b: RoomId(DOOR_ROOMS[k].1),
            center: Vec2::new(x0 + x1, y0 + y1) / 2.0,
            width_m: 0.9,
        }
    };
    RoomGraph {
        rooms: (0..3).map(rect).collect(),
        doorways: (0..3).map(door).collect(),
        floor_only: false,
    }
}

fn check(s: &SegmentationScore, what: &str) {
    assert!(s.area_correct >= 0.9, "{what}: {s:?}");
    assert_eq!(s.doorway_recall, 1.0, "{what}: {s:?}");
    assert_eq!(s.split_or_merged, 0.0, "{what}: {s:?}");
    assert_eq!(s.found_rooms, 3, "{what}: {s:?}");
}

#[test]
fn the_true_apartment_segments_into_its_rooms() {
    let grid = apartment();
    let found = segment(&grid, &SegmentConfig::default());
    let s = score(&found, &grid, &truth());
    check(&s, "true grid");
    for d in &found.graph.doorways {
        assert!((0.7..=1.1).contains(&d.width_m), "{d:?}");
    }
}

#[test]
fn a_robot_map_of_it_segments_into_its_rooms() {
    let grid = apartment();
    let defects = RobotMapDefects {
        noise_cells: 0.1,
        missing: 0.01,
        missing_blob_radius_m: 0.15,
        ..Default::default()
    };
    for seed in 0..3 {
        let robot = degrade(&grid, &truth().doorways, &defects, seed);
        let found = segment(&robot, &SegmentConfig::default());
        check(
            &score(&found, &grid, &truth()),
            &format!("degraded, seed {seed}"),
        );
    }
}
