//! Interop with the third-party MCAP tooling (PyPI `mcap` 1.6.0 + `mcap-ros2-support`
//! 0.6.0, and `rosbags` 0.11.9): a recording written by garvey is decoded by Python, and a
//! ZED2-like bag written by Python is read by garvey. The Python environment comes from
//! `python-env.sh`; if pip cannot reach the index the tests say so loudly and skip.

use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::prelude::*;
use garvey_record::RecordPlugin;
use garvey_record::reader::{ReadEnd, read_messages};
use garvey_record::replay::{BagTopics, read_bag};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests")
}

fn python() -> Option<PathBuf> {
    garvey_ros_msgs::interop::python_or_skip("the Python MCAP interop test")
}

fn run_py(py: &Path, script: &str, args: &[&str]) -> String {
    let out = Command::new(py)
        .arg(here().join(script))
        .args(args)
        .env("ROS_DISTRO", "jazzy")
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "{script} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn sense(
    clock: Res<MissionClock>,
    mut latest: ResMut<LatestFrame>,
    mut w: MessageWriter<FrameCaptured>,
    mut robots: Query<&mut RobotPose>,
) {
    let pose = Pose2::new(clock.time_s as f32 * 0.1, 0.5, 0.25);
    for mut p in &mut robots {
        p.0 = pose;
    }
    latest.0 = Some(RgbdFrame {
        stamp_s: clock.time_s,
        intrinsics: CameraIntrinsics::zed2_like(32, 24),
        frames: CameraFrames::new(pose, &CameraMount::default(), 0.0, 0.0),
        rgb: vec![128; 32 * 24 * 3],
        depth_m: vec![1.5; 32 * 24],
    });
    w.write(FrameCaptured {
        stamp_s: clock.time_s,
    });
}

/// Records `ticks` updates of an App with a robot, one object (id 7, a 0.5 x 0.5 x 0.8 m
/// box) and one room.
fn record(path: &Path, ticks: u32) {
    let mut app = App::new();
    app.world.spawn((Robot::default(), RobotPose::default()));
    app.world.spawn(DetectedObject {
        id: ObjectId(7),
        class: ObjectClassId(1),
        bbox: OrientedBox::new(Vec3::new(2.0, 1.0, 0.4), Vec3::new(0.5, 0.5, 0.8), 0.0),
        confidence: 0.75,
        observations: 3,
        last_seen_s: 0.0,
        room: None,
    });
    app.world.spawn((
        Room {
            id: RoomId(0),
            polygon: vec![
                Vec2::ZERO,
                Vec2::new(4.0, 0.0),
                Vec2::new(4.0, 4.0),
                Vec2::new(0.0, 4.0),
            ],
        },
        SceneBelief::uniform(app.world.resource::<Taxonomy>().num_scenes()),
    ));
    app.add_systems(Stage::Sense, sense);
    app.add_plugin(RecordPlugin::to_file(path)).unwrap();
    for _ in 0..ticks {
        app.update();
    }
}

#[test]
fn python_decodes_a_garvey_recording() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    record(&path, 20);
    let out = run_py(&py, "mcap_decode.py", &[path.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["profile"], "ros2");
    let t = &v["topics"];
    let rgb = &t["/zed/zed_node/rgb/color/rect/image"];
    assert_eq!(rgb["schema"], "sensor_msgs/msg/Image");
    assert_eq!(rgb["schema_encoding"], "ros2msg");
    assert_eq!(rgb["message_encoding"], "cdr");
    assert_eq!(rgb["count"], 20);
    assert_eq!(rgb["last"]["encoding"], "rgb8");
    assert_eq!(rgb["last"]["bytes"], 32 * 24 * 3);
    let depth = &t["/zed/zed_node/depth/depth_registered"]["last"];
    assert_eq!(depth["encoding"], "32FC1");
    assert_eq!(depth["step"], 32 * 4);
    let info = &t["/zed/zed_node/rgb/color/rect/camera_info"]["last"];
    assert!(
        (info["fx"].as_f64().unwrap() - CameraIntrinsics::zed2_like(32, 24).fx as f64).abs() < 1e-3
    );
    let odom = &t["/odom"]["last"];
    assert!((odom["x"].as_f64().unwrap() - 0.19).abs() < 1e-3, "{odom}");
    assert!((odom["qz"].as_f64().unwrap() - (0.125f64).sin()).abs() < 1e-6);
    assert_eq!(odom["cov_len"], 36);
    assert_eq!(
        t["/tf"]["last"]["children"],
        serde_json::json!(["base_link", "camera_link", "camera_optical_frame"])
    );
    assert_eq!(t["/cmd_vel"]["schema"], "geometry_msgs/msg/Twist");
    let markers = &t["/garvey/markers"]["last"];
    assert_eq!(
        markers["types"],
        serde_json::json!([0, 1, 9, 9]),
        "{markers}"
    );
    assert!(
        markers["texts"][1].as_str().unwrap().starts_with("room 0:"),
        "{markers}"
    );
    let scene = &t["/garvey/scene"];
    assert_eq!(scene["schema"], "foxglove_msgs/msg/SceneUpdate");
    assert_eq!(scene["schema_encoding"], "ros2msg");
    assert_eq!(scene["message_encoding"], "cdr");
    assert_eq!(scene["count"], 20);
    assert_eq!(
        scene["last"]["ids"],
        serde_json::json!(["object/7", "room/0"])
    );
    assert_eq!(scene["last"]["deletion_types"], serde_json::json!([1]));
    // Nothing but ROS 2 messages in a file that says it is a ROS 2 bag.
    for (topic, v) in t.as_object().unwrap() {
        assert_eq!(
            (
                v["schema_encoding"].as_str(),
                v["message_encoding"].as_str()
            ),
            (Some("ros2msg"), Some("cdr")),
            "{topic}"
        );
    }
}

/// Issue #20: `rosbags`, which refuses a `ros2` file with any channel that is not a ROS 2
/// message, opens a garvey recording and deserializes every message of every topic with
/// the types of the file's own schemas; the scene reads back as it was written.
#[test]
fn rosbags_reads_every_message_of_a_garvey_recording() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    record(&path, 20);
    let mut expected: BTreeMap<String, u64> = BTreeMap::new();
    let rep = read_messages(&path, |m| {
        *expected.entry(m.channel.topic.clone()).or_default() += 1;
        true
    })
    .unwrap();
    assert_eq!(rep.end, ReadEnd::Complete);
    let out = run_py(&py, "rosbags_read.py", &[path.to_str().unwrap()]);
    eprintln!("rosbags: {}", out.trim());
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let topics = v["topics"].as_object().unwrap();
    let read: BTreeMap<String, u64> = topics
        .iter()
        .map(|(k, t)| (k.clone(), t["count"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        read, expected,
        "rosbags read other counts than were written"
    );
    assert_eq!(read.len(), 8, "{read:?}");
    for (topic, t) in topics {
        assert_eq!(t["failed"], 0, "{topic}: {t}");
        assert_eq!(t["reencoded_equal"], t["count"], "{topic}: {t}");
    }
    assert_eq!(
        topics["/garvey/scene"]["msgtype"],
        "foxglove_msgs/msg/SceneUpdate"
    );
    assert_eq!(topics["/garvey/scene"]["count"], 20);
    let scene = &v["scene_last"];
    assert_eq!(scene["deletion_types"], serde_json::json!([1]));
    assert_eq!(scene["ids"], serde_json::json!(["object/7", "room/0"]));
    assert_eq!(scene["frame_ids"], serde_json::json!(["map"]));
    let size: Vec<f64> = scene["cube_sizes"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        size.iter()
            .zip([0.5, 0.5, 0.8])
            .all(|(a, b)| (a - b).abs() < 1e-6),
        "{scene}"
    );
    assert_eq!(
        scene["metadata"][0],
        serde_json::json!(["class", "confidence"])
    );
    assert!(
        scene["texts"][1].as_str().unwrap().starts_with("room 0:"),
        "{scene}"
    );
}

#[test]
fn garvey_reads_zed2_bags_written_by_python() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    for (name, extra) in [
        ("new.mcap", vec![]),
        ("old_mm.mcap", vec!["--old-names", "--depth", "16UC1"]),
    ] {
        let path = dir.path().join(name);
        let mut args = vec![path.to_str().unwrap(), "--frames", "12"];
        args.extend(extra);
        run_py(&py, "write_zed_bag.py", &args);
        let mut frames = Vec::new();
        let s = read_bag(&path, &BagTopics::default(), 0.01, |f| {
            frames.push(f);
            true
        })
        .unwrap();
        assert_eq!(s.read.end, ReadEnd::Complete, "{name}");
        assert_eq!(frames.len(), 12, "{name}: {s:?}");
        let f = &frames[11];
        // bgra8 [30, 60, 90, 255] is RGB (90, 60, 30); depth 1.25 m either way.
        assert_eq!(&f.frame.rgb[..3], &[90, 60, 30]);
        assert!((f.frame.depth_m[0] - 1.25).abs() < 1e-6, "{name}");
        // The bag writes odometry after the images of a frame: the pose at frame 11 is
        // the newest before it, frame 10's.
        assert!((f.pose.unwrap().x - 0.5).abs() < 1e-5, "{:?}", f.pose);
        assert_eq!(f.frame.intrinsics.width, 64);
        assert!(s.bad_input.is_empty(), "{:?}", s.bad_input);
    }
}

#[test]
fn a_python_bag_cut_mid_write_still_yields_frames() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.mcap");
    // Small chunks are the Python writer's default 1 MiB; 64x48 frames are ~25 KB each.
    run_py(
        &py,
        "write_zed_bag.py",
        &[path.to_str().unwrap(), "--frames", "150"],
    );
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).unwrap();
    let mut n = 0;
    let s = read_bag(&cut, &BagTopics::default(), 0.01, |_| {
        n += 1;
        true
    })
    .unwrap();
    assert!(
        matches!(s.read.end, ReadEnd::Truncated { .. }),
        "{:?}",
        s.read.end
    );
    assert!(n > 20 && n < 150, "{n} frames");
}
