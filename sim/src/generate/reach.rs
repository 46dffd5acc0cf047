//! Where the chair can get to in a generated building, for the generator's own checks (a
//! lost target within reach, a random start with a way out): the building's floor map,
//! a disc's flood from the entrance, and the search's route planner for the chair's
//! rectangle, built once per building. Targets lie on supports, which the floor map
//! leaves out, so moving them changes none of it. A target is within reach only from a
//! pose no wall stands between it and (a cabinet against a wall is not reached from the
//! room behind).

use crate::world::{SimWorld, Wall};
use garvey_core::ecs::{FloorMap, NavProfile};
use garvey_core::frames::Pose2;
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::route::{RouteConfig, RouteGoal, RoutePlanner, route_within_reach};
use glam::Vec2;

/// Clearance of the disc's flood from the entrance, metres: the chair's half width
/// (0.35 m) and the route planner's margin (0.075 m).
pub const ROUTE_CLEARANCE_M: f32 = 0.425;

/// The chair's reach in one building.
pub struct ChairReach {
    /// The building's floor map at 5 cm (walls and floor furniture).
    pub map: FloorMap,
    /// Cells a disc of [`ROUTE_CLEARANCE_M`] reaches from the entrance (row-major).
    pub reachable: Vec<bool>,
    /// Where the chair started when this was built.
    pub entrance: Pose2,
    nav: NavGrid,
    routes: RoutePlanner,
    walls: Vec<Wall>,
}

impl ChairReach {
    /// The reach of `world`'s chair from its start.
    pub fn new(world: &SimWorld) -> Self {
        let map = world.floor_map(0.05);
        let reachable = world.reachable_cells(&map, ROUTE_CLEARANCE_M);
        let profile = NavProfile::default();
        let nav = NavGrid::new(&map.grid, profile.clearance_m, false);
        let routes = RoutePlanner::new(&nav, profile.footprint_m, RouteConfig::default());
        Self {
            map,
            reachable,
            entrance: world.start,
            nav,
            routes,
            walls: world.walls.clone(),
        }
    }

    /// Whether a cell within `reach_m` of `p` is in the disc's flood (cheap: a route
    /// search that fails searches everything, so this comes first).
    pub fn disc_reaches(&self, p: Vec2, reach_m: f32) -> bool {
        let g = &self.map.grid;
        let r = (reach_m / g.resolution_m).ceil() as i64;
        let Some((cx, cy)) = g.cell_of(p) else {
            return false;
        };
        (-r..=r).any(|dy| {
            (-r..=r).any(|dx| {
                let (x, y) = (cx as i64 + dx, cy as i64 + dy);
                x >= 0
                    && y >= 0
                    && (x as usize) < g.width
                    && (y as usize) < g.height
                    && self.reachable[y as usize * g.width + x as usize]
                    && g.center_of(x as usize, y as usize).distance(p) <= reach_m
            })
        })
    }

    /// Whether the chair's rectangle has a route from `from` to within `tolerance_m` of
    /// `to`.
    pub fn has_route(&mut self, from: Pose2, to: Vec2, tolerance_m: f32) -> bool {
        let goal = RouteGoal {
            position: to,
            tolerance_m,
            yaw: None,
        };
        self.routes.plan(&self.nav, from, goal).is_ok()
    }

    /// Whether a pose within `reach_m` of `p`, with no wall between it and `p`, can be
    /// driven to from the entrance.
    pub fn within_reach(&mut self, p: Vec2, reach_m: f32) -> bool {
        if !self.disc_reaches(p, reach_m) {
            return false;
        }
        let walls = &self.walls;
        let reaches = |q: Vec2| !walls.iter().any(|w| w.blocks(q, p));
        route_within_reach(
            &mut self.routes,
            &self.nav,
            self.entrance,
            p,
            reach_m,
            &reaches,
        )
        .is_some()
    }
}
