//! What the batch tests share: a small suite written to a folder, `garvey batch` run on
//! it, and its JSON with the wall times taken out (the one thing two runs of the same
//! seeds may differ in).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// An apartment keys suite of `seeds` with a 60 s budget, written into `dir`.
pub fn small_suite(dir: &Path, name: &str, seeds: &[u64]) -> PathBuf {
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "[suite]\nname = \"{name}\"\nbuilding = \"apartment\"\ntarget = \"keys\"\n\
             budget_s = 60\nseeds = [{}]\n",
            list.join(", ")
        ),
    )
    .unwrap();
    path
}

/// Runs `garvey ARGS`.
pub fn garvey(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(args)
        .output()
        .expect("run garvey")
}

/// Runs `garvey --json batch ARGS` and returns its JSON; panics unless it exits 0.
pub fn batch_json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["--json", "batch"];
    all.extend_from_slice(args);
    let out = garvey(&all);
    assert!(
        out.status.success(),
        "garvey {}: {}",
        all.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("batch JSON")
}

/// `v` without any `wall_s`, at any depth.
pub fn timeless(mut v: serde_json::Value) -> serde_json::Value {
    match &mut v {
        serde_json::Value::Object(m) => {
            m.remove("wall_s");
            for x in m.values_mut() {
                *x = timeless(x.take());
            }
        }
        serde_json::Value::Array(a) => {
            for x in a.iter_mut() {
                *x = timeless(x.take());
            }
        }
        _ => {}
    }
    v
}
