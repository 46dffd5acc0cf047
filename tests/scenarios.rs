//! Every scenario in `scenarios/` runs headless with the oracle detector at 320x240 (the
//! comparison run: planning, safety and scripted events, quickly) and must meet the pass
//! criteria written in its own file (`[pass]`, plus the safety check of any scripted
//! event). `garvey mission` exits 0 exactly when they all hold. The README mission also
//! runs as its file says, on the models alone (`apartment_keys_passes_on_the_models`).
//! Every scenario file itself defaults to the models.

use std::process::Command;

/// Runs one scenario and returns the exit code and the printed summary.
fn run_scenario(name: &str) -> (Option<i32>, String) {
    let report = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["mission", &format!("scenarios/{name}.toml")])
        .args([
            "--perception",
            "oracle",
            "--camera",
            "320x240",
            "--no-plots",
            "--report",
        ])
        .arg(report.path())
        .output()
        .expect("run garvey");
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

fn assert_passes(name: &str) {
    let (code, text) = run_scenario(name);
    assert_eq!(code, Some(0), "{name} did not pass:\n{text}");
}

#[test]
fn apartment_keys_passes() {
    assert_passes("apartment_keys");
}

#[test]
fn office_phone_passes() {
    assert_passes("office_phone");
}

#[test]
fn layout_ambiguous_passes() {
    assert_passes("layout_ambiguous");
}

#[test]
fn sensor_dropout_stops_while_the_camera_is_dark_and_resumes() {
    let (_, text) = run_scenario("sensor_dropout");
    let check = text
        .lines()
        .find(|l| l.contains("pass stop_on_camera_dropout"))
        .unwrap_or_else(|| panic!("no dropout check in:\n{text}"));
    assert!(
        check.contains(" ok ") && check.contains("drove again"),
        "{check}"
    );
}

#[test]
fn sensor_dropout_passes() {
    assert_passes("sensor_dropout");
}

#[test]
fn cluttered_kitchen_passes() {
    assert_passes("cluttered_kitchen");
}

/// A box the map does not hold stands in the corridor: the live obstacle layer keeps the
/// chair off it (`tests/live_obstacles.rs` runs it without the layer too).
#[test]
fn unmapped_obstacle_passes() {
    assert_passes("unmapped_obstacle");
}

#[test]
fn unreachable_target_ends_cleanly_with_not_found() {
    let (code, text) = run_scenario("unreachable_target");
    assert!(text.contains("NOT FOUND"), "{text}");
    // The summary says why no search could have ended otherwise.
    assert!(
        text.contains(
            "simulator's truth: no pose the chair can drive to is within reach of the wallet"
        ),
        "{text}"
    );
    assert_eq!(code, Some(0), "unreachable_target did not pass:\n{text}");
}

/// The main mission as its file says: the committed ONNX models alone (2D detector,
/// Frustum PointNet, SOOR GRU, and the target detector for the keys). It must fuse real
/// detections into rooms, find the true keys with the target detector and meet every pass
/// criterion of the file. On seed 1 the keys lie in the key dish by the entrance; the
/// committed target detector (both stages) confirms them 2.6 s in, from the start (the
/// first stage alone: 29 s; the oracle: 2 s).
#[test]
fn apartment_keys_passes_on_the_models() {
    let dir = tempfile::tempdir().unwrap();
    let file = std::path::PathBuf::from("scenarios/apartment_keys.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("perception = \"onnx\""));
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["--json", "mission"])
        .arg(&file)
        .args(["--no-plots", "--report"])
        .arg(dir.path().join("report"))
        .output()
        .expect("run garvey");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "the ONNX mission did not pass:\n{stdout}\n{stderr}"
    );
    let report: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("report/report.json")).expect("report.json"),
    )
    .unwrap();
    assert_eq!(
        report["target_source"]["description"], "target detector (target_detector.onnx)",
        "{stdout}"
    );
    assert_eq!(report["found_true_target"], true, "{stdout}");
    let objects = report["objects"].as_array().unwrap();
    assert!(
        !objects.is_empty(),
        "no object fused from the ONNX detections: {stderr}"
    );
    assert!(
        report["rooms"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["frames"].as_u64() > Some(0)),
        "no room got a scene belief"
    );
}
