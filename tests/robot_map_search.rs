//! Search on a map garvey segmented itself: `garvey batch --map robot` hands the planner
//! the simulator's robot map (rasterised, with SLAM-like defects) and the rooms garvey
//! found in it; the batch names the map it ran on, and the chair finds the keys without
//! a collision. Training seeds: the evaluation seeds are never tuned on. Seed 100029
//! starts beside an unknown speck of the robot map; before such specks counted as floor
//! (`garvey_maps::holes`) the chair had no way out: "target unreachable" at 0.2 s.

use std::process::Command;

#[test]
fn the_keys_are_found_on_a_robot_map_and_the_summary_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("robot_map.toml");
    std::fs::write(
        &suite,
        r#"[suite]
name = "robot_map"
building = "apartment"
target = "keys"
budget_s = 300
seeds = [100003, 100004, 100029]
perception = "oracle"
map = "robot"
"#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["--json", "batch", "--jobs", "2", "--suite"])
        .arg(&suite)
        .output()
        .expect("garvey runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["map"], "robot map, rooms segmented by garvey");
    assert_eq!(v["success_rate"], 1.0, "{v:#}");
    assert_eq!(v["collisions"], 0);
    // And the truth, when asked for, is named as such.
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args([
            "--json", "batch", "--map", "truth", "--limit", "1", "--suite",
        ])
        .arg(&suite)
        .output()
        .expect("garvey runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["map"], "simulator truth");
}

/// No map at all (`map = "depth"`, training seed 100014): the keys are seen from the
/// corridor before the map holds any floor round them. The chair drives to the frontier
/// of its map nearest them, the camera maps the rest of the way, and it reaches them
/// (before frontiers it gave up at 14.8 s: "target unreachable").
#[test]
fn on_a_map_built_from_depth_a_target_seen_beyond_the_known_floor_is_reached_via_a_frontier() {
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("depth_keys.toml");
    std::fs::write(
        &mission,
        r#"[mission]
name = "depth_keys"
seed = 100014

[world]
building = "apartment"

[target]
class = "keys"

[plugins]
world = { use = "sim", map = "depth" }
perception = "oracle"
scene = "soor"
planner = "indirect"
viewpoint = "nbv"

[robot.camera]
width = 640
height = 480

[budget]
time_s = 120

[pass]
expect = "found"
max_collisions = 0
"#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["mission", "--no-plots", "--report"])
        .arg(dir.path().join("report"))
        .arg(&mission)
        .output()
        .expect("garvey runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("report/report.json")).expect("report.json"),
    )
    .unwrap();
    let reasons: Vec<&str> = report["trace"]["decisions"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|d| d["reason"].as_str())
        .collect();
    assert!(
        reasons.iter().any(|r| r.contains("map the way to it")),
        "{reasons:#?}"
    );
    assert_eq!(report["collisions"], 0);
}
