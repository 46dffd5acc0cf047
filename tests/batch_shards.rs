//! `garvey batch --shard I/N` and `--merge`: shards of a suite, merged, print exactly what
//! one run of the suite prints (wall time aside), `--report DIR` writes that JSON and the
//! share-found plot, and bad shards and mismatched files are refused by name.

mod common;

use common::{batch_json, garvey, small_suite, timeless};

/// Oracle perception on the true plan: the fast, deterministic configuration.
const FAST: [&str; 6] = ["--perception", "oracle", "--map", "truth", "--jobs", "2"];

#[test]
fn merged_shards_equal_one_run_and_the_report_is_written() {
    let dir = tempfile::tempdir().unwrap();
    // Seed 5's keys were out of the chair's reach until #21 kept a mission's target
    // within it; invalid episodes through a merge are garvey-eval's batch_report test.
    let suite = small_suite(dir.path(), "three", &[1, 5, 6]);
    let suite = suite.to_str().unwrap();
    let args = |extra: &[&'static str]| {
        let mut a = vec!["--suite", suite, "--compare", "exhaustive,frontier"];
        a.extend_from_slice(&FAST);
        a.extend_from_slice(extra);
        a
    };
    let whole = batch_json(&args(&[]));
    assert_eq!(whole["episodes"], 3, "{whole}");
    assert_eq!(whole["shard"], serde_json::Value::Null);
    for key in ["p50_time_s", "p90_time_s", "time_spl"] {
        assert!(whole[key].is_number(), "{key}: {whole}");
    }
    let spl = whole["results"][0]["time_spl"].as_f64().unwrap();
    assert!(spl > 0.0 && spl <= 1.0, "{spl}");
    assert!(
        whole["compare"]["ratios"]["p90_time_s"].is_number(),
        "{whole}"
    );
    assert!(
        whole["compare"]["differences"]["spl"].is_number(),
        "{whole}"
    );
    // Both baselines, each with its episodes and its ratios.
    assert_eq!(whole["baselines"][0]["planner"], "exhaustive", "{whole}");
    assert_eq!(whole["baselines"][1]["planner"], "frontier", "{whole}");
    assert_eq!(
        whole["baselines"][1]["results"].as_array().map(Vec::len),
        Some(3)
    );
    assert!(whole["baselines"][1]["ratios"]["mean_time_s"].is_number());

    let mut files = Vec::new();
    for shard in ["1/2", "2/2"] {
        let part = batch_json(&args(&["--shard", shard]));
        assert_eq!(part["shard"]["count"], 2);
        let file = dir.path().join(format!("shard{}.json", &shard[..1]));
        std::fs::write(&file, part.to_string()).unwrap();
        files.push(file.to_str().unwrap().to_string());
    }
    let report = dir.path().join("report");
    let merged = batch_json(&[
        "--merge",
        &files[1],
        &files[0],
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(timeless(merged.clone()), timeless(whole));
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(written, merged);
    let png = std::fs::read(report.join("found_share.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // The text summary of a merge has the new figures.
    let out = garvey(&["batch", "--merge", &files[0], &files[1]]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    for line in ["time-SPL", "p50 / p90 time", "p90 time", "SPL difference"] {
        assert!(text.contains(line), "{line}: {text}");
    }

    // The same file twice, and a shard of another planner, are refused by file.
    let out = garvey(&["batch", "--merge", &files[0], &files[0]]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}: seed 1 is also in", files[0])),
        "{err}"
    );
    let mut other: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files[1]).unwrap()).unwrap();
    other["run"]["episode"]["planner"] = "random".into();
    let other_file = dir.path().join("other.json");
    std::fs::write(&other_file, other.to_string()).unwrap();
    let out = garvey(&["batch", "--merge", &files[0], other_file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("other.json: a shard of another batch") && err.contains("planner is random"),
        "{err}"
    );
    let out = garvey(&["batch", "--merge", &files[0]]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("a shard is missing"), "{err}");
}

#[test]
fn bad_shards_are_refused_before_anything_runs() {
    for (shard, says) in [
        ("0/2", "shards count from 1"),
        ("3/2", "no shard 3 of 2"),
        ("1/0", "at least 1 shard"),
        ("half", "write I/N"),
    ] {
        let out = garvey(&[
            "batch",
            "--suite",
            "scenarios/suites/apartments_keys.toml",
            "--shard",
            shard,
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{shard}: {err}");
        assert!(err.contains(says), "{shard}: {err}");
    }
    let out = garvey(&["batch", "--merge", "a.json", "--suite", "s.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = garvey(&["batch", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--shard <I/N>",
        "--merge <FILE>",
        "--report <DIR>",
        "--compare",
    ] {
        assert!(help.contains(flag), "{flag}: {help}");
    }
}
