//! Why garvey plans its own routes: a route the chair's rectangle can drive (cell and
//! heading, turns in place, reversing) across a doorway costs a few milliseconds, cheap
//! enough to plan one per candidate action every decision; a plain distance field over
//! the same grid is shown beside it for scale.
//!
//! `cargo bench -p garvey-nav --bench route`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::frames::Pose2;
use garvey_core::testing::two_rooms;
use garvey_nav::follower::Twist;
use garvey_nav::footprint_guard::{GuardConfig, RolloutLimits, guard};
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::route::{RouteConfig, RouteGoal, RoutePlanner};
use glam::Vec2;
use std::hint::black_box;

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
    c.bench_function("route_through_doorway", |b| {
        b.iter(|| {
            let mut planner = RoutePlanner::new(&nav, config.footprint_m, RouteConfig::default());
            planner.plan(&nav, black_box(start), goal).unwrap()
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
