//! `garvey replay` on bags written by third-party tooling (PyPI mcap-ros2-support, ZED2
//! topic names and encodings), whole and cut off mid-write. The Python environment comes
//! from `ros_msgs/tests/python-env.sh`; without pip the test skips loudly.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> Option<PathBuf> {
    garvey_ros_msgs::interop::python_or_skip("the replay interop test")
}

fn replay_json(bag: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .arg("--json")
        .arg("replay")
        .arg(bag)
        .args(extra)
        .env("ROS_DISTRO", "jazzy")
        .output()
        .expect("garvey runs");
    assert!(
        out.status.success(),
        "garvey replay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

#[test]
fn replays_a_zed2_bag_and_reports_where_a_cut_one_stops() {
    let Some(py) = python() else { return };
    let dir = std::env::temp_dir().join(format!("garvey-replay-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bag = dir.join("zed.mcap");
    let status = Command::new(&py)
        .arg(root().join("plugins/record/tests/write_zed_bag.py"))
        .arg(&bag)
        .args(["--frames", "150", "--old-names"])
        .status()
        .unwrap();
    assert!(status.success());

    let v = replay_json(&bag, &[]);
    assert_eq!(v["frames"], 150, "{v}");
    assert_eq!(v["stopped"], "complete");
    assert_eq!(v["topics"]["/zed/zed_node/rgb/image_rect_color"], 150);
    assert!(!v["beliefs_over_time"].as_array().unwrap().is_empty());

    let out = dir.join("out.mcap");
    let v = replay_json(
        &bag,
        &[
            "--topics",
            "/zed/zed_node/rgb/image_rect_color,/zed/zed_node/depth/depth_registered,/zed/zed_node/rgb/camera_info",
            "--record",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(v["frames"], 150);
    assert!(std::fs::metadata(&out).unwrap().len() > 1000);

    let bytes = std::fs::read(&bag).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let v = replay_json(&cut, &[]);
    let frames = v["frames"].as_u64().unwrap();
    assert!(frames > 10 && frames < 150, "{frames}");
    assert!(
        v["stopped"]
            .as_str()
            .unwrap()
            .starts_with("truncated at byte"),
        "{}",
        v["stopped"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_names_a_missing_file_and_a_bad_topic() {
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["replay", "/nonexistent/bag.mcap"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/bag.mcap"));
    let out = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["replay", "x.mcap", "--topics", "/nope"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nope"));
}
