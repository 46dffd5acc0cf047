//! What garvey's own navigation costs: inflating the grid, a Dijkstra distance field (what
//! every candidate action's travel cost comes from), the route planner for the chair's
//! rectangle (cell and heading, turns in place, reversing; built once per map, then
//! planning through a doorway) and one footprint-guard rollout per drive command. The
//! planner is built again on each map update, so building it on the robot's map without a
//! plan (`FloorMap::open(20.0)`: 40 x 40 m, an 800 x 800 lattice at 5 cm) is measured too,
//! with a first route in it, and a route from a start boxed in there (it fails).
//!
//! `cargo bench -p garvey-nav --bench route`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::ecs::{CellState, OccupancyGrid};
use garvey_core::frames::Pose2;
use garvey_nav::follower::Twist;
use garvey_nav::footprint_guard::{GuardConfig, RolloutLimits, guard};
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::route::{RouteConfig, RouteGoal, RoutePlanner};
use glam::Vec2;
use std::hint::black_box;

/// Two 4 x 4 m rooms at 5 cm, a 0.1 m wall between them with a 1.0 m doorway (the
/// generator's doorway width; core's 0.9 m test doorway is too tight for the chair's
/// rectangle with the route planner's margin).
fn two_rooms() -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(Vec2::new(-0.2, -0.2), 0.05, 168, 88, CellState::Free);
    for y in 0..g.height {
        for x in 0..g.width {
            let p = g.center_of(x, y);
            let outer = p.x < 0.0 || p.y < 0.0 || p.x > 8.0 || p.y > 4.0;
            let wall = (p.x - 4.0).abs() < 0.05 && !(1.5..2.5).contains(&p.y);
            if outer || wall {
                g.set(x, y, CellState::Occupied);
            }
        }
    }
    g
}

fn benches(c: &mut Criterion) {
    let limits = RolloutLimits::default();
    let config = GuardConfig::default();
    let grid = two_rooms();
    let nav = NavGrid::new(&grid, 0.35, false);
    let start = Pose2::new(1.0, 1.0, 0.0);
    let goal = RouteGoal {
        position: Vec2::new(7.0, 3.0),
        tolerance_m: 0.2,
        yaw: Some(std::f32::consts::FRAC_PI_2),
    };
    c.bench_function("nav_grid_inflate_8x4m", |b| {
        b.iter(|| NavGrid::new(black_box(&grid), 0.35, false))
    });
    c.bench_function("distance_field_8x4m", |b| {
        b.iter(|| {
            nav.distance_field(black_box(Vec2::new(1.0, 1.0)), 0.5)
                .unwrap()
        })
    });
    c.bench_function("route_planner_new_8x4m", |b| {
        b.iter(|| RoutePlanner::new(&nav, config.footprint_m, RouteConfig::default()))
    });
    let mut planner = RoutePlanner::new(&nav, config.footprint_m, RouteConfig::default());
    c.bench_function("route_through_doorway", |b| {
        b.iter(|| planner.plan(&nav, black_box(start), goal).unwrap())
    });
    let open = garvey_core::ecs::FloorMap::open(20.0).grid;
    let open_nav = NavGrid::new(&open, 0.35, false);
    c.bench_function("route_planner_new_40x40m_open", |b| {
        b.iter(|| RoutePlanner::new(&open_nav, config.footprint_m, RouteConfig::default()))
    });
    c.bench_function("route_planner_new_and_a_3m_route_40x40m_open", |b| {
        b.iter(|| {
            let mut p = RoutePlanner::new(&open_nav, config.footprint_m, RouteConfig::default());
            let to = RouteGoal {
                position: Vec2::new(3.0, 0.0),
                tolerance_m: 0.2,
                yaw: None,
            };
            p.plan(&open_nav, Pose2::new(0.0, 0.0, 0.0), to).unwrap()
        })
    });
    // The start boxed in by a ring of walls 1-1.5 m round it (phantom obstacles, a closed
    // door): the failure should cost little, not a Dijkstra over the whole open map.
    let mut boxed = open.clone();
    for y in 0..boxed.height {
        for x in 0..boxed.width {
            if (1.0..1.5).contains(&boxed.center_of(x, y).length()) {
                boxed.set(x, y, CellState::Occupied);
            }
        }
    }
    let boxed_nav = NavGrid::new(&boxed, 0.35, false);
    let mut boxed_planner =
        RoutePlanner::new(&boxed_nav, config.footprint_m, RouteConfig::default());
    c.bench_function("route_from_a_boxed_in_start_40x40m_open", |b| {
        let to = RouteGoal {
            position: Vec2::new(10.0, 10.0),
            tolerance_m: 0.2,
            yaw: None,
        };
        b.iter(|| {
            boxed_planner
                .plan(&boxed_nav, Pose2::new(0.0, 0.0, 0.0), to)
                .unwrap_err()
        })
    });
    c.bench_function("footprint_guard_one_command", |b| {
        let near_wall = Pose2::new(3.4, 1.0, 0.0);
        let ask = Twist {
            linear_mps: 0.5,
            angular_rps: 0.0,
        };
        b.iter(|| {
            guard(
                &nav,
                &config,
                &limits,
                black_box(near_wall),
                Twist::default(),
                ask,
            )
        })
    });
}

criterion_group!(route, benches);
criterion_main!(route);
