//! Apartments of the `apartments_keys` suite the planner once lost, run as `garvey batch`
//! runs them (oracle perception, SOOR scene models, the simulator).

use std::process::Command;

fn batch(seeds: &[u64]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite.toml");
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    std::fs::write(
        &suite,
        format!(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 600\nseeds = [{}]\nperception = \"oracle\"\n",
            list.join(", ")
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["batch", "--jobs", "2", "--json", "--suite"])
        .arg(&suite)
        .output()
        .expect("run garvey batch");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("batch JSON")
}

/// Seed 94: the first approach pose beside the kitchen counter stalled the chair (no safe
/// way on) and the same pose was planned again every 8 s until the budget ran out. A pose
/// the chair stalled on is no longer tried. Seed 55: its bedroom door was only reachable
/// through a 0.64 m passage, narrower than the chair, before the generator kept 0.84 m.
#[test]
fn stalled_approaches_and_narrow_passages_no_longer_lose_the_keys() {
    let summary = batch(&[55, 94]);
    for r in summary["results"].as_array().unwrap() {
        assert_eq!(r["success"], true, "seed {}: {}", r["seed"], r["outcome"]);
        assert_eq!(r["collisions"], 0, "seed {}", r["seed"]);
    }
}

/// Seed 30: the chair starts in the hall with the keys on the key dish a metre behind it.
/// It drove off down the hall and found them after 167 s and 52 m; looking around from
/// where it starts finds them in seconds.
#[test]
fn keys_behind_the_start_are_found_by_looking_around_first() {
    let summary = batch(&[30]);
    let r = &summary["results"][0];
    assert_eq!(r["success"], true, "{}", r["outcome"]);
    assert!(r["time_s"].as_f64().unwrap() < 20.0, "{r}");
    assert!(r["path_m"].as_f64().unwrap() < 2.0, "{r}");
}

/// Seed 78: the keys lay on a coffee table in a cramped living room that no drivable pose
/// reached. Every planner used to drive ~35 m there and fail; then, as in ObjectNav, the
/// episode was not run and the batch named it apart. Since #21 the generator keeps a
/// mission's target where the chair can get within reach of it, so the episode runs (an
/// episode still left out would be named apart as before: garvey-eval's suite tests).
#[test]
fn an_episode_whose_keys_were_out_of_reach_now_runs() {
    let summary = batch(&[30, 78]);
    assert_eq!(summary["episodes"], 2, "{summary}");
    assert!(
        summary["invalid"].as_array().unwrap().is_empty(),
        "{summary}"
    );
    let r78 = summary["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["seed"] == 78)
        .unwrap();
    assert_eq!(r78["valid"], true, "{r78}");
    assert!(r78["shortest_path_m"].is_number(), "{r78}");
}
