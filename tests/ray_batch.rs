//! `tools/ray_batch.py` on a local Ray instance with 2 CPUs: one Ray task per shard of a
//! two-seed suite, merged with `garvey batch --merge`, gives the figures of one run on
//! this machine (wall time aside). The Python with Ray comes from `tools/ray-env.sh`; if
//! pip cannot reach the package index the test skips LOUDLY.

mod common;

use common::{batch_json, small_suite, timeless};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Python with Ray, made on first use; `None` after a loud message when pip cannot
/// reach the index. Any other failure fails the test.
fn ray_python() -> Option<PathBuf> {
    let out = Command::new("bash")
        .arg(root().join("tools/ray-env.sh"))
        .stderr(Stdio::inherit())
        .output()
        .expect("bash runs");
    match out.status.code() {
        Some(0) => Some(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())),
        Some(3) => {
            eprintln!(
                "\n\n*** SKIPPED: pip cannot reach the package index, so the Ray batch test did not run ***\n"
            );
            None
        }
        _ => panic!("tools/ray-env.sh failed: {out:?}"),
    }
}

fn ray_batch(py: &Path, suite: &str, out: &Path) -> serde_json::Value {
    let done = Command::new(py)
        .arg(root().join("tools/ray_batch.py"))
        .args(["--garvey", env!("CARGO_BIN_EXE_garvey")])
        .args(["--num-cpus", "2", "--shards", "2", "--json", "--out"])
        .arg(out)
        .args(["--", "--suite", suite])
        .args(["--perception", "oracle", "--map", "truth"])
        .env_remove("RAY_ADDRESS")
        .current_dir(root())
        .output()
        .expect("run tools/ray_batch.py");
    assert!(
        done.status.success(),
        "ray_batch.py: {}",
        String::from_utf8_lossy(&done.stderr)
    );
    serde_json::from_slice(&done.stdout).expect("merged JSON")
}

#[test]
fn ray_shards_merge_into_the_single_run() {
    let Some(py) = ray_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let suite = small_suite(dir.path(), "two", &[1, 6]);
    let suite = suite.to_str().unwrap();
    let single = batch_json(&[
        "--suite",
        suite,
        "--perception",
        "oracle",
        "--map",
        "truth",
        "--jobs",
        "2",
    ]);
    let shards = dir.path().join("shards");
    let merged = ray_batch(&py, suite, &shards);
    assert_eq!(timeless(merged), timeless(single.clone()));
    assert_eq!(single["episodes"], 2, "{single}");
    for shard in ["shard-1-of-2.json", "shard-2-of-2.json"] {
        let part: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(shards.join(shard)).unwrap()).unwrap();
        assert_eq!(part["results"].as_array().unwrap().len(), 1, "{shard}");
    }
}
