//! Small fixed maps for the tests of every crate that plans or looks on a floor map, so
//! each crate's tests do not draw their own.

use crate::ecs::{CellState, FloorMap, OccupancyGrid, RoomGraph, RoomId, RoomRegion};
use glam::Vec2;

/// Two 4 x 4 m rooms side by side, a wall at x = 4 with a 0.9 m doorway at y 1.5..2.4,
/// a 0.05 m grid with walls of 0.1 m.
pub fn two_rooms() -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(Vec2::new(-0.2, -0.2), 0.05, 168, 88, CellState::Free);
    for y in 0..g.height {
        for x in 0..g.width {
            let p = g.center_of(x, y);
            let outer = p.x < 0.0 || p.y < 0.0 || p.x > 8.0 || p.y > 4.0;
            let mid = (p.x - 4.0).abs() < 0.05 && !(1.5..2.4).contains(&p.y);
            if outer || mid {
                g.set(x, y, CellState::Occupied);
            }
        }
    }
    g
}

/// [`two_rooms`] as a floor map with its two room polygons (ids 0 and 1) and no doorway
/// records.
pub fn two_room_map() -> FloorMap {
    let square = |id, x: f32| RoomRegion {
        id: RoomId(id),
        polygon: vec![
            Vec2::new(x, 0.0),
            Vec2::new(x + 4.0, 0.0),
            Vec2::new(x + 4.0, 4.0),
            Vec2::new(x, 4.0),
        ],
    };
    FloorMap {
        grid: two_rooms(),
        rooms: RoomGraph {
            rooms: vec![square(0, 0.0), square(1, 4.0)],
            doorways: vec![],
            floor_only: false,
        },
    }
}
