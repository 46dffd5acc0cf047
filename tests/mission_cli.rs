//! End-to-end tests of `garvey mission`: a whole simulated mission, its report folder, and
//! determinism of the report for a scenario and seed.

use std::process::Command;

fn run_mission(report: &std::path::Path) -> (Option<i32>, serde_json::Value) {
    run_mission_with(report, &["--perception", "oracle"])
}

/// The main mission with extra arguments (none: as the file says, on the ONNX models).
fn run_mission_with(report: &std::path::Path, extra: &[&str]) -> (Option<i32>, serde_json::Value) {
    run_file_with("scenarios/apartment_keys.toml".as_ref(), report, extra)
}

/// The main mission cut to `seconds` of mission time (a quick run on the models), written
/// into `dir`.
fn quick_mission(dir: &std::path::Path, seconds: u32) -> std::path::PathBuf {
    let text = std::fs::read_to_string("scenarios/apartment_keys.toml")
        .unwrap()
        .replace("time_s = 600", &format!("time_s = {seconds}"))
        .replace("find_within_s = 600", &format!("find_within_s = {seconds}"));
    assert!(text.contains(&format!("time_s = {seconds}")));
    let file = dir.join("apartment_keys_quick.toml");
    std::fs::write(&file, text).unwrap();
    file
}

fn run_file_with(
    file: &std::path::Path,
    report: &std::path::Path,
    extra: &[&str],
) -> (Option<i32>, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["--json", "mission"])
        .arg(file)
        .args(extra)
        .arg("--report")
        .arg(report)
        .output()
        .expect("run garvey");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let first = stdout.lines().next().unwrap_or_default().to_string();
    let v = serde_json::from_str(&first)
        .unwrap_or_else(|e| panic!("{e}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr)));
    (out.status.code(), v)
}

fn without_wall_clock(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("wall");
    v
}

#[test]
fn main_mission_runs_and_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let (code, summary) = run_mission(dir.path());
    // 0 when every pass criterion holds, 1 when one fails; never a crash or bad input.
    assert!(
        matches!(code, Some(0) | Some(1)),
        "exit {code:?}: {summary}"
    );
    assert_eq!(code == Some(0), summary["passed"].as_bool().unwrap());
    for f in ["report.json", "map.png", "beliefs.png", "target.png"] {
        assert!(dir.path().join(f).exists(), "{f} written");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("report.json")).unwrap()).unwrap();
    assert!(report["trace"]["samples"].as_array().unwrap().len() > 5);
    assert!(!report["rooms"].as_array().unwrap().is_empty());
    assert_eq!(report["scenario"], "apartment_keys");
}

#[test]
fn same_scenario_and_seed_give_the_same_report() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run_mission(a.path());
    run_mission(b.path());
    let read = |d: &tempfile::TempDir| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.path().join("report.json")).unwrap()).unwrap()
    };
    assert_eq!(without_wall_clock(read(&a)), without_wall_clock(read(&b)));
}

#[test]
fn same_seed_gives_the_same_report_on_the_onnx_models() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // 30 s of a search on seed 3: enough frames through every model.
    let file = quick_mission(a.path(), 30);
    let args = ["--seed", "3", "--no-plots"];
    let (code, summary) = run_file_with(&file, &a.path().join("r"), &args);
    assert!(
        matches!(code, Some(0) | Some(1)),
        "exit {code:?}: {summary}"
    );
    run_file_with(&file, &b.path().join("r"), &args);
    let read = |d: &tempfile::TempDir| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.path().join("r/report.json")).unwrap()).unwrap()
    };
    let first = read(&a);
    assert!(!first["objects"].as_array().unwrap().is_empty());
    assert_eq!(without_wall_clock(first), without_wall_clock(read(&b)));
}

#[test]
fn unwritable_report_folder_is_bad_input() {
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args([
            "mission",
            "scenarios/apartment_keys.toml",
            "--perception",
            "oracle",
            "--report",
            "/proc/garvey-cannot-write",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/proc/garvey-cannot-write"));
}

#[test]
fn unknown_plugin_lists_the_known_ones() {
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args([
            "mission",
            "scenarios/apartment_keys.toml",
            "--planner",
            "teleport",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown planner plugin `teleport`") && err.contains("indirect"),
        "{err}"
    );
}

/// Goal 4 of #22: a simulated mission on the models (target detector included), recorded
/// to MCAP and replayed through `garvey replay`, fuses the same objects where the live
/// run did (the robot's pipeline sees the same frames, so the replay reports what the
/// live run reported). The replay takes each frame's camera from TF at the frame's stamp
/// (pan and tilt included), and the bag has the first frame too (camera_info is written
/// before the images).
#[test]
fn replay_of_a_recorded_mission_reports_the_live_runs_detections() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("mission.mcap");
    let file = quick_mission(dir.path(), 30);
    let (code, summary) = run_file_with(
        &file,
        &dir.path().join("r"),
        &["--no-plots", "--record", bag.to_str().unwrap()],
    );
    assert!(
        matches!(code, Some(0) | Some(1)),
        "exit {code:?}: {summary}"
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r/report.json")).unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["--json", "replay"])
        .arg(&bag)
        .output()
        .expect("run garvey replay");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let replay: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let targets = |objects: &serde_json::Value| -> Vec<(String, [f64; 3])> {
        objects
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                let c: Vec<f64> = o["center"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                (o["class"].as_str().unwrap().to_string(), [c[0], c[1], c[2]])
            })
            .collect()
    };
    let (live, replayed) = (targets(&report["objects"]), targets(&replay["objects"]));
    assert!(!live.is_empty(), "the live run fused nothing");
    for (class, p) in &live {
        assert!(
            replayed.iter().any(|(c, q)| c == class
                && (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt() < 0.05),
            "{class} at {p:?} live, not in the replay: {replayed:?}"
        );
    }
}

/// Issue #20: a `garvey mission --record` file is a ROS 2 bag all the way through. PyPI
/// `rosbags` (which refuses a `ros2` file with any channel that is not a ROS 2 message)
/// opens it and deserializes every message of every topic, `/garvey/scene` included, with
/// the types of the file's own schemas. Without pip the test skips loudly.
#[test]
fn rosbags_reads_every_message_of_a_recorded_mission() {
    let Some(py) = garvey_ros_msgs::interop::python_or_skip("the rosbags mission test") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("mission.mcap");
    let file = quick_mission(dir.path(), 15);
    let (code, summary) = run_file_with(
        &file,
        &dir.path().join("r"),
        &[
            "--perception",
            "oracle",
            "--camera",
            "320x240",
            "--no-plots",
            "--record",
            bag.to_str().unwrap(),
        ],
    );
    assert!(
        matches!(code, Some(0) | Some(1)),
        "exit {code:?}: {summary}"
    );
    let mut written: std::collections::BTreeMap<String, u64> = Default::default();
    let rep = garvey_record::reader::read_messages(&bag, |m| {
        *written.entry(m.channel.topic.clone()).or_default() += 1;
        true
    })
    .unwrap();
    assert_eq!(rep.end, garvey_record::reader::ReadEnd::Complete);
    let out = Command::new(&py)
        .arg("plugins/record/tests/rosbags_read.py")
        .arg(&bag)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "rosbags could not read the recording:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("rosbags: {}", stdout.trim());
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let topics = v["topics"].as_object().unwrap();
    let read: std::collections::BTreeMap<String, u64> = topics
        .iter()
        .map(|(k, t)| (k.clone(), t["count"].as_u64().unwrap()))
        .collect();
    assert_eq!(read, written, "rosbags read other counts than were written");
    for topic in [
        "/zed/zed_node/rgb/color/rect/image",
        "/zed/zed_node/depth/depth_registered",
        "/zed/zed_node/rgb/color/rect/camera_info",
        "/odom",
        "/tf",
        "/cmd_vel",
        "/garvey/markers",
        "/garvey/scene",
    ] {
        assert!(read.get(topic).is_some_and(|&n| n > 0), "{topic}: {read:?}");
    }
    for (topic, t) in topics {
        assert_eq!(t["failed"], 0, "{topic}: {t}");
    }
    assert_eq!(
        topics["/garvey/scene"]["msgtype"],
        "foxglove_msgs/msg/SceneUpdate"
    );
    assert_eq!(v["scene_last"]["deletion_types"], serde_json::json!([1]));
}
