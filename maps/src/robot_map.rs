//! A true grid made to look like the map a robot's SLAM builds, for testing segmentation on
//! imperfect maps: ragged obstacle edges, floor never seen, doors closed while mapping.
//! Pure and seeded: the same grid, doorways, defects and seed give the same map.

use garvey_core::ecs::{CellState, Doorway, OccupancyGrid};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How bad the robot's map is. The default is a perfect map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotMapDefects {
    /// Probability that a free cell next to an obstacle (8-neighbour) becomes occupied:
    /// walls and furniture seen ragged and thicker.
    pub noise_cells: f32,
    /// Fraction of the free cells turned unknown, in discs of `missing_blob_radius_m`
    /// placed at random free cells: floor the robot never saw.
    pub missing: f32,
    /// Radius of each unknown disc, metres.
    pub missing_blob_radius_m: f32,
    /// Probability that a doorway was closed while mapping: occupied across its opening.
    pub door_closed_probability: f32,
    /// Thickness of a closed door, metres.
    pub door_thickness_m: f32,
}

impl Default for RobotMapDefects {
    fn default() -> Self {
        Self {
            noise_cells: 0.0,
            missing: 0.0,
            missing_blob_radius_m: 0.2,
            door_closed_probability: 0.0,
            door_thickness_m: 0.1,
        }
    }
}

/// `grid` with the defects: doors closed first (on the true grid), then noise along the
/// obstacles, then unknown blobs.
pub fn degrade(
    grid: &OccupancyGrid,
    doorways: &[Doorway],
    defects: &RobotMapDefects,
    seed: u64,
) -> OccupancyGrid {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = grid.clone();
    for d in doorways {
        if rng.random::<f32>() < defects.door_closed_probability {
            close_door(&mut out, grid, d, defects.door_thickness_m);
        }
    }
    add_edge_noise(&mut out, doorways, defects.noise_cells, &mut rng);
    punch_unknown(
        &mut out,
        defects.missing,
        defects.missing_blob_radius_m,
        &mut rng,
    );
    out
}

/// Occupies the doorway's opening: along the axis in which the free run through its
/// centre is shorter (jamb to jamb, at most the doorway's width and a half), `thickness_m`
/// thick across it. `truth` is where the jambs are looked for.
pub fn close_door(
    grid: &mut OccupancyGrid,
    truth: &OccupancyGrid,
    door: &Doorway,
    thickness_m: f32,
) {
    let Some((cx, cy)) = truth.cell_of(door.center) else {
        return;
    };
    let max = ((door.width_m * 0.75) / truth.resolution_m).ceil() as i64;
    let run = |dx: i64, dy: i64| {
        (1..=max)
            .take_while(|&k| free_at(truth, cx as i64 + k * dx, cy as i64 + k * dy))
            .count() as i64
    };
    let (left, right, down, up) = (run(-1, 0), run(1, 0), run(0, -1), run(0, 1));
    let half = ((thickness_m / truth.resolution_m) / 2.0).round().max(0.0) as i64;
    let along_x = left + right <= down + up;
    let (from, to) = if along_x { (-left, right) } else { (-down, up) };
    for k in from..=to {
        for t in -half..=half.max(0) {
            let (x, y) = if along_x {
                (cx as i64 + k, cy as i64 + t)
            } else {
                (cx as i64 + t, cy as i64 + k)
            };
            if x >= 0 && y >= 0 {
                grid.set(x as usize, y as usize, CellState::Occupied);
            }
        }
    }
}

/// Whether (x, y) is a free cell of `grid`.
fn free_at(grid: &OccupancyGrid, x: i64, y: i64) -> bool {
    x >= 0 && y >= 0 && grid.get(x as usize, y as usize) == CellState::Free
}

/// Each free cell with an occupied 8-neighbour (in the grid as it was) becomes occupied
/// with probability `p`, except in a doorway's opening (within half its width and a cell
/// of its centre): the robot drives through its doors, and every pass's rays clear them,
/// so SLAM leaves them clean where a wall seen at a grazing angle comes out ragged.
fn add_edge_noise(grid: &mut OccupancyGrid, doorways: &[Doorway], p: f32, rng: &mut impl Rng) {
    if p <= 0.0 {
        return;
    }
    let before = grid.clone();
    let in_doorway = |x: usize, y: usize| {
        let c = before.center_of(x, y);
        doorways
            .iter()
            .any(|d| c.distance(d.center) <= d.width_m * 0.5 + before.resolution_m)
    };
    for y in 0..grid.height {
        for x in 0..grid.width {
            // Drawn for every edge cell, so that a doorway leaves the rest of the map as
            // it was.
            if before.get(x, y) == CellState::Free
                && near_obstacle(&before, x, y)
                && rng.random::<f32>() < p
                && !in_doorway(x, y)
            {
                grid.set(x, y, CellState::Occupied);
            }
        }
    }
}

/// Whether an 8-neighbour of (x, y) is occupied (inside the grid).
fn near_obstacle(grid: &OccupancyGrid, x: usize, y: usize) -> bool {
    (-1i64..=1).any(|dy| {
        (-1i64..=1).any(|dx| {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            let inside =
                nx >= 0 && ny >= 0 && (nx as usize) < grid.width && (ny as usize) < grid.height;
            inside && grid.get(nx as usize, ny as usize) == CellState::Occupied
        })
    })
}

/// Turns about `fraction` of the free cells unknown, in discs of `radius_m` centred on
/// random free cells.
fn punch_unknown(grid: &mut OccupancyGrid, fraction: f32, radius_m: f32, rng: &mut impl Rng) {
    let free: Vec<usize> = (0..grid.cells.len())
        .filter(|&i| grid.cells[i] == CellState::Free)
        .collect();
    let target = (fraction.clamp(0.0, 1.0) * free.len() as f32) as usize;
    let r = (radius_m / grid.resolution_m).max(0.5);
    let reach = r.ceil() as i64;
    let mut punched = 0;
    // Bounded so that a disc landing on floor already punched cannot loop for ever.
    for _ in 0..free.len() {
        if punched >= target {
            break;
        }
        let c = free[rng.random_range(0..free.len())];
        let (cx, cy) = ((c % grid.width) as i64, (c / grid.width) as i64);
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (x, y) = (cx + dx, cy + dy);
                if (dx * dx + dy * dy) as f32 <= r * r && free_at(grid, x, y) {
                    grid.set(x as usize, y as usize, CellState::Unknown);
                    punched += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::tests::two_rooms;
    use garvey_core::ecs::RoomId;
    use glam::Vec2;

    fn door() -> Doorway {
        Doorway {
            a: RoomId(0),
            b: RoomId(1),
            center: Vec2::new(3.25, 1.45),
            width_m: 0.9,
        }
    }

    fn count(g: &OccupancyGrid, s: CellState) -> usize {
        g.cells.iter().filter(|&&c| c == s).count()
    }

    #[test]
    fn no_defects_no_change() {
        let g = two_rooms();
        assert_eq!(degrade(&g, &[door()], &RobotMapDefects::default(), 1), g);
    }

    #[test]
    fn a_closed_door_separates_the_rooms() {
        let g = two_rooms();
        let defects = RobotMapDefects {
            door_closed_probability: 1.0,
            ..Default::default()
        };
        let closed = degrade(&g, &[door()], &defects, 1);
        let s = crate::segment(&closed, &crate::SegmentConfig::default());
        assert_eq!(s.graph.rooms.len(), 2);
        assert!(s.graph.doorways.is_empty(), "{:?}", s.graph.doorways);
        // Only the opening was closed: about 18 cells long, 3 thick.
        let added = count(&g, CellState::Free) - count(&closed, CellState::Free);
        assert!((18..=80).contains(&added), "{added}");
    }

    #[test]
    fn noise_and_holes_are_seeded_and_sized() {
        let g = two_rooms();
        let defects = RobotMapDefects {
            noise_cells: 0.3,
            missing: 0.05,
            ..Default::default()
        };
        let a = degrade(&g, &[], &defects, 7);
        assert_eq!(a, degrade(&g, &[], &defects, 7));
        assert_ne!(a, degrade(&g, &[], &defects, 8));
        // About 5 % of the floor left free by the noise.
        let free = count(&g, CellState::Free) as f32;
        let unknown = count(&a, CellState::Unknown) as f32 / free;
        assert!((0.045..0.08).contains(&unknown), "{unknown}");
        let noise = count(&a, CellState::Occupied) - count(&g, CellState::Occupied);
        assert!(noise > 100, "{noise}");
    }

    #[test]
    fn edge_noise_spares_the_doorway_and_nothing_else() {
        let g = two_rooms();
        let defects = RobotMapDefects {
            noise_cells: 1.0,
            ..Default::default()
        };
        let spared = degrade(&g, &[door()], &defects, 3);
        let all = degrade(&g, &[], &defects, 3);
        // The opening (0.9 m, along y at x = 3.25) keeps its width.
        let free_across = |m: &OccupancyGrid| {
            (0..m.height)
                .filter(|&y| {
                    m.get(m.cell_of(Vec2::new(3.25, 0.0)).unwrap().0, y) == CellState::Free
                })
                .count()
        };
        assert_eq!(free_across(&spared), free_across(&g));
        assert!(free_across(&all) < free_across(&g));
        // Away from the door the noise is the same.
        let far = |m: &OccupancyGrid| {
            (0..m.cells.len())
                .filter(|&i| {
                    m.center_of(i % m.width, i / m.width)
                        .distance(door().center)
                        > 0.6
                })
                .map(|i| m.cells[i])
                .collect::<Vec<_>>()
        };
        assert_eq!(far(&spared), far(&all));
    }
}
