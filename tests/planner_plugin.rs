//! The example planner of `examples/nearest_surface`, a crate of its own that depends on
//! garvey-core only, runs in `garvey batch` when a suite names it.

use std::process::Command;

fn garvey(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(args)
        .output()
        .expect("run garvey")
}

#[test]
fn the_example_planner_finds_the_keys_in_a_batch() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite.toml");
    std::fs::write(
        &suite,
        "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\nseeds = [1, 2, 3]\nperception = \"oracle\"\nplanner = \"nearest_surface\"\n",
    )
    .unwrap();
    let out = garvey(&[
        "batch",
        "--jobs",
        "2",
        "--json",
        "--suite",
        suite.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["planner"], "nearest_surface");
    for r in summary["results"].as_array().unwrap() {
        assert_eq!(r["success"], true, "seed {}: {}", r["seed"], r["outcome"]);
        assert_eq!(r["collisions"], 0, "seed {}", r["seed"]);
    }
}

#[test]
fn a_mission_file_gives_the_example_planner_its_own_settings() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("m.toml");
    let mission = |policy: &str| {
        format!(
            "[mission]\nname = \"m\"\n[world]\nbuilding = \"apartment\"\n[target]\nclass = \"keys\"\n[plugins]\nperception = \"oracle\"\nplanner = {{ use = \"nearest_surface\", policy = {{ {policy} }} }}\n[budget]\ntime_s = 60\n"
        )
    };
    std::fs::write(&file, mission("inspections = 2")).unwrap();
    let ok = garvey(&["check", file.to_str().unwrap()]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    std::fs::write(&file, mission("inspektions = 2")).unwrap();
    let bad = garvey(&["check", file.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("inspektions"), "{err}");
}
