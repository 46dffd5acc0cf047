//! Small patches of a given map that SLAM never saw, counted as floor: a robot's map has
//! unknown specks in the middle of its rooms (floor the laser's rays skipped), and the
//! route planner, which must not drive into the unknown, could not leave a start beside
//! one (training seeds 100027 and 100029 on robot maps: "target unreachable" in the first
//! second). Nav2's planners drive through unknown space (`allow_unknown`); garvey fills
//! only holes that are small and mostly ringed by floor, so that the unknown outside the
//! building, a room never mapped, and the inside of furniture stay what they are.
//!
//! Only for maps handed to garvey whole (a map file, `/map`, the simulator's robot map),
//! not a map being built from depth, whose unknown is what exploration drives into.

use garvey_core::ecs::{CellState, OccupancyGrid};

/// The largest unknown patch counted as floor, square metres. The simulator's robot map
/// has patches of 0.03 m² (0.1 m discs); a chair-sized patch (0.77 m²) stays unknown.
pub const MAX_HOLE_M2: f32 = 0.5;

/// Sets to free every 4-connected patch of unknown cells that is at most `max_area_m2`,
/// does not touch the grid's edge, and whose neighbouring cells are at least half free.
/// Returns how many cells it filled.
pub fn fill_small_holes(grid: &mut OccupancyGrid, max_area_m2: f32) -> usize {
    let max_cells = (max_area_m2 / (grid.resolution_m * grid.resolution_m)).floor() as usize;
    let (w, h) = (grid.width, grid.height);
    let mut seen = vec![false; w * h];
    let mut filled = 0;
    for start in 0..w * h {
        if seen[start] || grid.cells[start] != CellState::Unknown {
            continue;
        }
        let patch = unknown_patch(grid, start, &mut seen);
        if patch.cells.len() <= max_cells && !patch.touches_edge && patch.ringed_by_floor() {
            for &i in &patch.cells {
                grid.cells[i] = CellState::Free;
            }
            filled += patch.cells.len();
        }
    }
    filled
}

/// One 4-connected patch of unknown cells and what borders it.
struct Patch {
    cells: Vec<usize>,
    touches_edge: bool,
    /// Bordering cells (counted once per side they touch) that are free / occupied.
    free_sides: usize,
    occupied_sides: usize,
}

impl Patch {
    fn ringed_by_floor(&self) -> bool {
        self.free_sides > 0 && self.free_sides >= self.occupied_sides
    }
}

/// The patch holding `start`, marking its cells in `seen`.
fn unknown_patch(grid: &OccupancyGrid, start: usize, seen: &mut [bool]) -> Patch {
    let (w, h) = (grid.width, grid.height);
    let mut patch = Patch {
        cells: Vec::new(),
        touches_edge: false,
        free_sides: 0,
        occupied_sides: 0,
    };
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(i) = stack.pop() {
        patch.cells.push(i);
        let (x, y) = (i % w, i / w);
        if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
            patch.touches_edge = true;
        }
        let sides = [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ];
        for n in sides.into_iter().flatten() {
            match grid.cells[n] {
                CellState::Unknown if !seen[n] => {
                    seen[n] = true;
                    stack.push(n);
                }
                CellState::Unknown => {}
                CellState::Free => patch.free_sides += 1,
                CellState::Occupied => patch.occupied_sides += 1,
            }
        }
    }
    patch
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// 40 x 40 cells of 5 cm, free inside a one-cell wall, unknown outside it.
    fn room() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(Vec2::ZERO, 0.05, 40, 40, CellState::Unknown);
        for y in 1..39 {
            for x in 1..39 {
                let wall = x == 1 || y == 1 || x == 38 || y == 38;
                g.set(
                    x,
                    y,
                    if wall {
                        CellState::Occupied
                    } else {
                        CellState::Free
                    },
                );
            }
        }
        g
    }

    fn square(g: &mut OccupancyGrid, x0: usize, y0: usize, n: usize, state: CellState) {
        for y in y0..y0 + n {
            for x in x0..x0 + n {
                g.set(x, y, state);
            }
        }
    }

    #[test]
    fn a_speck_in_the_floor_is_filled_and_the_outside_is_not() {
        let mut g = room();
        square(&mut g, 10, 10, 4, CellState::Unknown);
        assert_eq!(fill_small_holes(&mut g, MAX_HOLE_M2), 16);
        assert_eq!(g.get(11, 11), CellState::Free);
        assert_eq!(g.get(0, 0), CellState::Unknown, "outside the walls");
        assert_eq!(fill_small_holes(&mut g, MAX_HOLE_M2), 0, "nothing left");
    }

    #[test]
    fn a_hole_against_a_wall_is_filled_when_mostly_ringed_by_floor() {
        let mut g = room();
        square(&mut g, 2, 10, 3, CellState::Unknown);
        assert_eq!(fill_small_holes(&mut g, MAX_HOLE_M2), 9);
    }

    #[test]
    fn large_patches_and_the_inside_of_furniture_stay_unknown() {
        let mut g = room();
        // 1 m² never seen: larger than a speck.
        square(&mut g, 5, 5, 20, CellState::Unknown);
        // A 6-cell block of furniture, its inside never seen.
        square(&mut g, 28, 28, 6, CellState::Occupied);
        square(&mut g, 29, 29, 4, CellState::Unknown);
        assert_eq!(fill_small_holes(&mut g, MAX_HOLE_M2), 0);
        assert_eq!(g.get(10, 10), CellState::Unknown);
        assert_eq!(g.get(30, 30), CellState::Unknown);
    }
}
