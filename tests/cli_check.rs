//! End-to-end tests of `garvey check` and the exit-code contract.

use std::process::Command;

fn garvey(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(args)
        .output()
        .expect("run garvey")
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn shipped_main_mission_checks_ok() {
    let out = garvey(&["check", "scenarios/apartment_keys.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok"));
}

#[test]
fn broken_mission_prints_line_and_column_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string("scenarios/apartment_keys.toml").unwrap();
    let bad = good.replace("building = \"apartment\"", "biulding = \"apartment\"");
    let line = bad.lines().position(|l| l.starts_with("biulding")).unwrap() + 1;
    let path = write(&dir, "bad.toml", &bad);
    let out = garvey(&["check", &path]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("bad.toml:{line}:1: unknown field `biulding`")),
        "{err}"
    );
    assert!(err.contains("did you mean `building`?"), "{err}");
}

/// The generator's options left `[world]` for the simulator's settings: an old file is
/// told which key, on which line, and where it goes; the new form checks ok.
#[test]
fn a_generator_key_in_world_says_where_it_moved() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string("scenarios/apartment_keys.toml").unwrap();
    let old = good.replace(
        "building = \"apartment\"",
        "building = \"apartment\"\nclosed_scenes = [\"bathroom\"]",
    );
    let line = old
        .lines()
        .position(|l| l.starts_with("closed_scenes"))
        .unwrap()
        + 1;
    let path = write(&dir, "old.toml", &old);
    let out = garvey(&["check", &path]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "old.toml:{line}:1: `closed_scenes` is no longer a `[world]` key"
        )),
        "{err}"
    );
    assert!(
        err.contains("world = { use = \"sim\", closed_scenes = ... }"),
        "{err}"
    );
    let new = good.replace(
        "world = \"sim\"\n",
        "world = { use = \"sim\", closed_scenes = [\"bathrom\"] }\n",
    );
    assert_ne!(new, good, "the scenario names its world plugin");
    let path = write(&dir, "typo.toml", &new);
    let out = garvey(&["check", &path]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("typo.toml:") && err.contains("closed_scenes") && err.contains("bathroom"),
        "{err}"
    );
    let path = write(&dir, "new.toml", &new.replace("bathrom", "bathroom"));
    let out = garvey(&["check", &path]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn json_errors_go_to_stdout_and_logs_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "syntax.toml", "[mission\nname = 1\n");
    let out = garvey(&["--json", "check", &path]);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(v["ok"], false);
    assert_eq!(v["error"], "bad_input");
    assert!(
        v["message"].as_str().unwrap().contains("syntax.toml:1:"),
        "{v}"
    );
}

#[test]
fn missing_file_is_bad_input() {
    let out = garvey(&["check", "does/not/exist.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does/not/exist.toml"));
}

#[test]
fn unknown_target_class_is_reported_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string("scenarios/apartment_keys.toml").unwrap();
    let path = write(
        &dir,
        "target.toml",
        &good.replace("class = \"keys\"", "class = \"kees\""),
    );
    let out = garvey(&["check", &path]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown object class `kees`") && err.contains("keys"),
        "{err}"
    );
}
