//! Room segmentation: an occupancy grid cut into rooms and the doorways between them.
//!
//! The method is distance-transform erosion with a watershed regrowth, as in the
//! morphological and distance-based methods of room segmentation surveys (Bormann et al.,
//! ICRA 2016):
//! 1. the distance from every free cell to the nearest occupied or unknown cell (exact
//!    Euclidean transform);
//! 2. room seeds: the free cells farther than [`SegmentConfig::door_closing_radius_m`]
//!    from any obstacle, split into 4-connected pieces; a door narrower than twice the
//!    radius has no seed cell in it, so it separates the rooms either side. Seeds smaller
//!    than [`SegmentConfig::min_seed_area_m2`] (gaps between furniture) are dropped;
//! 3. the seeds grow back over the free cells, widest space first (a priority flood on the
//!    distance, ties first come first served), so two rooms meet at the narrowest point
//!    between them: the door. They grow first with the doors shut ([`shut_doors`]: short,
//!    narrow openings in walls), so that a seed cannot flood through a door into a room
//!    whose furniture leaves it no seed of its own (a dining room round its table); free
//!    space no seed reaches then is a room of its own, and the doors' cells are shared out
//!    last;
//! 4. rooms smaller than [`SegmentConfig::min_room_area_m2`] join the neighbour they share
//!    the longest border with; such a room with no neighbour is dropped (left unlabelled);
//! 5. outlines: each room's outer boundary as a rectilinear polygon (furniture inside);
//!    doorways: each piece of border between two rooms, with its centre and length.
//!
//! Known limit: a passage between furniture and a wall as narrow as a door also separates
//! two seeds, so a room whose furniture leaves two such passages may come out split.

use crate::raster::{self, NONE};
use garvey_core::ecs::{
    CellState, Doorway, FloorMap, OccupancyGrid, RoomGraph, RoomId, RoomRegion,
};
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Parameters of [`segment`]; the defaults suit homes with doors 0.8-1.0 m wide and rooms
/// at least 2 m across.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentConfig {
    /// Free space is a room's core only farther than this from walls, furniture and unknown
    /// space; openings narrower than twice it (doors up to 1.1 m) separate rooms. Metres.
    pub door_closing_radius_m: f32,
    /// Cores smaller than this are not rooms (the gaps between furniture). Square metres.
    pub min_seed_area_m2: f32,
    /// Rooms smaller than this join their neighbour with the longest shared border.
    /// Square metres.
    pub min_room_area_m2: f32,
    /// Borders between two rooms shorter than this are not doorways (the rooms stay
    /// apart). Metres.
    pub min_doorway_width_m: f32,
    /// Unknown patches smaller than this, not reaching the grid's edge, count as floor
    /// (their cells are still left unlabelled). Square metres; 0 turns it off.
    pub max_hole_area_m2: f32,
    /// Two rooms that meet along a border wider than this, or through two or more
    /// separate openings, are one room cut apart by furniture (rows of desks, a table
    /// island) and are joined: doors are narrower, and two rooms rarely share two doors.
    /// Also the widest opening in a wall shut while the rooms grow. Metres; 0 turns both
    /// off.
    pub max_doorway_width_m: f32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        Self {
            door_closing_radius_m: 0.55,
            min_seed_area_m2: 0.3,
            min_room_area_m2: 1.5,
            min_doorway_width_m: 0.3,
            max_hole_area_m2: 0.5,
            max_doorway_width_m: 1.3,
        }
    }
}

/// Rooms found on a grid: a label per cell and the room graph built from them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    /// The grid's origin (corner of cell (0, 0)).
    pub origin: Vec2,
    /// The grid's cell edge, metres.
    pub resolution_m: f32,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// The room of each cell, row-major like the grid's cells; `None` off the floor.
    pub labels: Vec<Option<RoomId>>,
    /// Room outlines and doorways, ids as in `labels`.
    pub graph: RoomGraph,
    /// Every id below this has been used, now or in a segmentation this one was relabelled
    /// from ([`crate::stable::relabel`]); new rooms get ids from here.
    pub next_id: u16,
}

impl Segmentation {
    /// The room at a map point.
    pub fn label_at(&self, p: Vec2) -> Option<RoomId> {
        let c = (p - self.origin) / self.resolution_m;
        let inside =
            c.x >= 0.0 && c.y >= 0.0 && (c.x as usize) < self.width && (c.y as usize) < self.height;
        inside
            .then(|| self.labels[c.y as usize * self.width + c.x as usize])
            .flatten()
    }

    /// Floor area of a room, square metres.
    pub fn area_m2(&self, room: RoomId) -> f32 {
        let cells = self.labels.iter().filter(|&&l| l == Some(room)).count();
        cells as f32 * self.resolution_m * self.resolution_m
    }

    /// The floor map of `grid` with these rooms.
    pub fn floor_map(&self, grid: OccupancyGrid) -> FloorMap {
        FloorMap {
            grid,
            rooms: self.graph.clone(),
        }
    }
}

/// Cuts `grid` into rooms (the method is in the module's documentation).
pub fn segment(grid: &OccupancyGrid, config: &SegmentConfig) -> Segmentation {
    let (w, h) = (grid.width, grid.height);
    let cell_area = grid.resolution_m * grid.resolution_m;
    let free = floor_mask(grid, (config.max_hole_area_m2 / cell_area) as usize);
    let d2 = raster::squared_distance(&free, w, h);
    let mut labels = seeds(&free, &d2, grid, config);
    // Rooms grow with their doors shut, so that none floods through a door into a room
    // whose core is small (a dining room round its table); the doors' cells are shared
    // out afterwards, at the narrowest place as before.
    let doors = shut_doors(grid, &free, config.max_doorway_width_m);
    flood(&doors.either, &d2, &mut labels, w, h);
    label_unreached(&doors.either, &mut labels, w, h);
    flood(&free, &d2, &mut labels, w, h);
    let min_cells = (config.min_room_area_m2 / cell_area).ceil() as usize;
    merge_small_rooms(&mut labels, w, h, min_cells);
    let min_door_cells = config.min_doorway_width_m / grid.resolution_m;
    // Only an opening with a wall's end on both sides keeps two rooms apart on its own: a
    // gap between furniture and a wall's end may be a wall niche.
    join_open_borders(
        grid,
        &doors.both,
        &mut labels,
        min_door_cells,
        config.max_doorway_width_m,
    );
    let count = compact(&mut labels);
    from_labels(grid, &labels, count, min_door_cells)
}

/// Joins the rooms that meet wider than a door or through several openings (see
/// [`SegmentConfig::max_doorway_width_m`]); a border counts as a door where it lies in a
/// thin wall ([`in_a_wall`]) or in an opening `walled` shut (a wall's end either side). The pairs are judged once, on the rooms as
/// segmented: judged again after a join, a room with doors to two rooms just joined would
/// seem to have two openings to them, and joins would cascade through a building.
fn join_open_borders(
    grid: &OccupancyGrid,
    shut: &[bool],
    labels: &mut [u32],
    min_door_cells: f32,
    max_door_m: f32,
) {
    if max_door_m <= 0.0 {
        return;
    }
    let mut openings: HashMap<(u32, u32), (usize, f32)> = HashMap::new();
    for link in raster::links(labels, grid.width, grid.height) {
        if let Some(d) = doorway(grid, &link, min_door_cells) {
            let e = openings.entry((link.a, link.b)).or_default();
            e.0 += 1;
            // A gap between furniture is no door: count it as wide as can be.
            let width = if in_a_wall(grid, &link) || in_a_door(grid, shut, &link) {
                d.width_m
            } else {
                f32::INFINITY
            };
            e.1 = e.1.max(width);
        }
    }
    let count = labels
        .iter()
        .filter(|&&l| l != NONE)
        .max()
        .map_or(0, |&l| l as usize + 1);
    let mut into: Vec<u32> = (0..count as u32).collect();
    let mut pairs: Vec<(u32, u32)> = openings
        .into_iter()
        .filter(|(_, (n, width))| *n >= 2 || *width > max_door_m)
        .map(|(pair, _)| pair)
        .collect();
    pairs.sort_unstable();
    for (a, b) in pairs {
        let (ra, rb) = (resolve(&into, a), resolve(&into, b));
        if ra != rb {
            into[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    for l in labels.iter_mut().filter(|l| **l != NONE) {
        *l = resolve(&into, *l);
    }
}

/// The floor: free cells, and unknown patches under `max_hole_cells` that do not reach
/// the grid's edge.
fn floor_mask(grid: &OccupancyGrid, max_hole_cells: usize) -> Vec<bool> {
    let (w, h) = (grid.width, grid.height);
    let mut floor: Vec<bool> = grid.cells.iter().map(|&c| c == CellState::Free).collect();
    if max_hole_cells == 0 {
        return floor;
    }
    let unknown: Vec<bool> = grid
        .cells
        .iter()
        .map(|&c| c == CellState::Unknown)
        .collect();
    let (patches, sizes) = raster::components(&unknown, w, h);
    let mut edge = vec![false; sizes.len()];
    for (i, &p) in patches.iter().enumerate() {
        let (x, y) = (i % w, i / w);
        if p != NONE && (x == 0 || y == 0 || x + 1 == w || y + 1 == h) {
            edge[p as usize] = true;
        }
    }
    for (f, &p) in floor.iter_mut().zip(&patches) {
        if p != NONE && !edge[p as usize] && sizes[p as usize] < max_hole_cells {
            *f = true;
        }
    }
    floor
}

/// The floor with its doorways shut, two ways: `free` less the cells of every opening
/// in a wall with a wall's end ([`wall_from`]) as its jamb on either side, and on both.
/// An opening is a passage narrow and short: across it, free cells between blocked cells
/// at most `max_door_m` apart; through it, at most [`WALL_MAX_THICKNESS_M`] of such cells,
/// with wider floor on both sides. A gap between desks or cabinets is as narrow but
/// longer, or closed at one end, and stays open. `max_door_m` 0 shuts nothing.
fn shut_doors(grid: &OccupancyGrid, free: &[bool], max_door_m: f32) -> ShutDoors {
    let mut doors = ShutDoors {
        either: free.to_vec(),
        both: free.to_vec(),
    };
    let max_cells = (max_door_m / grid.resolution_m).round() as usize;
    if max_cells == 0 {
        return doors;
    }
    let (w, h) = (grid.width, grid.height);
    let depth = (WALL_MAX_THICKNESS_M / grid.resolution_m).round() as usize;
    let rows = Lines {
        w,
        h,
        along_x: true,
    };
    let columns = Lines {
        w,
        h,
        along_x: false,
    };
    for (across, through) in [(rows, columns), (columns, rows)] {
        // How many of a narrow run's jambs are a wall's end (0 for a run too wide).
        let wall_ends = runs_of(free, across, |run| match (run.before, run.after) {
            (Some(a), Some(b)) if run.len <= max_cells => {
                u8::from(wall_from(grid, a, b)) + u8::from(wall_from(grid, b, a))
            }
            _ => 0,
        });
        for (shut, ends) in [(&mut doors.either, 1), (&mut doors.both, 2)] {
            let narrow: Vec<bool> = wall_ends.iter().map(|&n| n >= ends).collect();
            let opens = |cell: Option<usize>| cell.is_some_and(|i| free[i] && !narrow[i]);
            // Walls are two cells or more through; one row is an obstacle's corner.
            let door = runs_of(&narrow, through, |run| {
                (2..=depth).contains(&run.len) && opens(run.before) && opens(run.after)
            });
            for (s, d) in shut.iter_mut().zip(door) {
                *s &= !d;
            }
        }
    }
    doors
}

/// [`shut_doors`]' two floors.
struct ShutDoors {
    /// Openings with a wall's end on either side shut.
    either: Vec<bool>,
    /// Only openings with a wall's end on both sides shut.
    both: Vec<bool>,
}

/// Whether the jamb `cell` is a wall's end, as beside a door: it continues as an
/// obstacle away from `other` (the far side of the opening) for [`WALL_MIN_RUN_M`] (noise
/// may notch it), and its first 0.1 m is at most [`WALL_MAX_THICKNESS_M`] through, so
/// that a table's or a chair's side is no jamb though a cabinet may stand a little way
/// along the wall.
fn wall_from(grid: &OccupancyGrid, cell: usize, other: usize) -> bool {
    let w = grid.width as i64;
    let (x, y) = ((cell as i64) % w, (cell as i64) / w);
    let (ox, oy) = ((other as i64) % w, (other as i64) / w);
    let (dx, dy) = ((x - ox).signum(), (y - oy).signum());
    let cells = |m: f32| (m / grid.resolution_m).round() as i64;
    let run = cells(WALL_MIN_RUN_M);
    let along = (0..run)
        .filter(|k| blocked_at(grid, x + k * dx, y + k * dy))
        .count() as i64;
    let thick = cells(WALL_MAX_THICKNESS_M);
    let (px, py) = (dy, dx); // through the wall
    let thin = (0..cells(0.1).max(1)).all(|k| {
        let (cx, cy) = (x + k * dx, y + k * dy);
        blocked_at(grid, cx, cy) && thickness(grid, (cx, cy), (px, py), thick) <= thick
    });
    along * 5 >= run * 4 && thin
}

/// The rows (`along_x`) or the columns of a `w x h` grid.
#[derive(Clone, Copy)]
struct Lines {
    w: usize,
    h: usize,
    along_x: bool,
}

impl Lines {
    /// (number of lines, cells per line)
    fn shape(self) -> (usize, usize) {
        if self.along_x {
            (self.h, self.w)
        } else {
            (self.w, self.h)
        }
    }

    fn cell(self, line: usize, k: usize) -> usize {
        if self.along_x {
            line * self.w + k
        } else {
            k * self.w + line
        }
    }
}

/// A run of set cells along a line, for [`runs_of`]'s test.
struct Run {
    len: usize,
    /// The cells just before and after it, where the line has them.
    before: Option<usize>,
    after: Option<usize>,
}

/// `value` of each run of `mask` along `lines`, on the run's cells (the default
/// elsewhere).
fn runs_of<T: Copy + Default>(mask: &[bool], lines: Lines, value: impl Fn(&Run) -> T) -> Vec<T> {
    let mut out = vec![T::default(); mask.len()];
    let (count, len) = lines.shape();
    for line in 0..count {
        let mut k = 0;
        while k < len {
            if !mask[lines.cell(line, k)] {
                k += 1;
                continue;
            }
            let a = k;
            while k < len && mask[lines.cell(line, k)] {
                k += 1;
            }
            let before = (a > 0).then(|| lines.cell(line, a - 1));
            let after = (k < len).then(|| lines.cell(line, k));
            let run = Run {
                len: k - a,
                before,
                after,
            };
            let v = value(&run);
            (a..k).for_each(|j| out[lines.cell(line, j)] = v);
        }
    }
    out
}

/// Room cores: cells farther than the closing radius from any obstacle, in 4-connected
/// pieces of at least the minimum seed area, labelled `0..`; other cells `NONE`.
fn seeds(free: &[bool], d2: &[u32], grid: &OccupancyGrid, config: &SegmentConfig) -> Vec<u32> {
    let radius_cells = config.door_closing_radius_m / grid.resolution_m;
    let limit = (radius_cells * radius_cells) as f64;
    let core: Vec<bool> = free
        .iter()
        .zip(d2)
        .map(|(&f, &d)| f && f64::from(d) > limit)
        .collect();
    let (mut labels, sizes) = raster::components(&core, grid.width, grid.height);
    let min_cells = config.min_seed_area_m2 / (grid.resolution_m * grid.resolution_m);
    let keep: Vec<bool> = sizes.iter().map(|&s| s as f32 >= min_cells).collect();
    renumber(&mut labels, &keep);
    labels
}

/// Renumbers labels densely, dropping those not kept.
fn renumber(labels: &mut [u32], keep: &[bool]) {
    let mut next = 0;
    let map: Vec<u32> = keep
        .iter()
        .map(|&k| {
            if k {
                next += 1;
                next - 1
            } else {
                NONE
            }
        })
        .collect();
    for l in labels.iter_mut().filter(|l| **l != NONE) {
        *l = map[*l as usize];
    }
}

/// Grows the labels over the free cells, the cell farthest from obstacles first (ties in
/// the order they were reached), so that labels meet at the narrowest places.
fn flood(free: &[bool], d2: &[u32], labels: &mut [u32], w: usize, h: usize) {
    let mut queue = BinaryHeap::new();
    let mut order = 0u32;
    let mut push = |queue: &mut BinaryHeap<_>, cell: usize, label: u32| {
        queue.push((d2[cell], Reverse(order), cell, label));
        order += 1;
    };
    for i in 0..labels.len() {
        if labels[i] == NONE {
            continue;
        }
        for n in raster::neighbours4(i, w, h) {
            if free[n] && labels[n] == NONE {
                push(&mut queue, n, labels[i]);
            }
        }
    }
    while let Some((_, _, cell, label)) = queue.pop() {
        if labels[cell] != NONE {
            continue;
        }
        labels[cell] = label;
        for n in raster::neighbours4(cell, w, h) {
            if free[n] && labels[n] == NONE {
                push(&mut queue, n, label);
            }
        }
    }
}

/// Free space no seed reached (too narrow to have a core) becomes rooms of its own, one
/// per 4-connected piece.
fn label_unreached(free: &[bool], labels: &mut [u32], w: usize, h: usize) {
    let first = labels
        .iter()
        .filter(|&&l| l != NONE)
        .max()
        .map_or(0, |&l| l + 1);
    let unreached: Vec<bool> = free
        .iter()
        .zip(labels.iter())
        .map(|(&f, &l)| f && l == NONE)
        .collect();
    let (pieces, _) = raster::components(&unreached, w, h);
    for (l, p) in labels.iter_mut().zip(pieces) {
        if p != NONE {
            *l = first + p;
        }
    }
}

/// Joins every room under `min_cells` into the neighbour it shares the longest border
/// with, smallest first; one with no neighbour is dropped.
fn merge_small_rooms(labels: &mut [u32], w: usize, h: usize, min_cells: usize) {
    let count = labels
        .iter()
        .filter(|&&l| l != NONE)
        .max()
        .map_or(0, |&l| l as usize + 1);
    let mut area = vec![0usize; count];
    labels
        .iter()
        .filter(|&&l| l != NONE)
        .for_each(|&l| area[l as usize] += 1);
    let mut borders: Vec<HashMap<u32, usize>> = vec![HashMap::new(); count];
    for (a, b, _, _) in raster::touching_pairs(labels, w, h) {
        *borders[a as usize].entry(b).or_default() += 1;
        *borders[b as usize].entry(a).or_default() += 1;
    }
    let mut into: Vec<u32> = (0..count as u32).collect();
    while let Some(small) = (0..count)
        .filter(|&r| into[r] == r as u32 && area[r] > 0 && area[r] < min_cells)
        .min_by_key(|&r| (area[r], r))
    {
        let target = borders[small]
            .iter()
            .max_by_key(|(n, len)| (**len, Reverse(**n)))
            .map(|(n, _)| *n);
        into[small] = target.unwrap_or(NONE);
        if let Some(t) = target {
            join_borders(&mut borders, small as u32, t);
            area[t as usize] += area[small];
        }
        area[small] = 0;
    }
    for l in labels.iter_mut().filter(|l| **l != NONE) {
        *l = resolve(&into, *l);
    }
}

/// Moves `from`'s borders onto `to`.
fn join_borders(borders: &mut [HashMap<u32, usize>], from: u32, to: u32) {
    let moved = std::mem::take(&mut borders[from as usize]);
    for (n, len) in moved {
        borders[n as usize].remove(&from);
        if n != to {
            *borders[to as usize].entry(n).or_default() += len;
            *borders[n as usize].entry(to).or_default() += len;
        }
    }
}

/// Follows merges to the room a label ended in.
fn resolve(into: &[u32], mut l: u32) -> u32 {
    while l != NONE && into[l as usize] != l {
        l = into[l as usize];
    }
    l
}

/// Renumbers the labels in use as `0..count` in scan order; returns `count`.
fn compact(labels: &mut [u32]) -> usize {
    let mut map: HashMap<u32, u32> = HashMap::new();
    for l in labels.iter_mut().filter(|l| **l != NONE) {
        let next = map.len() as u32;
        *l = *map.entry(*l).or_insert(next);
    }
    map.len()
}

/// The segmentation of `grid` whose rooms are `labels` `0..count` (`NONE` off the floor):
/// outlines and doorways (borders at least `min_door_cells` long) are traced on `labels`
/// (where each room is 4-connected), but only free cells keep their label.
pub(crate) fn from_labels(
    grid: &OccupancyGrid,
    labels: &[u32],
    count: usize,
    min_door_cells: f32,
) -> Segmentation {
    let (w, h) = (grid.width, grid.height);
    let rooms = raster::outlines(labels, w, h, count)
        .into_iter()
        .enumerate()
        .map(|(id, corners)| RoomRegion {
            id: RoomId(id as u16),
            polygon: corners
                .into_iter()
                .map(|(x, y)| grid.origin + Vec2::new(x as f32, y as f32) * grid.resolution_m)
                .collect(),
        })
        .collect();
    let doorways = raster::links(labels, w, h)
        .into_iter()
        .filter_map(|link| doorway(grid, &link, min_door_cells))
        .collect();
    Segmentation {
        origin: grid.origin,
        resolution_m: grid.resolution_m,
        width: w,
        height: h,
        labels: labels
            .iter()
            .zip(&grid.cells)
            .map(|(&l, &c)| (l != NONE && c == CellState::Free).then_some(RoomId(l as u16)))
            .collect(),
        graph: RoomGraph {
            rooms,
            doorways,
            floor_only: true,
        },
        next_id: count as u16,
    }
}

/// Whether a piece of border lies in a wall's opening: beyond at least one of its ends,
/// along it, a thin obstacle (at most [`WALL_MAX_THICKNESS_M`]) runs on for
/// [`WALL_MIN_RUN_M`]. Gaps between desks and tables end in thick blocks on both sides.
fn in_a_wall(grid: &OccupancyGrid, link: &raster::Link) -> bool {
    let w = grid.width;
    let (xs, ys): (Vec<i64>, Vec<i64>) = link
        .cells
        .iter()
        .map(|&i| ((i % w) as i64, (i / w) as i64))
        .unzip();
    let span = |v: &[i64]| (*v.iter().min().unwrap(), *v.iter().max().unwrap());
    let ((x0, x1), (y0, y1)) = (span(&xs), span(&ys));
    let along_x = x1 - x0 >= y1 - y0;
    let mid = |v: &[i64]| v.iter().sum::<i64>() / v.len() as i64;
    // The two ends, each with its outward direction, as (x, y, dx, dy).
    let ends = if along_x {
        let y = mid(&ys);
        [(x0, y, -1, 0), (x1, y, 1, 0)]
    } else {
        let x = mid(&xs);
        [(x, y0, 0, -1), (x, y1, 0, 1)]
    };
    ends.iter()
        .any(|&(x, y, dx, dy)| thin_wall_from(grid, x, y, dx, dy))
}

/// Whether most of a piece of border lies in an opening [`shut_doors`] found (one whose
/// jambs have furniture against them, which [`in_a_wall`] takes for thick blocks).
fn in_a_door(grid: &OccupancyGrid, shut: &[bool], link: &raster::Link) -> bool {
    let is_door = |&&i: &&usize| grid.cells[i] == CellState::Free && !shut[i];
    link.cells.iter().filter(is_door).count() * 2 > link.cells.len()
}

/// The longest a wall may be through, metres: 0.1 m walls read a cell or two thicker.
const WALL_MAX_THICKNESS_M: f32 = 0.3;
/// How far a wall must run on beyond a door's jamb, metres.
const WALL_MIN_RUN_M: f32 = 0.4;

fn thin_wall_from(grid: &OccupancyGrid, x: i64, y: i64, dx: i64, dy: i64) -> bool {
    let blocked = |x: i64, y: i64| blocked_at(grid, x, y);
    let cells = |m: f32| (m / grid.resolution_m).round() as i64;
    // The jamb: the first blocked cell within 0.3 m beyond the end.
    let Some(k0) = (1..=cells(0.3)).find(|&k| blocked(x + k * dx, y + k * dy)) else {
        return false;
    };
    let run = cells(WALL_MIN_RUN_M);
    let (px, py) = (dy, dx); // across the wall
    let thick = cells(WALL_MAX_THICKNESS_M);
    let mut blocked_along = 0;
    let mut thin = 0;
    for k in k0..k0 + run {
        let (cx, cy) = (x + k * dx, y + k * dy);
        if !blocked(cx, cy) {
            continue;
        }
        blocked_along += 1;
        if thickness(grid, (cx, cy), (px, py), thick) <= thick {
            thin += 1;
        }
    }
    // Noise may notch a wall: most of the run blocked, most of it thin.
    blocked_along * 5 >= run * 4 && thin * 3 >= run * 2
}

/// Whether (x, y) is off the floor: not free, or outside the grid.
fn blocked_at(grid: &OccupancyGrid, x: i64, y: i64) -> bool {
    x < 0
        || y < 0
        || x >= grid.width as i64
        || y >= grid.height as i64
        || grid.get(x as usize, y as usize) != CellState::Free
}

/// The blocked cells in a line through `at` along `dir` (the cell itself and up to
/// `max + 1` either side, enough to tell more than `max`).
fn thickness(grid: &OccupancyGrid, at: (i64, i64), dir: (i64, i64), max: i64) -> i64 {
    let extent = |s: i64| {
        (1..=max + 1)
            .take_while(|&j| blocked_at(grid, at.0 + s * j * dir.0, at.1 + s * j * dir.1))
            .count() as i64
    };
    1 + extent(1) + extent(-1)
}

/// A doorway from a piece of border: centred on its cells, as wide as their longer extent.
fn doorway(grid: &OccupancyGrid, link: &raster::Link, min_cells: f32) -> Option<Doorway> {
    let w = grid.width;
    let (xs, ys): (Vec<usize>, Vec<usize>) = link.cells.iter().map(|&i| (i % w, i / w)).unzip();
    let span = |v: &[usize]| v.iter().max().unwrap() - v.iter().min().unwrap() + 1;
    let cells = span(&xs).max(span(&ys));
    if (cells as f32) < min_cells {
        return None;
    }
    let center = link
        .cells
        .iter()
        .map(|&i| grid.center_of(i % w, i / w))
        .sum::<Vec2>()
        / link.cells.len() as f32;
    Some(Doorway {
        a: RoomId(link.a as u16),
        b: RoomId(link.b as u16),
        center,
        width_m: cells as f32 * grid.resolution_m,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A grid of `width_m x height_m` at 0.05 m, all occupied, with free rectangles
    /// `[x0, y0, x1, y1]` in metres.
    pub(crate) fn carve(width_m: f32, height_m: f32, free: &[[f32; 4]]) -> OccupancyGrid {
        let res = 0.05;
        let (w, h) = (
            (width_m / res).round() as usize,
            (height_m / res).round() as usize,
        );
        let mut g = OccupancyGrid::filled(Vec2::ZERO, res, w, h, CellState::Occupied);
        for r in free {
            fill(&mut g, *r, CellState::Free);
        }
        g
    }

    /// Sets the cells whose centres lie in `[x0, y0, x1, y1]`.
    pub(crate) fn fill(g: &mut OccupancyGrid, r: [f32; 4], state: CellState) {
        for y in 0..g.height {
            for x in 0..g.width {
                let c = g.center_of(x, y);
                if c.x > r[0] && c.x < r[2] && c.y > r[1] && c.y < r[3] {
                    g.set(x, y, state);
                }
            }
        }
    }

    /// Two 3 x 3 m rooms side by side, a 0.9 m door in the 0.1 m wall between them.
    pub(crate) fn two_rooms() -> OccupancyGrid {
        carve(
            6.5,
            3.4,
            &[
                [0.2, 0.2, 3.2, 3.2],
                [3.3, 0.2, 6.3, 3.2],
                [3.1, 1.0, 3.4, 1.9],
            ],
        )
    }

    #[test]
    fn two_rooms_and_their_door() {
        let s = segment(&two_rooms(), &SegmentConfig::default());
        assert_eq!(s.graph.rooms.len(), 2);
        assert_eq!(s.graph.doorways.len(), 1);
        let d = &s.graph.doorways[0];
        assert!(d.center.distance(Vec2::new(3.25, 1.45)) < 0.15, "{d:?}");
        assert!((d.width_m - 0.9).abs() < 0.11, "{d:?}");
        let left = s.label_at(Vec2::new(1.0, 1.0)).unwrap();
        let right = s.label_at(Vec2::new(5.0, 1.0)).unwrap();
        assert_ne!(left, right);
        assert!((s.area_m2(left) - 9.0).abs() < 0.3, "{}", s.area_m2(left));
    }

    #[test]
    fn polygons_hold_their_cells() {
        let g = two_rooms();
        let s = segment(&g, &SegmentConfig::default());
        for y in 0..g.height {
            for x in 0..g.width {
                if let Some(id) = s.labels[y * g.width + x] {
                    assert_eq!(
                        s.graph.room_at(g.center_of(x, y)),
                        Some(id),
                        "cell ({x}, {y})"
                    );
                }
            }
        }
        // The room's rectangle and its half of the doorway.
        let v = Vec2::new;
        let left = vec![
            v(0.2, 0.2),
            v(3.2, 0.2),
            v(3.2, 1.0),
            v(3.25, 1.0),
            v(3.25, 1.9),
            v(3.2, 1.9),
            v(3.2, 3.2),
            v(0.2, 3.2),
        ];
        let polygon = &s.graph.rooms[0].polygon;
        assert!(
            polygon
                .iter()
                .zip(&left)
                .all(|(a, b)| a.distance(*b) < 1e-4),
            "{polygon:?}"
        );
    }

    #[test]
    fn a_wide_opening_joins_two_rooms() {
        let g = carve(
            6.5,
            3.4,
            &[
                [0.2, 0.2, 3.2, 3.2],
                [3.3, 0.2, 6.3, 3.2],
                [3.1, 0.5, 3.4, 2.9],
            ],
        );
        assert_eq!(segment(&g, &SegmentConfig::default()).graph.rooms.len(), 1);
    }

    #[test]
    fn a_closet_joins_its_room() {
        // A 1 x 1 m closet off the left room has no core and too little area of its own.
        let g = carve(
            6.5,
            4.5,
            &[
                [0.2, 0.2, 3.2, 3.2],
                [3.3, 0.2, 6.3, 3.2],
                [3.1, 1.0, 3.4, 1.9],
                [1.0, 3.1, 2.0, 4.2],
            ],
        );
        let s = segment(&g, &SegmentConfig::default());
        assert_eq!(s.graph.rooms.len(), 2);
        assert_eq!(
            s.label_at(Vec2::new(1.5, 4.0)),
            s.label_at(Vec2::new(1.0, 1.0))
        );
    }

    #[test]
    fn empty_and_blocked_grids_have_no_rooms() {
        for state in [CellState::Occupied, CellState::Unknown] {
            let g = OccupancyGrid::filled(Vec2::ZERO, 0.05, 20, 10, state);
            let s = segment(&g, &SegmentConfig::default());
            assert!(s.graph.rooms.is_empty() && s.labels.iter().all(Option::is_none));
        }
        let g = OccupancyGrid::filled(Vec2::ZERO, 0.05, 0, 0, CellState::Free);
        assert!(
            segment(&g, &SegmentConfig::default())
                .graph
                .rooms
                .is_empty()
        );
    }

    #[test]
    fn small_rooms_merge_into_the_longest_border() {
        // Label 2 (2 cells) borders 0 along 2 cell sides and 1 along 3.
        let mut labels = vec![0, 0, 2, 1, 0, 0, 2, 1, 0, 0, 1, 1];
        merge_small_rooms(&mut labels, 4, 3, 3);
        assert_eq!(labels, vec![0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1]);
    }

    #[test]
    fn a_small_unknown_patch_does_not_split_a_room() {
        // A 5 x 2 m room with a 0.3 x 1.3 m unknown patch across its middle, 0.35 m from
        // either wall: without hole filling its cores would be two.
        let mut g = carve(5.4, 2.4, &[[0.2, 0.2, 5.2, 2.2]]);
        fill(&mut g, [2.55, 0.55, 2.85, 1.85], CellState::Unknown);
        let s = segment(&g, &SegmentConfig::default());
        assert_eq!(s.graph.rooms.len(), 1);
        assert_eq!(
            s.label_at(Vec2::new(2.7, 1.0)),
            None,
            "unknown cells stay unlabelled"
        );
        // Hole filling alone: without it (and without joining through furniture gaps,
        // which would join the halves for another reason) the cores are two.
        let off = SegmentConfig {
            max_hole_area_m2: 0.0,
            max_doorway_width_m: 0.0,
            ..Default::default()
        };
        assert_eq!(segment(&g, &off).graph.rooms.len(), 2);
    }

    #[test]
    fn a_row_of_desks_does_not_split_a_room_but_a_wall_does() {
        // A 6 x 4 m office with a row of 0.8 m desks across it, 0.8 m gaps between them:
        // the gaps end in thick blocks, so they are no doors.
        let mut g = carve(6.4, 4.4, &[[0.2, 0.2, 6.2, 4.2]]);
        for k in 0..3 {
            let y = 0.2 + 0.8 + k as f32 * 1.6;
            fill(&mut g, [2.8, y, 3.6, y + 0.8], CellState::Occupied);
        }
        let joined = segment(&g, &SegmentConfig::default());
        assert_eq!(joined.graph.rooms.len(), 1, "{:?}", joined.graph.doorways);
        let split = segment(
            &g,
            &SegmentConfig {
                max_doorway_width_m: 0.0,
                ..Default::default()
            },
        );
        assert!(
            split.graph.rooms.len() >= 2,
            "the desks do cut the cores apart"
        );
        // The same room cut by a 0.1 m wall with a 0.9 m door stays two rooms.
        let mut walled = carve(6.4, 4.4, &[[0.2, 0.2, 6.2, 4.2]]);
        fill(&mut walled, [3.15, 0.2, 3.25, 4.2], CellState::Occupied);
        fill(&mut walled, [3.1, 1.5, 3.3, 2.4], CellState::Free);
        assert_eq!(
            segment(&walled, &SegmentConfig::default())
                .graph
                .rooms
                .len(),
            2
        );
    }

    /// A corridor and, through a 1.0 m door in a 0.1 m wall, a 4 x 4 m room whose table
    /// leaves 0.9 m around it and whose cabinets stand 0.15 m either side of the door.
    fn corridor_and_a_room_round_its_table() -> OccupancyGrid {
        let mut g = carve(
            8.4,
            6.3,
            &[
                [0.2, 4.2, 8.2, 6.1],
                [0.2, 0.2, 4.2, 4.1],
                [1.5, 4.0, 2.5, 4.3],
            ],
        );
        fill(&mut g, [1.1, 1.1, 3.3, 3.2], CellState::Occupied);
        fill(&mut g, [0.8, 3.8, 1.35, 4.1], CellState::Occupied);
        fill(&mut g, [2.65, 3.8, 3.2, 4.1], CellState::Occupied);
        g
    }

    #[test]
    fn a_room_with_no_core_of_its_own_is_not_flooded_through_its_door() {
        let g = corridor_and_a_room_round_its_table();
        let s = segment(&g, &SegmentConfig::default());
        assert_eq!(s.graph.rooms.len(), 2, "{:?}", s.graph.doorways);
        assert_eq!(s.graph.doorways.len(), 1);
        let d = &s.graph.doorways[0];
        assert!(d.center.distance(Vec2::new(2.0, 4.15)) < 0.2, "{d:?}");
        let (corridor, room) = (
            s.label_at(Vec2::new(6.0, 5.0)),
            s.label_at(Vec2::new(0.5, 0.5)),
        );
        assert!(corridor.is_some() && room.is_some() && corridor != room);
        assert_eq!(s.label_at(Vec2::new(3.9, 3.6)), room, "the room is whole");
    }

    #[test]
    fn doors_are_shut_only_in_walls() {
        let g = corridor_and_a_room_round_its_table();
        let free: Vec<bool> = g.cells.iter().map(|&c| c == CellState::Free).collect();
        let shut = shut_doors(&g, &free, 1.3).both;
        let is_shut = |x: f32, y: f32| {
            let (cx, cy) = g.cell_of(Vec2::new(x, y)).unwrap();
            free[cy * g.width + cx] && !shut[cy * g.width + cx]
        };
        assert!(is_shut(2.0, 4.15), "the door in the wall");
        assert!(
            !is_shut(0.65, 2.0),
            "the gap between the table and the wall"
        );
        assert!(!is_shut(2.0, 3.95), "the gap between the cabinets");
    }

    #[test]
    fn config_reads_from_toml_with_defaults() {
        let c: SegmentConfig = toml::from_str("door_closing_radius_m = 0.6").unwrap();
        assert_eq!(c.door_closing_radius_m, 0.6);
        assert_eq!(
            c.min_room_area_m2,
            SegmentConfig::default().min_room_area_m2
        );
        assert!(toml::from_str::<SegmentConfig>("radius = 1").is_err());
    }
}
