//! Search on a map garvey segmented itself: `garvey batch --map robot` hands the planner
//! the simulator's robot map (rasterised, with SLAM-like defects) and the rooms garvey
//! found in it; the batch names the map it ran on, and the chair finds the keys without
//! a collision. Training seeds: the evaluation seeds are never tuned on.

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
seeds = [100003, 100004]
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
