//! The live obstacle layer end to end: a box the robot's map does not hold
//! (`scenarios/unmapped_obstacle.toml`), once in the planner's grid, gets a route round
//! it; in the mission the chair passes it without touching it (`tests/scenarios.rs`),
//! which without the layer it does not.

use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::route::{RouteConfig, RouteGoal, RoutePlanner, blocked_ahead};
use garvey_sim::generate::{BuildingSpec, generate};
use garvey_sim::unmapped::{UnmappedObstacle, with_unmapped};
use glam::Vec2;
use std::process::Command;

/// The scenario's box: 5 m down the entrance corridor of apartment 1, 0.5 m left.
const BOX: UnmappedObstacle = UnmappedObstacle {
    ahead_m: 5.0,
    left_m: 0.5,
    size_m: [0.4, 0.4, 0.8],
};

#[test]
fn a_route_down_the_corridor_goes_round_a_box_the_map_lacks() {
    let world = generate(
        &BuildingSpec::new(BuildingKind::Apartment, 1),
        &Taxonomy::embedded(),
    )
    .unwrap();
    let map = world.floor_map(0.05);
    let b = with_unmapped(&world, &[BOX]).objects.last().unwrap().bbox;
    let mut nav = NavGrid::new(&map.grid, 0.4, false);
    let mut planner = RoutePlanner::new(&nav, [1.1, 0.7], RouteConfig::default());
    let start = world.start;
    // Into the bathroom across the corridor, past the box.
    let goal = RouteGoal {
        position: Vec2::new(7.28, 2.65),
        tolerance_m: 0.5,
        yaw: None,
    };
    let straight = planner
        .plan(&nav, start, goal)
        .expect("a route without the box");
    // The box's cells as the live layer would mark them.
    let cells: Vec<_> = (0..nav.height)
        .flat_map(|y| (0..nav.width).map(move |x| (x, y)))
        .filter(|&c| {
            (nav.center_of(c) - b.center.truncate())
                .abs()
                .cmple(b.half_extents.truncate() + 0.025)
                .all()
        })
        .collect();
    assert!(nav.set_live_obstacles(cells));
    assert!(
        blocked_ahead(&nav, &straight, start, [1.1, 0.7], 0.06),
        "the box stands on the route the map alone gives"
    );
    planner.invalidate();
    // The gap beside it takes the search's tight margin (0.075 m, for gaps the chair only
    // just fits through), still above the footprint guard's 0.06 m.
    planner.config.margin_m = 0.075;
    let round = planner
        .plan(&nav, start, goal)
        .expect("a route round the box");
    assert!(!blocked_ahead(&nav, &round, start, [1.1, 0.7], 0.06));
    let passing = round
        .points()
        .windows(2)
        .find(|w| w[0].x <= b.center.x && w[1].x >= b.center.x)
        .map(|w| w[0].lerp(w[1], (b.center.x - w[0].x) / (w[1].x - w[0].x).max(1e-6)))
        .expect("the route passes the box");
    assert!(
        passing.y < b.center.y - 0.5,
        "it passes on the right, clear of the box: {passing}"
    );
}

/// Runs `scenarios/unmapped_obstacle.toml` (oracle, 320x240), the live layer on or off;
/// returns the exit code, the report and what it printed.
fn run_mission(layer: bool) -> (Option<i32>, serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenarios/unmapped_obstacle.toml").unwrap();
    assert!(text.contains("depth_obstacles = true"));
    let file = dir.path().join("mission.toml");
    let text = if layer {
        text
    } else {
        text.replace("depth_obstacles = true", "depth_obstacles = false")
    };
    std::fs::write(&file, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["mission"])
        .arg(&file)
        .args([
            "--perception",
            "oracle",
            "--camera",
            "320x240",
            "--no-plots",
        ])
        .arg("--report")
        .arg(dir.path().join("report"))
        .output()
        .expect("run garvey");
    let report = std::fs::read(dir.path().join("report/report.json")).expect("report.json");
    (
        out.status.code(),
        serde_json::from_slice(&report).unwrap(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

/// With the layer the scenario passes (`tests/scenarios.rs`: found, zero collisions);
/// without it the map alone leads the chair into the box.
#[test]
fn without_the_live_layer_the_chair_runs_into_the_box() {
    let (_, without, stdout) = run_mission(false);
    assert!(
        without["collisions"].as_u64() > Some(0),
        "no collision without the layer: {stdout}"
    );
}
