//! Routes the wheelchair can actually drive: A* over (cell, heading) with the chair's
//! rectangle checked at every state, turning in place and reversing allowed.
//!
//! [`crate::nav_grid`] plans for a disc, which keeps base_link clear but says nothing
//! about where a 1.1 m × 0.7 m chair can turn round: a disc path happily leads into a
//! pocket the chair can enter forwards and never turn in. Here a state is a grid cell and
//! one of 16 headings (the directions of the 16-neighbourhood, so every straight move ends
//! exactly on a cell centre). Moves are one step forward or back along the heading, or a
//! turn in place to the next heading; a state is allowed when the footprint keeps
//! `margin_m` from every obstacle (the same perimeter measure the footprint guard uses,
//! so planned motion is not vetoed). Costs are seconds: reversing is slow and penalised,
//! turning costs its time, and driving near obstacles costs extra so routes keep to the
//! middle of doorways.
//!
//! The lattice path is then shortened: runs of small steps become straight legs wherever
//! the footprint swept along the straight line, and the turns in place at both its ends,
//! stay clear. The result is a [`Route`]: turn to a heading, drive straight (forward or in
//! reverse) to a point, and so on; [`crate::follower::RouteFollower`] drives it.

use crate::footprint_guard::footprint_clearance_m;
use crate::nav_grid::{NavError, NavGrid};
use garvey_core::frames::Pose2;
use garvey_core::geometry::point_segment_distance;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The 16 headings: directions of the 16-neighbourhood, counter-clockwise from +x.
const STEPS: [(i32, i32); 16] = [
    (1, 0),
    (2, 1),
    (1, 1),
    (1, 2),
    (0, 1),
    (-1, 2),
    (-1, 1),
    (-2, 1),
    (-1, 0),
    (-2, -1),
    (-1, -1),
    (-1, -2),
    (0, -1),
    (1, -2),
    (1, -1),
    (2, -1),
];
const HEADINGS: usize = STEPS.len();
/// Cached footprint clearances: each heading and the midpoint to the next one.
const ANGLES: usize = 2 * HEADINGS;
/// Lattice states are checked at their ends only (and turns at their middle): they keep
/// this much more than the margin, so the motion between keeps the margin.
const LATTICE_SLACK_M: f32 = 0.015;
/// A cache slot not computed yet. Every "nothing yet" is all-zero bits, so the planner's
/// arrays come from zeroed pages the OS hands out as a search first touches them: a 40 m
/// open map (800 x 800 lattice cells, 150 MB of state) costs nothing to build, where
/// filling it took half a second on each map update and dropped the camera's frames.
const UNKNOWN: u8 = 0;

/// The 8 neighbours of lattice cell `i` on a `w` x `h` lattice, with their step lengths
/// in cells, in `NEIGHBOURS_8` order.
fn lattice_neighbours(i: usize, w: usize, h: usize) -> impl Iterator<Item = (usize, f32)> {
    let (x, y) = ((i % w) as i64, (i / w) as i64);
    crate::nav_grid::NEIGHBOURS_8
        .into_iter()
        .filter_map(move |(dx, dy, len)| {
            let (nx, ny) = (x + dx, y + dy);
            (nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h)
                .then(|| (ny as usize * w + nx as usize, len))
        })
}

/// Whether the start state (its lattice cell's centre `c`, its heading allowed or not)
/// already ends a search for `goal`: then nothing else needs to fit there.
fn c0_is_goal(c: Vec2, goal: &RouteGoal, heading_ok: bool) -> bool {
    heading_ok && c.distance(goal.position) <= goal.tolerance_m
}

fn heading_angle(k: usize) -> f32 {
    let (x, y) = STEPS[k % HEADINGS];
    (y as f32).atan2(x as f32)
}

/// Angle `a` of the cache: heading `a / 2`, or the midpoint between it and the next.
fn cache_angle(a: usize) -> f32 {
    let k = a / 2;
    if a.is_multiple_of(2) {
        heading_angle(k)
    } else {
        let (p, q) = (heading_angle(k), heading_angle(k + 1));
        p + crate::follower::wrap_angle(q - p) * 0.5
    }
}

/// The heading nearest to a yaw.
fn nearest_heading(yaw: f32) -> usize {
    (0..HEADINGS)
        .min_by(|&a, &b| {
            let da = crate::follower::wrap_angle(heading_angle(a) - yaw).abs();
            let db = crate::follower::wrap_angle(heading_angle(b) - yaw).abs();
            da.total_cmp(&db)
        })
        .unwrap_or(0)
}

/// Route planner settings (`[plugins.planner.route]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteConfig {
    /// Clearance the footprint keeps from obstacles along a planned route, metres (at
    /// least the guard's margin, or the guard would veto the route).
    pub margin_m: f32,
    /// Speed assumed driving forward, m/s.
    pub forward_mps: f32,
    /// Speed assumed reversing, m/s.
    pub reverse_mps: f32,
    /// Reversing costs this many times its time (the camera does not see behind).
    pub reverse_penalty: f32,
    /// Turn rate assumed turning in place, rad/s.
    pub turn_rps: f32,
    /// Extra cost per turn step, seconds (stopping and starting).
    pub turn_overhead_s: f32,
    /// Extra cost factor for driving with no spare clearance; fades out over 0.3 m.
    pub near_obstacle_penalty: f32,
    /// Heuristic weight (1 = optimal A*, more = faster and a little longer).
    pub heuristic_weight: f32,
    /// States expanded at most before the goal counts as unreachable.
    pub max_expansions: usize,
    /// Lattice cell edge, metres (finer than the map's 0.1 m cells: a 0.7 m chair in a
    /// 1.0 m doorway has 0.15 m to spare each side, less than a map cell).
    pub resolution_m: f32,
}

impl Default for RouteConfig {
    fn default() -> Self {
        Self {
            margin_m: 0.1,
            forward_mps: 0.5,
            reverse_mps: 0.15,
            reverse_penalty: 3.0,
            turn_rps: 0.6,
            turn_overhead_s: 0.15,
            near_obstacle_penalty: 1.0,
            heuristic_weight: 1.3,
            max_expansions: 400_000,
            resolution_m: 0.05,
        }
    }
}

/// Where a route should end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteGoal {
    /// Base_link position wanted, map metres.
    pub position: Vec2,
    /// Any position this close counts, metres.
    pub tolerance_m: f32,
    /// Heading wanted at the end, if any.
    pub yaw: Option<f32>,
}

// The route itself is core's contract between planners and the navigation layer.
pub use garvey_core::ecs::{Leg, Route};

/// The planner, with its cache of footprint clearances per cell and heading (valid while
/// the grid it was built for does not change: call [`RoutePlanner::invalidate`] after
/// adding obstacles).
#[derive(Debug, Clone)]
pub struct RoutePlanner {
    /// Settings.
    pub config: RouteConfig,
    /// Footprint, length × width, metres, centred on base_link.
    pub footprint_m: [f32; 2],
    origin: Vec2,
    res: f32,
    width: usize,
    height: usize,
    /// Clearance in centimetres plus one (255 = 2.54 m or more), `UNKNOWN` when not
    /// computed.
    cache: Vec<u8>,
    /// Search state, kept between plans (only the touched entries are reset): the cost so
    /// far, 0 for a state not reached (every move costs time, so only the start has 0,
    /// and it is closed before anything compares against it), ...
    g: Vec<f32>,
    /// ... the state it was reached from, and how.
    parent: Vec<u32>,
    moves: Vec<u8>,
    closed: Vec<bool>,
    touched: Vec<u32>,
}

/// How a lattice state was reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Move {
    Start,
    Forward,
    Backward,
    Turn,
}

/// The route planner's heuristic: a Dijkstra from the goal region over the lattice cells a
/// disc fits in, run only as far as the search has asked. The search asks near its start
/// and along its way, so on a large map most cells are never settled (a 3 m route on the
/// 40 m open map settled all 640,000 before). Paused and resumed, the Dijkstra pops the
/// same cells in the same order as a full run, so every value, and every route, is the
/// one the full field gave.
struct GoalDistances<'n> {
    nav: &'n NavGrid,
    origin: Vec2,
    res: f32,
    width: usize,
    height: usize,
    radius_m: f32,
    step_s: f32,
    d: Vec<f32>,
    settled: Vec<bool>,
    /// Whether the disc fits in a cell: 0 not computed yet, 1 yes, 2 no.
    open: Vec<u8>,
    /// The goal region's cells the disc fits in, where the Dijkstra starts.
    seeds: Vec<usize>,
    heap: BinaryHeap<Reverse<(u32, usize)>>,
}

impl GoalDistances<'_> {
    fn is_open(&mut self, i: usize) -> bool {
        if self.open[i] == 0 {
            let c = self.origin
                + (Vec2::new((i % self.width) as f32, (i / self.width) as f32) + 0.5) * self.res;
            self.open[i] = if self.nav.obstacle_distance_smooth(c) >= self.radius_m {
                1
            } else {
                2
            };
        }
        self.open[i] == 1
    }

    /// Travel seconds from cell `i` to the goal region, `f32::INFINITY` where no disc
    /// gets there.
    fn get(&mut self, i: usize) -> f32 {
        if !self.settled[i] && self.is_open(i) {
            while !self.settled[i] && self.settle_next().is_some() {}
        }
        if self.settled[i] {
            self.d[i]
        } else {
            f32::INFINITY
        }
    }

    /// Whether any cell of `wanted` (cells of the lattice) is reachable, settling no
    /// further than the first of them. Asked first, before any [`Self::get`].
    ///
    /// A flood from `wanted` over the cells a disc fits in runs in step with the Dijkstra:
    /// when the start is boxed in, the flood runs out, and if it met no goal cell nothing
    /// connects them, which is known after a few of its cells rather than after the
    /// Dijkstra has settled everything reachable from the goal (a 40 m open map: 640,000
    /// cells, 1.7 s). The answer is the Dijkstra's either way.
    fn any_reachable(&mut self, wanted: &[usize]) -> bool {
        let mut is_wanted = vec![false; self.d.len()];
        let mut flooded = vec![false; self.d.len()];
        let mut queue = std::collections::VecDeque::new();
        for &i in wanted {
            is_wanted[i] = true;
            if self.is_open(i) && !flooded[i] {
                flooded[i] = true;
                queue.push_back(i);
            }
        }
        let mut flooding = true;
        loop {
            match self.settle_next() {
                Some(i) if is_wanted[i] => return true,
                Some(_) => {}
                None => return false,
            }
            if flooding && !self.flood_step(&mut queue, &mut flooded) {
                // Every cell connected to the wanted ones is flooded: a goal cell among
                // them, and the Dijkstra gets there; none, and it never will.
                if !self.seeds.iter().any(|&g| flooded[g]) {
                    return false;
                }
                flooding = false;
            }
        }
    }

    /// One cell of the flood expanded; `false` once the flood has run out.
    fn flood_step(
        &mut self,
        queue: &mut std::collections::VecDeque<usize>,
        flooded: &mut [bool],
    ) -> bool {
        let Some(i) = queue.pop_front() else {
            return false;
        };
        for (n, _) in lattice_neighbours(i, self.width, self.height) {
            if !flooded[n] && self.is_open(n) {
                flooded[n] = true;
                queue.push_back(n);
            }
        }
        true
    }

    /// One Dijkstra step: settles the nearest cell not settled yet and says which; `None`
    /// once none is left.
    fn settle_next(&mut self) -> Option<usize> {
        while let Some(Reverse((dm, i))) = self.heap.pop() {
            // Stale when the cell was pushed again nearer. Compared as keys: the key read
            // back as seconds misses `d` by more than any fixed epsilon beyond 8 s (f32),
            // and dropped every other cell there, so far goals looked unreachable.
            if self.settled[i] || dm > heap_key(self.d[i]) {
                continue;
            }
            let di = self.d[i];
            self.settled[i] = true;
            for (n, len) in lattice_neighbours(i, self.width, self.height) {
                if !self.is_open(n) {
                    continue;
                }
                let nd = di + len * self.step_s;
                if nd + 1e-6 < self.d[n] {
                    self.d[n] = nd;
                    self.heap.push(Reverse((heap_key(nd), n)));
                }
            }
            return Some(i);
        }
        None
    }
}

/// A travel time's key in the searches' heaps (the heuristic's Dijkstra, the lattice A*):
/// whole milliseconds.
fn heap_key(seconds: f32) -> u32 {
    (seconds * 1e3) as u32
}

impl Move {
    /// The move a `moves` entry holds (`Move as u8`).
    fn from_code(code: u8) -> Move {
        match code {
            1 => Move::Forward,
            2 => Move::Backward,
            3 => Move::Turn,
            _ => Move::Start,
        }
    }
}

impl RoutePlanner {
    /// A planner for `nav`'s grid.
    pub fn new(nav: &NavGrid, footprint_m: [f32; 2], config: RouteConfig) -> Self {
        let res = if config.resolution_m.is_finite() && config.resolution_m > 0.0 {
            config.resolution_m.min(nav.resolution_m)
        } else {
            nav.resolution_m
        };
        let width = (nav.width as f32 * nav.resolution_m / res).ceil() as usize;
        let height = (nav.height as f32 * nav.resolution_m / res).ceil() as usize;
        let n = width * height * HEADINGS;
        Self {
            config,
            footprint_m,
            origin: nav.origin,
            res,
            width,
            height,
            cache: vec![UNKNOWN; width * height * ANGLES],
            g: vec![0.0; n],
            parent: vec![0; n],
            moves: vec![0; n],
            closed: vec![false; n],
            touched: Vec::new(),
        }
    }

    /// The centre of lattice cell `c` (an index).
    fn center(&self, c: usize) -> Vec2 {
        self.origin + (Vec2::new((c % self.width) as f32, (c / self.width) as f32) + 0.5) * self.res
    }

    /// The lattice cell holding `p`.
    fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.res;
        (q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < self.width && (q.y as usize) < self.height)
            .then_some((q.x as usize, q.y as usize))
    }

    /// Forgets cached clearances (the grid changed).
    pub fn invalidate(&mut self) {
        // A fresh zeroed allocation, not a fill: untouched pages stay untouched.
        self.cache = vec![UNKNOWN; self.cache.len()];
    }

    /// Footprint clearance of the chair at the centre of cell `c` facing cache angle `a`.
    fn clearance(&mut self, nav: &NavGrid, c: usize, a: usize) -> f32 {
        let slot = c * ANGLES + a;
        let v = self.cache[slot];
        if v != UNKNOWN {
            return (v - 1) as f32 * 0.01;
        }
        let p = self.center(c);
        let [len, wid] = self.footprint_m;
        let d = footprint_clearance_m(nav, Pose2::new(p.x, p.y, cache_angle(a)), len, wid);
        let q = (d * 100.0).floor().clamp(0.0, 254.0) as u8;
        self.cache[slot] = q + 1;
        q as f32 * 0.01
    }

    fn pose_clearance(&self, nav: &NavGrid, p: Vec2, yaw: f32) -> f32 {
        let [len, wid] = self.footprint_m;
        footprint_clearance_m(nav, Pose2::new(p.x, p.y, yaw), len, wid)
    }

    /// Whether turning in place at `p` from `from` to `to` (the short way) keeps `need`.
    fn turn_clear(&self, nav: &NavGrid, p: Vec2, from: f32, to: f32, need: f32) -> bool {
        let delta = crate::follower::wrap_angle(to - from);
        let n = (delta.abs() / 0.08).ceil().max(1.0) as usize;
        (0..=n).all(|i| self.pose_clearance(nav, p, from + delta * i as f32 / n as f32) >= need)
    }

    /// Whether driving straight from `a` to `b` facing `yaw` keeps `need_at` everywhere.
    fn drive_clear(
        &self,
        nav: &NavGrid,
        a: Vec2,
        b: Vec2,
        yaw: f32,
        need_at: &dyn Fn(Vec2) -> f32,
    ) -> bool {
        let n = (a.distance(b) / 0.04).ceil().max(1.0) as usize;
        (0..=n).all(|i| {
            let q = a.lerp(b, i as f32 / n as f32);
            self.pose_clearance(nav, q, yaw) >= need_at(q)
        })
    }

    /// Travel seconds to the goal region for a disc of radius `radius_m` (an admissible
    /// heuristic: every footprint-clear state's centre is at least that far from
    /// obstacles), per cell, computed as the search asks for them ([`GoalDistances`]).
    fn heuristic<'n>(
        &self,
        nav: &'n NavGrid,
        goal: &RouteGoal,
        radius_m: f32,
    ) -> GoalDistances<'n> {
        let (w, h) = (self.width, self.height);
        let mut field = GoalDistances {
            nav,
            origin: self.origin,
            res: self.res,
            width: w,
            height: h,
            radius_m,
            step_s: self.res / self.config.forward_mps,
            d: vec![f32::INFINITY; w * h],
            settled: vec![false; w * h],
            open: vec![0; w * h],
            seeds: Vec::new(),
            heap: BinaryHeap::new(),
        };
        let r = (goal.tolerance_m / self.res).ceil() as i64 + 1;
        if let Some(g) = self.cell_of(goal.position) {
            for dy in -r..=r {
                for dx in -r..=r {
                    let (x, y) = (g.0 as i64 + dx, g.1 as i64 + dy);
                    if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
                        continue;
                    }
                    let i = y as usize * w + x as usize;
                    let c = self.center(i);
                    if c.distance(goal.position) <= goal.tolerance_m && field.is_open(i) {
                        field.d[i] = 0.0;
                        field.seeds.push(i);
                        field.heap.push(Reverse((0u32, i)));
                    }
                }
            }
        }
        field
    }

    /// Whether some lattice state in the goal region, at an allowed heading, has the
    /// clearance a search needs to arrive there (`need_at` plus the slack): when none has,
    /// no search can end there, and saying so at once spares one that would expand every
    /// state it reaches first (`max_expansions` of them, a second and a half on the
    /// robot's open map).
    fn goal_state_fits(
        &mut self,
        nav: &NavGrid,
        goal: &RouteGoal,
        need_at: &dyn Fn(Vec2) -> f32,
        yaw_ok: &dyn Fn(usize) -> bool,
    ) -> bool {
        let Some(g) = self.cell_of(goal.position) else {
            return false;
        };
        let r = (goal.tolerance_m / self.res).ceil() as i64 + 1;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (g.0 as i64 + dx, g.1 as i64 + dy);
                if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
                    continue;
                }
                let c = y as usize * self.width + x as usize;
                let p = self.center(c);
                if p.distance(goal.position) > goal.tolerance_m {
                    continue;
                }
                let need = need_at(p) + LATTICE_SLACK_M;
                if (0..HEADINGS).any(|k| yaw_ok(k) && self.clearance(nav, c, 2 * k) >= need) {
                    return true;
                }
            }
        }
        false
    }

    /// Plans a route from `start` to `goal`. Near the start (0.5 m) the footprint may be
    /// as close to obstacles as it already is, so a chair parked tight can still leave.
    pub fn plan(
        &mut self,
        nav: &NavGrid,
        start: Pose2,
        goal: RouteGoal,
    ) -> Result<Route, NavError> {
        let cfg = self.config;
        let (w, h) = (self.width, self.height);
        let unreachable = || NavError::Unreachable {
            sx: start.x,
            sy: start.y,
            gx: goal.position.x,
            gy: goal.position.y,
            clearance_m: cfg.margin_m,
        };
        let start_p = Vec2::new(start.x, start.y);
        let Some(c0) = self.cell_of(start_p) else {
            return Err(NavError::StartBlocked {
                x: start.x,
                y: start.y,
                radius_m: 0.0,
                clearance_m: cfg.margin_m,
            });
        };
        let [len, wid] = self.footprint_m;
        let start_clear = footprint_clearance_m(nav, start, len, wid);
        let relaxed = cfg.margin_m.min(start_clear - 0.02).max(0.0);
        let need_at = |p: Vec2| {
            if p.distance(start_p) < 0.5 {
                relaxed
            } else {
                cfg.margin_m
            }
        };
        // Every clear state's centre keeps half the width plus the margin, less a cell of
        // quantisation; the start's neighbourhood may be tighter.
        let radius = (wid * 0.5 + relaxed - self.res).max(0.0);
        let yaw_ok = |k: usize| {
            goal.yaw
                .is_none_or(|y| crate::follower::wrap_angle(heading_angle(k) - y).abs() <= 0.3)
        };
        let start_is_goal = c0_is_goal(
            self.center(c0.1 * w + c0.0),
            &goal,
            yaw_ok(nearest_heading(start.yaw)),
        );
        if !start_is_goal && !self.goal_state_fits(nav, &goal, &need_at, &yaw_ok) {
            return Err(unreachable());
        }
        let mut hfield = self.heuristic(nav, &goal, radius);
        let reach = (0.5 / self.res).ceil() as i64;
        let near_start: Vec<usize> = (-reach..=reach)
            .flat_map(|dy| (-reach..=reach).map(move |dx| (c0.0 as i64 + dx, c0.1 as i64 + dy)))
            .filter(|&(x, y)| x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h)
            .map(|(x, y)| y as usize * w + x as usize)
            .collect();
        if !hfield.any_reachable(&near_start) {
            return Err(unreachable());
        }
        let (origin, res) = (self.origin, self.res);
        let mut hval = |c: usize| {
            let v = hfield.get(c);
            if v.is_finite() {
                v * cfg.heuristic_weight
            } else {
                // Only the start's tight neighbourhood: straight-line time.
                let p = origin + (Vec2::new((c % w) as f32, (c / w) as f32) + 0.5) * res;
                p.distance(goal.position) / cfg.forward_mps * cfg.heuristic_weight
            }
        };
        let center = |c: usize| origin + (Vec2::new((c % w) as f32, (c / w) as f32) + 0.5) * res;
        let goal_cell_ok = |c: usize| center(c).distance(goal.position) <= goal.tolerance_m;
        // Reset what the last plan touched.
        for &t in &self.touched {
            let t = t as usize;
            self.g[t] = 0.0;
            self.parent[t] = 0;
            self.moves[t] = 0;
            self.closed[t] = false;
        }
        self.touched.clear();
        let mut g = std::mem::take(&mut self.g);
        let mut parent = std::mem::take(&mut self.parent);
        let mut moves = std::mem::take(&mut self.moves);
        let mut closed = std::mem::take(&mut self.closed);
        let mut touched = std::mem::take(&mut self.touched);
        let mut heap: BinaryHeap<Reverse<(u32, u32)>> = BinaryHeap::new();
        let k0 = nearest_heading(start.yaw);
        let s0 = (c0.1 * w + c0.0) * HEADINGS + k0;
        g[s0] = 0.0;
        touched.push(s0 as u32);
        heap.push(Reverse((heap_key(hval(c0.1 * w + c0.0)), s0 as u32)));
        let turn_s = |k: usize, k2: usize| {
            crate::follower::wrap_angle(heading_angle(k2) - heading_angle(k)).abs() / cfg.turn_rps
                + cfg.turn_overhead_s
        };
        let mut found = None;
        let mut expansions = 0usize;
        while let Some(Reverse((_, s))) = heap.pop() {
            let s = s as usize;
            let (c, k) = (s / HEADINGS, s % HEADINGS);
            if closed[s] {
                continue;
            }
            closed[s] = true;
            let gs = g[s];
            expansions += 1;
            if expansions > cfg.max_expansions {
                break;
            }
            if goal_cell_ok(c) && yaw_ok(k) {
                found = Some(s);
                break;
            }
            let (x, y) = ((c % w) as i64, (c / w) as i64);
            let mut push = |s2: usize, cost: f32, mv: Move, heap: &mut BinaryHeap<_>| {
                let ng = gs + cost;
                let reached = g[s2] > 0.0;
                if !closed[s2] && (!reached || ng + 1e-6 < g[s2]) {
                    if !reached {
                        touched.push(s2 as u32);
                    }
                    g[s2] = ng;
                    parent[s2] = s as u32;
                    moves[s2] = mv as u8;
                    let f = ng + hval(s2 / HEADINGS);
                    heap.push(Reverse((heap_key(f), s2 as u32)));
                }
            };
            // Straight moves, forward and back.
            let (dx, dy) = STEPS[k];
            let step_m = ((dx * dx + dy * dy) as f32).sqrt() * res;
            for (sign, mv) in [(1i64, Move::Forward), (-1, Move::Backward)] {
                let (nx, ny) = (x + sign * dx as i64, y + sign * dy as i64);
                if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                    continue;
                }
                let n = ny as usize * w + nx as usize;
                let clear = self.clearance(nav, n, 2 * k);
                let need = need_at(center(n)) + LATTICE_SLACK_M;
                if clear < need {
                    continue;
                }
                let spare = ((clear - cfg.margin_m) / 0.3).clamp(0.0, 1.0);
                let slow = 1.0 + cfg.near_obstacle_penalty * (1.0 - spare);
                let cost = match mv {
                    Move::Forward => step_m / cfg.forward_mps * slow,
                    _ => step_m / cfg.reverse_mps * cfg.reverse_penalty * slow,
                };
                push(n * HEADINGS + k, cost, mv, &mut heap);
            }
            // Turns in place to the neighbouring headings.
            let need = need_at(center(c)) + LATTICE_SLACK_M;
            for k2 in [(k + 1) % HEADINGS, (k + HEADINGS - 1) % HEADINGS] {
                let mid = if k2 == (k + 1) % HEADINGS {
                    2 * k + 1
                } else {
                    (2 * k + ANGLES - 1) % ANGLES
                };
                if self.clearance(nav, c, 2 * k2) < need || self.clearance(nav, c, mid) < need {
                    continue;
                }
                push(c * HEADINGS + k2, turn_s(k, k2), Move::Turn, &mut heap);
            }
        }
        let result = found.map(|end| {
            let mut states = vec![(end, Move::from_code(moves[end]))];
            let mut s = end;
            while s != s0 {
                s = parent[s] as usize;
                states.push((s, Move::from_code(moves[s])));
            }
            states.reverse();
            (states, g[end])
        });
        (self.g, self.parent, self.moves, self.closed, self.touched) =
            (g, parent, moves, closed, touched);
        let Some((states, cost_s)) = result else {
            return Err(unreachable());
        };
        let legs = self.shorten(nav, start, &states, goal.yaw, &need_at);
        Ok(Route {
            start,
            legs,
            cost_s,
        })
    }

    /// Turns the lattice path into few legs (see the module doc).
    fn shorten(
        &self,
        nav: &NavGrid,
        start: Pose2,
        states: &[(usize, Move)],
        goal_yaw: Option<f32>,
        need_at: &dyn Fn(Vec2) -> f32,
    ) -> Vec<Leg> {
        // Positions where the chair drives from, with the heading it leaves with and
        // whether it reverses to the next one.
        struct Node {
            p: Vec2,
            leave_yaw: f32,
            reverse: bool,
        }
        let mut nodes: Vec<Node> = Vec::new();
        let mut last_heading = states[0].0 % HEADINGS;
        for (i, &(s, mv)) in states.iter().enumerate() {
            let (c, k) = (s / HEADINGS, s % HEADINGS);
            let p = self.center(c);
            if i == 0 {
                nodes.push(Node {
                    p: Vec2::new(start.x, start.y),
                    leave_yaw: heading_angle(k),
                    reverse: false,
                });
                continue;
            }
            match mv {
                Move::Turn | Move::Start => {
                    if let Some(n) = nodes.last_mut() {
                        n.leave_yaw = heading_angle(k);
                    }
                }
                Move::Forward | Move::Backward => {
                    if let Some(n) = nodes.last_mut() {
                        n.reverse = mv == Move::Backward;
                        n.leave_yaw = heading_angle(k);
                    }
                    nodes.push(Node {
                        p,
                        leave_yaw: heading_angle(k),
                        reverse: false,
                    });
                }
            }
            last_heading = k;
        }
        let final_lattice_yaw = heading_angle(last_heading);
        let mut legs = Vec::new();
        let mut yaw = start.yaw;
        let facing = |a: Vec2, b: Vec2, reverse: bool| {
            let d = b - a;
            crate::follower::wrap_angle(
                d.y.atan2(d.x) + if reverse { std::f32::consts::PI } else { 0.0 },
            )
        };
        let mut i = 0;
        let n = nodes.len();
        while i + 1 < n {
            let reverse = nodes[i].reverse;
            // The run of moves in the same direction.
            let mut run_end = i + 1;
            while run_end + 1 < n && nodes[run_end].reverse == reverse {
                run_end += 1;
            }
            let mut chosen = i + 1;
            let mut chosen_yaw = nodes[i].leave_yaw;
            for j in (i + 2..=run_end.min(i + 80)).rev() {
                let (a, b) = (nodes[i].p, nodes[j].p);
                let ty = facing(a, b, reverse);
                let next_yaw = if j + 1 < n {
                    nodes[j].leave_yaw
                } else {
                    goal_yaw.unwrap_or(ty)
                };
                if self.turn_clear(nav, a, yaw, ty, need_at(a))
                    && self.drive_clear(nav, a, b, ty, need_at)
                    && (j + 1 == n && goal_yaw.is_none()
                        || self.turn_clear(nav, b, ty, next_yaw, need_at(b)))
                {
                    chosen = j;
                    chosen_yaw = ty;
                    break;
                }
            }
            if crate::follower::wrap_angle(chosen_yaw - yaw).abs() > 0.02 {
                legs.push(Leg::Turn { yaw: chosen_yaw });
            }
            legs.push(Leg::Drive {
                to: nodes[chosen].p,
                reverse,
            });
            yaw = chosen_yaw;
            // Where the next leg's turn is not clear from here, turn as the lattice did.
            if chosen + 1 < n {
                let next = nodes[chosen].leave_yaw;
                let p = nodes[chosen].p;
                if !self.turn_clear(nav, p, yaw, next, need_at(p)) {
                    legs.push(Leg::Turn { yaw: next });
                    yaw = next;
                }
            }
            i = chosen;
        }
        let end_p = nodes.last().map_or(Vec2::new(start.x, start.y), |n| n.p);
        let end_yaw = match goal_yaw {
            Some(gy) if self.turn_clear(nav, end_p, yaw, gy, need_at(end_p)) => Some(gy),
            Some(_) => Some(final_lattice_yaw),
            None if legs.is_empty() => Some(final_lattice_yaw),
            None => None,
        };
        if let Some(ey) = end_yaw
            && crate::follower::wrap_angle(ey - yaw).abs() > 0.02
        {
            legs.push(Leg::Turn { yaw: ey });
        }
        self.merge(nav, start, legs, need_at)
    }

    /// Joins collinear drives in the same direction, and turns that follow each other
    /// where the direct turn is clear.
    fn merge(
        &self,
        nav: &NavGrid,
        start: Pose2,
        legs: Vec<Leg>,
        need_at: &dyn Fn(Vec2) -> f32,
    ) -> Vec<Leg> {
        let mut out: Vec<Leg> = Vec::new();
        let mut at = Vec2::new(start.x, start.y);
        // Position and heading before the last leg pushed.
        let mut before: Vec<(Vec2, f32)> = Vec::new();
        let mut yaw = start.yaw;
        for leg in legs {
            match (out.last().copied(), leg) {
                (Some(Leg::Turn { .. }), Leg::Turn { yaw: y2 }) => {
                    let (p, y0) = *before.last().unwrap();
                    if self.turn_clear(nav, p, y0, y2, need_at(p)) {
                        *out.last_mut().unwrap() = Leg::Turn { yaw: y2 };
                        yaw = y2;
                        continue;
                    }
                }
                (
                    Some(Leg::Drive {
                        to: t1,
                        reverse: r1,
                    }),
                    Leg::Drive {
                        to: t2,
                        reverse: r2,
                    },
                ) if r1 == r2 => {
                    let (p, _) = *before.last().unwrap();
                    let (d1, d2) = ((t1 - p).normalize_or_zero(), (t2 - t1).normalize_or_zero());
                    if d1.dot(d2) > 0.9995 {
                        *out.last_mut().unwrap() = Leg::Drive {
                            to: t2,
                            reverse: r2,
                        };
                        at = t2;
                        continue;
                    }
                }
                _ => {}
            }
            before.push((at, yaw));
            match leg {
                Leg::Turn { yaw: y } => yaw = y,
                Leg::Drive { to, reverse } => {
                    let d = to - at;
                    if d.length() > 1e-4 {
                        yaw = crate::follower::wrap_angle(
                            d.y.atan2(d.x) + if reverse { std::f32::consts::PI } else { 0.0 },
                        );
                    }
                    at = to;
                }
            }
            out.push(leg);
        }
        out
    }
}

/// Goal cells tried by [`route_within_reach`] after the planner's own pose is refused.
const REACH_CANDIDATES: usize = 4;

/// A route from `start` to a pose within `reach_m` of `target` from which `reaches(pose)`
/// holds (a reach through a wall is none): the planner's own nearest such pose first;
/// when `reaches` refuses it, drivable cells within reach that it accepts, nearest the
/// target first and at least 0.3 m apart, up to [`REACH_CANDIDATES`], each as a goal of
/// its own. `None` when none has a route.
pub fn route_within_reach(
    routes: &mut RoutePlanner,
    nav: &NavGrid,
    start: Pose2,
    target: Vec2,
    reach_m: f32,
    reaches: &dyn Fn(Vec2) -> bool,
) -> Option<Route> {
    let goal = |position, tolerance_m| RouteGoal {
        position,
        tolerance_m,
        yaw: None,
    };
    let first = routes.plan(nav, start, goal(target, reach_m)).ok()?;
    let end = first.end();
    if reaches(Vec2::new(end.x, end.y)) {
        return Some(first);
    }
    let (cx, cy) = nav.cell_of(target)?;
    let r = (reach_m / nav.resolution_m).ceil() as i64;
    let mut cells: Vec<(f32, Vec2)> = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (cx as i64 + dx, cy as i64 + dy);
            if x < 0 || y < 0 || x as usize >= nav.width || y as usize >= nav.height {
                continue;
            }
            let c = (x as usize, y as usize);
            let p = nav.center_of(c);
            let d = p.distance(target);
            if d <= reach_m - 0.1 && nav.is_drivable(c) && reaches(p) {
                cells.push((d, p));
            }
        }
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut tried: Vec<Vec2> = Vec::new();
    for (_, p) in cells {
        if tried.len() >= REACH_CANDIDATES {
            break;
        }
        if tried.iter().any(|q| q.distance(p) < 0.3) {
            continue;
        }
        tried.push(p);
        if let Ok(route) = routes.plan(nav, start, goal(p, 0.1)) {
            return Some(route);
        }
    }
    None
}

/// Within this distance of the chair a route is not judged blocked: it may leave a tight
/// spot as tight as it is (the planner's own start rule).
const START_SLACK_RADIUS_M: f32 = 0.5;

/// Whether the part of `route` still ahead of the chair at `pose` has become blocked on
/// `nav` (live obstacles were added): some pose along a straight leg, from the point of the
/// route nearest the chair on, keeps less than `need_m` between the chair's rectangle
/// (`footprint_m`) and the obstacles. Turns in place are left to the footprint guard.
pub fn blocked_ahead(
    nav: &NavGrid,
    route: &Route,
    pose: Pose2,
    footprint_m: [f32; 2],
    need_m: f32,
) -> bool {
    let points = route.points();
    let here = Vec2::new(pose.x, pose.y);
    // The leg the chair is on: the one whose segment passes nearest to it.
    let nearest = (0..points.len().saturating_sub(1)).min_by(|&a, &b| {
        let d = |i: usize| point_segment_distance(here, points[i], points[i + 1]);
        d(a).total_cmp(&d(b))
    });
    let Some(first) = nearest else {
        return false;
    };
    let [len, wid] = footprint_m;
    (first..points.len() - 1).any(|i| {
        let (a, b) = (points[i], points[i + 1]);
        let along = b - a;
        if along.length() < 1e-3 {
            return false;
        }
        let yaw = along.y.atan2(along.x);
        // On the chair's own leg, only what lies ahead of its projection.
        let t0 = if i == first {
            ((here - a).dot(along) / along.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let n = ((1.0 - t0) * along.length() / 0.05).ceil().max(1.0) as usize;
        (0..=n).any(|k| {
            let q = a + along * (t0 + (1.0 - t0) * k as f32 / n as f32);
            // Where the chair stands it may be as tight as it already is (see `plan`).
            q.distance(here) >= START_SLACK_RADIUS_M
                && footprint_clearance_m(nav, Pose2::new(q.x, q.y, yaw), len, wid) < need_m
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{CellState, OccupancyGrid};
    use garvey_core::testing::two_rooms;

    fn planner(nav: &NavGrid) -> RoutePlanner {
        RoutePlanner::new(nav, [1.1, 0.7], RouteConfig::default())
    }

    /// Samples the route's motion (turns and straight drives) and returns the smallest
    /// footprint clearance met.
    fn min_clearance(nav: &NavGrid, route: &Route) -> f32 {
        let mut pose = route.start;
        let mut min = f32::MAX;
        for leg in &route.legs {
            match *leg {
                Leg::Turn { yaw } => {
                    let d = crate::follower::wrap_angle(yaw - pose.yaw);
                    for i in 0..=20 {
                        let p = Pose2::new(pose.x, pose.y, pose.yaw + d * i as f32 / 20.0);
                        min = min.min(footprint_clearance_m(nav, p, 1.1, 0.7));
                    }
                    pose.yaw = yaw;
                }
                Leg::Drive { to, reverse } => {
                    let a = Vec2::new(pose.x, pose.y);
                    let d = to - a;
                    if d.length() > 1e-4 {
                        pose.yaw =
                            d.y.atan2(d.x) + if reverse { std::f32::consts::PI } else { 0.0 };
                    }
                    for i in 0..=40 {
                        let q = a.lerp(to, i as f32 / 40.0);
                        min = min.min(footprint_clearance_m(
                            nav,
                            Pose2::new(q.x, q.y, pose.yaw),
                            1.1,
                            0.7,
                        ));
                    }
                    (pose.x, pose.y) = (to.x, to.y);
                }
            }
        }
        min
    }

    #[test]
    fn passes_a_doorway_square_and_keeps_the_margin() {
        // The test map's doorway is 0.9 m: open it to a 1.0 m door like the generator's.
        let mut g = two_rooms();
        for y in 0..g.height {
            for x in 0..g.width {
                let p = g.center_of(x, y);
                if (p.x - 4.0).abs() < 0.1 && (1.45..2.45).contains(&p.y) {
                    g.set(x, y, CellState::Free);
                }
            }
        }
        let nav = NavGrid::new(&g, 0.35, false);
        let mut rp = planner(&nav);
        let start = Pose2::new(1.5, 1.0, 0.0);
        let route = rp
            .plan(
                &nav,
                start,
                RouteGoal {
                    position: Vec2::new(6.5, 1.0),
                    tolerance_m: 0.15,
                    yaw: Some(std::f32::consts::FRAC_PI_2),
                },
            )
            .unwrap();
        let end = route.end();
        assert!(Vec2::new(end.x, end.y).distance(Vec2::new(6.5, 1.0)) <= 0.16);
        assert!(
            (end.yaw - std::f32::consts::FRAC_PI_2).abs() < 0.05,
            "{route:?}"
        );
        // The margin, less a centimetre of sampling.
        let m = min_clearance(&nav, &route);
        assert!(m >= RouteConfig::default().margin_m - 0.01, "{m} {route:?}");
        assert_eq!(route.reverse_m(), 0.0, "{route:?}");
        // A handful of legs, not a staircase of cells.
        assert!(route.legs.len() <= 10, "{route:?}");
    }

    #[test]
    fn backs_out_of_a_dead_end_it_cannot_turn_in() {
        // A 1.0 m wide corridor, closed at its east end, off a 3 x 3 m room.
        let mut g = OccupancyGrid::filled(Vec2::ZERO, 0.05, 160, 80, CellState::Free);
        for y in 0..g.height {
            for x in 0..g.width {
                let p = g.center_of(x, y);
                let room = p.x > 0.1 && p.x < 3.0 && p.y > 0.1 && p.y < 3.9;
                let corridor = p.x >= 3.0 && p.x < 7.0 && (p.y - 2.0).abs() < 0.5;
                if !(room || corridor) {
                    g.set(x, y, CellState::Occupied);
                }
            }
        }
        let nav = NavGrid::new(&g, 0.35, false);
        let mut rp = planner(&nav);
        // Deep in the corridor facing its closed end; the goal is back in the room.
        let start = Pose2::new(6.0, 2.0, 0.0);
        let route = rp
            .plan(
                &nav,
                start,
                RouteGoal {
                    position: Vec2::new(1.5, 2.0),
                    tolerance_m: 0.2,
                    yaw: None,
                },
            )
            .unwrap();
        assert!(route.reverse_m() > 2.5, "{route:?}");
        // The margin, less a centimetre of sampling.
        let m = min_clearance(&nav, &route);
        assert!(m >= RouteConfig::default().margin_m - 0.01, "{m} {route:?}");
        let end = route.end();
        assert!(Vec2::new(end.x, end.y).distance(Vec2::new(1.5, 2.0)) <= 0.21);
    }

    /// The heuristic asked cell by cell, in any order, gives what the Dijkstra run to the
    /// end gives: pausing it changes no value, so no route.
    #[test]
    fn the_heuristic_asked_piecemeal_equals_the_full_field() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let rp = planner(&nav);
        let goal = RouteGoal {
            position: Vec2::new(6.5, 2.0),
            tolerance_m: 0.2,
            yaw: None,
        };
        let mut full = rp.heuristic(&nav, &goal, 0.3);
        while full.settle_next().is_some() {}
        let mut lazy = rp.heuristic(&nav, &goal, 0.3);
        let n = rp.width * rp.height;
        // A fixed scramble of the cells (7919 is prime, so coprime with n).
        for j in 0..n {
            let i = (j * 7919) % n;
            let expected = if full.settled[i] {
                full.d[i]
            } else {
                f32::INFINITY
            };
            assert_eq!(lazy.get(i), expected, "cell {i}");
        }
        assert!(full.settled.iter().any(|&s| s) && full.settled.iter().any(|&s| !s));
    }

    /// Far from the goal (travel times of minutes, where a key read back as seconds is
    /// off by more than a microsecond) the Dijkstra still settles every cell a disc
    /// fits in, each at its exact distance: it once dropped every other cell there, and
    /// a start 25 m off looked unreachable.
    #[test]
    fn the_heuristic_settles_every_open_cell_of_a_large_map() {
        let nav = NavGrid::new(&garvey_core::ecs::FloorMap::open(20.0).grid, 0.35, false);
        let rp = planner(&nav);
        let goal = RouteGoal {
            position: Vec2::new(-18.0, -18.0),
            tolerance_m: 0.2,
            yaw: None,
        };
        let mut field = rp.heuristic(&nav, &goal, 0.3);
        while field.settle_next().is_some() {}
        let n = rp.width * rp.height;
        let open = (0..n).filter(|&i| field.is_open(i)).count();
        let settled = field.settled.iter().filter(|&&s| s).count();
        assert_eq!(settled, open);
        // Straight along a row, one cell per step: exact to float rounding.
        let (gx, gy) = rp.cell_of(goal.position).unwrap();
        let (fx, _) = rp.cell_of(Vec2::new(18.0, -18.0)).unwrap();
        let far = gy * rp.width + fx;
        let seeded = (0..=((goal.tolerance_m / rp.res) as usize))
            .rev()
            .find(|&k| field.d[gy * rp.width + gx + k] == 0.0)
            .unwrap();
        let expected = (fx - gx - seeded) as f32 * field.step_s;
        assert!(
            (field.d[far] - expected).abs() < 1e-3,
            "{} {expected}",
            field.d[far]
        );
        let mut field = rp.heuristic(&nav, &goal, 0.3);
        let (sx, sy) = rp.cell_of(Vec2::new(18.0, 18.0)).unwrap();
        assert!(field.any_reachable(&[sy * rp.width + sx]));
    }

    /// The 40 m open map with a ring of walls 1-1.5 m round the origin: the start inside
    /// it is boxed in.
    fn open_map_with_a_box() -> NavGrid {
        let mut grid = garvey_core::ecs::FloorMap::open(20.0).grid;
        for y in 0..grid.height {
            for x in 0..grid.width {
                let r = grid.center_of(x, y).length();
                if (1.0..1.5).contains(&r) {
                    grid.set(x, y, CellState::Occupied);
                }
            }
        }
        NavGrid::new(&grid, 0.35, false)
    }

    /// A start boxed in on a large open map is found out by the flood from it, after a few
    /// of its cells, not after the Dijkstra from the goal has settled the open map; the
    /// same goal from outside the box is reachable.
    #[test]
    fn a_boxed_in_start_is_unreachable_without_settling_the_open_map() {
        let nav = open_map_with_a_box();
        let rp = planner(&nav);
        let goal = RouteGoal {
            position: Vec2::new(10.0, 10.0),
            tolerance_m: 0.2,
            yaw: None,
        };
        let around = |p: Vec2| -> Vec<usize> {
            let (cx, cy) = rp.cell_of(p).unwrap();
            (cy - 3..=cy + 3)
                .flat_map(|y| (cx - 3..=cx + 3).map(move |x| y * rp.width + x))
                .collect()
        };
        let mut field = rp.heuristic(&nav, &goal, 0.3);
        assert!(!field.any_reachable(&around(Vec2::ZERO)));
        let settled = field.settled.iter().filter(|&&s| s).count();
        assert!(
            settled < rp.width * rp.height / 100,
            "{settled} cells settled"
        );
        let mut field = rp.heuristic(&nav, &goal, 0.3);
        assert!(field.any_reachable(&around(Vec2::new(5.0, 0.0))));
    }

    /// A goal region where no heading of the chair fits (inside the wall between the
    /// rooms) is refused before any search, as an unreachable goal.
    #[test]
    fn a_goal_the_chair_cannot_stand_at_is_refused_before_the_search() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let mut rp = planner(&nav);
        let goal = RouteGoal {
            position: Vec2::new(4.0, 0.6),
            tolerance_m: 0.1,
            yaw: None,
        };
        let margin = rp.config.margin_m;
        let need = move |_: Vec2| margin;
        assert!(!rp.goal_state_fits(&nav, &goal, &need, &|_| true));
        let err = rp.plan(&nav, Pose2::new(1.5, 1.0, 0.0), goal).unwrap_err();
        assert!(matches!(err, NavError::Unreachable { .. }), "{err}");
        assert!(rp.touched.is_empty(), "no lattice state was searched");
        // An open spot fits.
        let open = RouteGoal {
            position: Vec2::new(2.0, 2.0),
            ..goal
        };
        assert!(rp.goal_state_fits(&nav, &open, &need, &|_| true));
    }

    #[test]
    fn a_door_too_narrow_for_the_chair_is_unreachable() {
        // The 0.9 m doorway of the test map leaves under 0.1 m each side of a 0.7 m chair.
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let mut rp = planner(&nav);
        let err = rp
            .plan(
                &nav,
                Pose2::new(1.5, 1.0, 0.0),
                RouteGoal {
                    position: Vec2::new(6.5, 1.0),
                    tolerance_m: 0.15,
                    yaw: None,
                },
            )
            .unwrap_err();
        assert!(matches!(err, NavError::Unreachable { .. }), "{err}");
    }

    #[test]
    fn a_chair_parked_tight_can_still_leave() {
        let nav = NavGrid::new(&two_rooms(), 0.35, false);
        let mut rp = planner(&nav);
        // Nose 5 cm from the south wall: it must back off before it can turn.
        let start = Pose2::new(2.0, 0.6, -std::f32::consts::FRAC_PI_2);
        assert!(footprint_clearance_m(&nav, start, 1.1, 0.7) < 0.1);
        let route = rp
            .plan(
                &nav,
                start,
                RouteGoal {
                    position: Vec2::new(2.0, 2.5),
                    tolerance_m: 0.15,
                    yaw: None,
                },
            )
            .unwrap();
        let end = route.end();
        assert!(Vec2::new(end.x, end.y).distance(Vec2::new(2.0, 2.5)) <= 0.16);
        assert!(
            matches!(route.legs[0], Leg::Drive { reverse: true, .. }),
            "{route:?}"
        );
    }

    #[test]
    fn a_route_is_blocked_ahead_only_by_obstacles_on_what_is_left_of_it() {
        let mut nav = NavGrid::new(&two_rooms(), 0.35, false);
        let route = Route {
            start: Pose2::new(1.0, 2.0, 0.0),
            legs: vec![Leg::Drive {
                to: Vec2::new(3.2, 2.0),
                reverse: false,
            }],
            cost_s: 4.0,
        };
        let fp = [1.1, 0.7];
        assert!(!blocked_ahead(&nav, &route, route.start, fp, 0.06));
        // A box across the leg at x = 2.5.
        let cells: Vec<_> = (0..6)
            .filter_map(|i| nav.cell_of(Vec2::new(2.5, 1.85 + i as f32 * 0.05)))
            .collect();
        nav.set_live_obstacles(cells);
        assert!(blocked_ahead(&nav, &route, route.start, fp, 0.06));
        // Once the chair is past it, what is behind no longer counts.
        assert!(!blocked_ahead(
            &nav,
            &route,
            Pose2::new(3.15, 2.0, 0.0),
            fp,
            0.06
        ));
    }
}
