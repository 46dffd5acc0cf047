//! The floor map the robot has, as after SLAM: free space and room regions with the
//! doorways between them. No room classes and no object placements.

use super::rooms::RoomId;
use bevy_ecs::prelude::Resource;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// State of one grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellState {
    /// Known free.
    Free,
    /// Wall or furniture.
    Occupied,
    /// Never seen.
    Unknown,
}

/// A 2D occupancy grid in the map frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Map coordinates of the corner of cell (0, 0).
    pub origin: Vec2,
    /// Cell edge, metres.
    pub resolution_m: f32,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Row-major cells, `width * height`.
    pub cells: Vec<CellState>,
}

impl OccupancyGrid {
    /// A grid with every cell in `state`.
    pub fn filled(
        origin: Vec2,
        resolution_m: f32,
        width: usize,
        height: usize,
        state: CellState,
    ) -> Self {
        Self {
            origin,
            resolution_m,
            width,
            height,
            cells: vec![state; width * height],
        }
    }

    /// The cell holding a map point, if inside the grid.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let c = (p - self.origin) / self.resolution_m;
        (c.x >= 0.0 && c.y >= 0.0 && (c.x as usize) < self.width && (c.y as usize) < self.height)
            .then_some((c.x as usize, c.y as usize))
    }

    /// The centre of a cell in map coordinates.
    pub fn center_of(&self, x: usize, y: usize) -> Vec2 {
        self.origin + (Vec2::new(x as f32, y as f32) + 0.5) * self.resolution_m
    }

    /// State of a cell; outside the grid is occupied.
    pub fn get(&self, x: usize, y: usize) -> CellState {
        if x < self.width && y < self.height {
            self.cells[y * self.width + x]
        } else {
            CellState::Occupied
        }
    }

    /// Sets a cell (ignored outside the grid).
    pub fn set(&mut self, x: usize, y: usize, state: CellState) {
        if x < self.width && y < self.height {
            self.cells[y * self.width + x] = state;
        }
    }
}

/// A room's region on the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomRegion {
    /// Index.
    pub id: RoomId,
    /// Footprint polygon, counter-clockwise, map frame.
    pub polygon: Vec<Vec2>,
}

impl RoomRegion {
    /// Whether a map point lies inside the room (even-odd rule).
    pub fn contains(&self, p: Vec2) -> bool {
        let n = self.polygon.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (self.polygon[i], self.polygon[(i + 1) % n]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
        inside
    }

    /// Centroid of the polygon's vertices.
    pub fn centroid(&self) -> Vec2 {
        self.polygon.iter().copied().sum::<Vec2>() / self.polygon.len().max(1) as f32
    }

    /// Distance from a map point to the polygon's outline, metres (0 on it).
    pub fn distance_to_outline(&self, p: Vec2) -> f32 {
        let n = self.polygon.len();
        (0..n)
            .map(|i| {
                let (a, b) = (self.polygon[i], self.polygon[(i + 1) % n]);
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
                p.distance(a + ab * t)
            })
            .fold(f32::INFINITY, f32::min)
    }
}

/// How far outside every room an object's centre may lie and still belong to the nearest
/// room, metres. Rooms segmented from a robot's map cover its free floor only: a sofa, a
/// counter or a bed against the wall stands on cells the map has occupied, outside the
/// polygon, its centre up to about a metre from the floor beside it.
pub const OBJECT_ROOM_REACH_M: f32 = 1.2;

/// A doorway joining two rooms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Doorway {
    /// One side.
    pub a: RoomId,
    /// The other side.
    pub b: RoomId,
    /// Centre of the opening, map frame.
    pub center: Vec2,
    /// Clear width, metres.
    pub width_m: f32,
}

/// Rooms and the doorways between them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RoomGraph {
    /// Every room.
    pub rooms: Vec<RoomRegion>,
    /// Every doorway.
    pub doorways: Vec<Doorway>,
    /// The rooms cover only the free floor (segmented from an occupancy map), so furniture
    /// standing on its occupied cells lies outside them: [`Self::room_of_object`] gives
    /// such an object the room beside it. False for rooms that take in their furniture
    /// (the generator's plan).
    #[serde(default)]
    pub floor_only: bool,
}

impl RoomGraph {
    /// The room holding a map point.
    pub fn room_at(&self, p: Vec2) -> Option<RoomId> {
        self.rooms.iter().find(|r| r.contains(p)).map(|r| r.id)
    }

    /// The room an object centred at `p` belongs to: the room holding it, else, where the
    /// rooms cover only the free floor ([`Self::floor_only`]), the room whose outline is
    /// nearest within [`OBJECT_ROOM_REACH_M`] (furniture standing on the occupied cells of
    /// a robot's map, outside the rooms segmented from its floor).
    pub fn room_of_object(&self, p: Vec2) -> Option<RoomId> {
        self.room_at(p).or_else(|| {
            if !self.floor_only {
                return None;
            }
            self.rooms
                .iter()
                .map(|r| (r.distance_to_outline(p), r.id))
                .filter(|(d, _)| *d <= OBJECT_ROOM_REACH_M)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, id)| id)
        })
    }

    /// Rooms one doorway away from `room`.
    pub fn neighbours(&self, room: RoomId) -> impl Iterator<Item = RoomId> + '_ {
        self.doorways.iter().filter_map(move |d| {
            if d.a == room {
                Some(d.b)
            } else if d.b == room {
                Some(d.a)
            } else {
                None
            }
        })
    }
}

/// The map the robot navigates by.
#[derive(Debug, Clone, PartialEq, Resource, Serialize, Deserialize)]
pub struct FloorMap {
    /// Free space.
    pub grid: OccupancyGrid,
    /// Room regions and doorways.
    pub rooms: RoomGraph,
}

/// Where the floor map came from, in words for reports ("robot map, rooms segmented by
/// garvey", "simulator truth", a map file), and whether it is the simulator's truth.
#[derive(Debug, Clone, PartialEq, Resource, Serialize, Deserialize)]
pub struct MapOrigin {
    /// In words.
    pub description: String,
    /// The generator's own plan: an ablation, named as such wherever results are shown.
    pub simulator_truth: bool,
    /// The map is being built as the robot drives: updates will come, so planners wait
    /// for the floor it does not hold yet instead of giving up on it.
    #[serde(default)]
    pub grows: bool,
}

impl FloorMap {
    /// The largest open map [`FloorMap::open`] makes, metres from the origin: 2 km across
    /// is 4000 x 4000 cells, already more than any building needs.
    pub const MAX_OPEN_HALF_SIZE_M: f32 = 1000.0;

    /// A map for runs without one (a bag, a robot without a floor plan): one room, id 0,
    /// a square of `half_size_m` around the origin, all free. Scene beliefs then describe
    /// "where the robot is" as a single room.
    pub fn open(half_size_m: f32) -> FloorMap {
        // Bounded both ways (NaN gives the smallest): the grid has (4 h)^2 cells.
        let h = if half_size_m.is_nan() {
            1.0
        } else {
            half_size_m.clamp(1.0, Self::MAX_OPEN_HALF_SIZE_M)
        };
        let resolution_m = 0.5;
        let cells = ((2.0 * h) / resolution_m).ceil() as usize;
        let corners = [(-h, -h), (h, -h), (h, h), (-h, h)];
        FloorMap {
            grid: OccupancyGrid::filled(
                Vec2::splat(-h),
                resolution_m,
                cells,
                cells,
                CellState::Free,
            ),
            rooms: RoomGraph {
                rooms: vec![RoomRegion {
                    id: RoomId(0),
                    polygon: corners.map(|(x, y)| Vec2::new(x, y)).to_vec(),
                }],
                doorways: Vec::new(),
                floor_only: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_open_map_is_bounded_whatever_it_is_asked() {
        let cells = |h: f32| FloorMap::open(h).grid.width;
        assert_eq!(cells(20.0), 80);
        assert_eq!(cells(f32::NAN), 4);
        assert_eq!(cells(-5.0), 4);
        assert_eq!(cells(f32::INFINITY), 4000);
        assert_eq!(cells(1e30), 4000);
    }

    #[test]
    fn room_lookup_and_grid_cells() {
        let square = |id, x: f32| RoomRegion {
            id: RoomId(id),
            polygon: vec![
                Vec2::new(x, 0.0),
                Vec2::new(x + 4.0, 0.0),
                Vec2::new(x + 4.0, 4.0),
                Vec2::new(x, 4.0),
            ],
        };
        let g = RoomGraph {
            rooms: vec![square(0, 0.0), square(1, 4.0)],
            doorways: vec![Doorway {
                a: RoomId(0),
                b: RoomId(1),
                center: Vec2::new(4.0, 2.0),
                width_m: 0.9,
            }],
            floor_only: false,
        };
        assert_eq!(g.room_at(Vec2::new(1.0, 1.0)), Some(RoomId(0)));
        assert_eq!(g.room_at(Vec2::new(5.0, 1.0)), Some(RoomId(1)));
        assert_eq!(g.room_at(Vec2::new(9.0, 1.0)), None);
        // Rooms that take in their furniture: outside them is in no room.
        assert_eq!(g.room_of_object(Vec2::new(8.5, 1.0)), None);
        // Rooms of the free floor only: outside every room, an object belongs to the
        // nearest within reach.
        let g = RoomGraph {
            floor_only: true,
            ..g
        };
        assert_eq!(g.room_of_object(Vec2::new(1.0, 1.0)), Some(RoomId(0)));
        assert_eq!(g.room_of_object(Vec2::new(8.5, 1.0)), Some(RoomId(1)));
        assert_eq!(
            g.room_of_object(Vec2::new(8.0 + OBJECT_ROOM_REACH_M + 0.1, 1.0)),
            None
        );
        assert_eq!(g.neighbours(RoomId(1)).collect::<Vec<_>>(), vec![RoomId(0)]);
        let grid = OccupancyGrid::filled(Vec2::new(-1.0, -1.0), 0.5, 10, 10, CellState::Free);
        assert_eq!(grid.cell_of(Vec2::new(0.1, -0.9)), Some((2, 0)));
        assert_eq!(grid.cell_of(Vec2::new(-2.0, 0.0)), None);
        assert!(grid.center_of(2, 0).distance(Vec2::new(0.25, -0.75)) < 1e-6);
    }
}
