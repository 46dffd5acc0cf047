//! Restructuring must not change what garvey does: the first 20 seeds of the apartment and
//! office suites (oracle perception, `--perception oracle`) give the same outcome,
//! time, path, collisions and SPL, episode by episode, as the stored runs in
//! `tests/fixtures/behaviour/`, taken before the architecture change (#19). Wall time is
//! not compared. The runs stored were on the generator's plan, so these run with
//! `--map truth` explicitly (robot maps with rooms garvey segments itself came with #24).
//!
//! Office seeds 1, 6 and 9 search for 380-900 s of mission time (5-10 minutes of wall time
//! each here): the default test leaves them out to keep CI short, and
//! `cargo test --test behaviour_unchanged -- --ignored` runs them too.
//!
//! A change that is meant to alter behaviour regenerates the fixtures in its own commit,
//! with the figures: `target/release/garvey batch --map truth --perception oracle --suite
//! scenarios/suites/NAME.toml --limit 20 --jobs 2 --json > tests/fixtures/behaviour/NAME_20.json`.
//! Regenerated with #22, whose confirmation rule (a target fused from at least 2 frames,
//! a glimpse looked at for 2.5 s) finds the target a frame later than one frame did:
//! apartments 17 of 18 valid episodes found 0.2 s later, and seed 4, whose keys lie on a
//! 1.23 m dresser above the 1.2 m camera (one grazing frame had counted as found at 145 s),
//! now not found; offices all 5 valid ones still found, 0.2-3.2 s later. The office seeds
//! 1, 6 and 9 (the `--ignored` test) were not rerun then and keep the runs from before #22.
//! Regenerated with #23's settling room beliefs (`scene = "soor"` follows its memory
//! classifications with a 2.5 s running mean, and a room's class changes only on a lead
//! of 0.05): apartments seed 4 (not found either way) drives 154.2 m instead of 146.2 m,
//! and offices seed 17 finds the phone at 96.2 s instead of 67.0 s; the other 35
//! episodes are the same. Again the office seeds 1, 6 and 9 were not rerun.
//! Regenerated with #21's reach rule (a mission's target lies where the chair can get
//! within reach of it by the plain table too, as when lost): the 14 episodes that were
//! invalid (no drivable pose within reach of the target) now run, apartments seeds 5 and
//! 15 (found at 5.8 s and 28.4 s) and offices seeds 4, 5, 7, 11-16, 18-20 (8 found; 4, 13
//! and 16 end "nothing left to search", 12 at the 900 s budget: failures the invalid
//! episodes hid). The office ones of 200 s or more (4, 11, 12, 13, 15, 16, 19) joined
//! the `--ignored` test. Seeds 1, 6 and 9 had the phone in reach, so their worlds are
//! the same and were not rerun.
//! Regenerated with #23's scene classifier trained on rooms of whole buildings (fusion's
//! one-place rule, off by default, gave the same 30 episodes with it on): apartments
//! seed 4 (not found either way) drives 148.5 m instead of 154.2 m; offices seed 3 finds
//! the phone at 46.6 s (was 52.6), 5 at 154.6 s (116.2) and 17 at 95.8 s (96.2); the
//! other 26 episodes are the same. The long office seeds (the `--ignored` test) were not
//! rerun and keep their runs from before.
//! Regenerated with #21's sight rules (a target is within reach only from a pose no wall
//! stands between it and; a surface is inspected only from a pose in sight of it):
//! apartments seed 4 (not found either way) ends "nothing left to search" at 571.2 s
//! instead of at the 600 s budget, and offices seed 3 finds the phone at 55.0 s (was
//! 46.6); the other 28 episodes are the same. The long office seeds were not rerun.
//! Regenerated with the route planner's heuristic fix (its Dijkstra dropped every other
//! cell beyond 8 s of travel, so far goals looked unreachable): apartments seed 4 (not
//! found either way) ends at the 600 s budget instead of "nothing left to search" at
//! 571.2 s; the other 29 episodes are the same. The long office seeds were not rerun.
//! Regenerated with backing out that replays the trail's turns: apartments seed 4 (not
//! found either way, 600 s) drives 154.9 m instead of 154.6 m; the other 29 episodes are
//! the same. The long office seeds were not rerun.

use std::process::Command;

/// The per-episode fields that must not change.
const FIELDS: [&str; 9] = [
    "seed",
    "success",
    "outcome",
    "time_s",
    "path_m",
    "collisions",
    "shortest_path_m",
    "spl",
    "valid",
];

/// Runs `seeds` of the suite as `garvey batch` does: the suite file with its seed range
/// replaced by the list.
fn batch(suite: &str, seeds: &[u64]) -> serde_json::Value {
    let path = format!("scenarios/suites/{suite}.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let lines: Vec<String> = text
        .lines()
        .map(|l| match l.starts_with("seed_range") {
            true => format!("seeds = [{}]", list.join(", ")),
            false => l.to_string(),
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join(format!("{suite}.toml"));
    std::fs::write(&copy, lines.join("\n")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args([
            "batch",
            "--map",
            "truth",
            "--perception",
            "oracle",
            "--jobs",
            "2",
            "--json",
            "--suite",
        ])
        .arg(&copy)
        .output()
        .expect("run garvey batch");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("batch JSON")
}

/// The stored episodes of `seeds`.
fn stored(suite: &str, seeds: &[u64]) -> serde_json::Value {
    let path = format!("tests/fixtures/behaviour/{suite}_20.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut all: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let kept: Vec<serde_json::Value> = all["results"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| seeds.contains(&r["seed"].as_u64().unwrap()))
        .cloned()
        .collect();
    assert_eq!(kept.len(), seeds.len(), "{path} lacks some of {seeds:?}");
    all["results"] = serde_json::Value::Array(kept);
    all
}

/// Every difference, one line each, so a failure shows all changed episodes at once.
fn differences(before: &serde_json::Value, after: &serde_json::Value) -> Vec<String> {
    let episodes = |v: &serde_json::Value| v["results"].as_array().cloned().unwrap_or_default();
    let (before, after) = (episodes(before), episodes(after));
    let mut out = Vec::new();
    if before.len() != after.len() {
        out.push(format!(
            "{} episodes before, {} after",
            before.len(),
            after.len()
        ));
    }
    for (b, a) in before.iter().zip(&after) {
        for field in FIELDS {
            if b[field] != a[field] {
                out.push(format!(
                    "seed {}: {field} was {}, is {}",
                    b["seed"], b[field], a[field]
                ));
            }
        }
    }
    out
}

fn check(suite: &str, seeds: &[u64]) {
    let diff = differences(&stored(suite, seeds), &batch(suite, seeds));
    assert!(diff.is_empty(), "{suite}:\n{}", diff.join("\n"));
}

/// The long office searches (200-900 s of mission time), run with `--ignored`.
const LONG_OFFICE_SEEDS: [u64; 10] = [1, 4, 6, 9, 11, 12, 13, 15, 16, 19];

#[test]
fn apartment_episodes_are_unchanged() {
    check("apartments_keys", &(1..=20).collect::<Vec<_>>());
}

#[test]
fn office_episodes_are_unchanged() {
    let seeds: Vec<u64> = (1..=20)
        .filter(|s| !LONG_OFFICE_SEEDS.contains(s))
        .collect();
    check("offices_phone", &seeds);
}

#[test]
#[ignore = "5-10 minutes of wall time per episode; run by hand with --ignored"]
fn long_office_episodes_are_unchanged() {
    check("offices_phone", &LONG_OFFICE_SEEDS);
}
