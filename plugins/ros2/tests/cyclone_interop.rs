//! Interop with a real third-party DDS: a Python Eclipse Cyclone DDS peer plays the ZED2
//! and the base over loopback; garvey's bridge must consume its frames and odometry and
//! answer on cmd_vel, and after the peer falls silent a zero velocity must follow within
//! the sensor timeout (plus the 100 ms the bridge allows itself).
//!
//! The Python environment is made by `ros_msgs/tests/python-env.sh`; if pip cannot
//! reach the index the test says so loudly and skips. Everything is bounded in time.

use garvey_core::prelude::*;
use garvey_core::safety::DriveRequest;
use garvey_ros2::plugin::BridgeLink;
use garvey_ros2::{Ros2Config, Ros2Plugin};
use std::net::Ipv4Addr;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn python() -> Option<PathBuf> {
    garvey_ros_msgs::interop::python_or_skip("the Cyclone DDS interop test")
}

const CYCLONE_LOOPBACK: &str = r#"<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>"#;

/// A domain of our own, so parallel test runs on one machine do not meet.
fn domain() -> u16 {
    100 + (std::process::id() % 100) as u16
}

fn drive_forward(clock: Res<MissionClock>, mut commands: Commands) {
    commands.insert_resource(DriveRequest {
        linear_mps: 0.3,
        angular_rps: 0.1,
        stamp_s: clock.time_s,
    });
}

#[test]
fn cyclone_camera_peer_gets_cmd_vel_and_a_stop_when_it_falls_silent() {
    let Some(py) = python() else { return };
    // SAFETY (env): set before any thread of ours reads it; the child gets it too.
    unsafe { std::env::set_var("ROS_DISTRO", "jazzy") };
    let domain = domain();
    let config = Ros2Config {
        domain_id: domain,
        networks: vec![Ipv4Addr::LOCALHOST],
        ..Ros2Config::default()
    };
    let timeout_s = config.sensor_timeout_s;
    let mut app = App::new();
    app.add_systems(Stage::Decide, drive_forward);
    app.add_plugin(Ros2Plugin::new(config)).unwrap();

    let publish_s = 6.0;
    let mut child = Command::new(&py)
        .arg(repo_root().join("plugins/ros2/tests/cyclone_peer.py"))
        .args([
            "--domain",
            &domain.to_string(),
            "--publish-s",
            &publish_s.to_string(),
        ])
        .args(["--silent-s", "1.5", "--bad-every", "10"])
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .env("ROS_DISTRO", "jazzy")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python peer starts");

    // The main loop, at the camera's pace, for as long as the peer runs (bounded).
    let deadline = Instant::now() + Duration::from_secs_f64(publish_s + 15.0);
    let mut frames = 0u32;
    while Instant::now() < deadline {
        let ready = app
            .world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(50));
        app.update();
        if ready {
            frames += 1;
        }
        if child.try_wait().expect("peer status").is_some() {
            break;
        }
    }
    if Instant::now() >= deadline {
        let _ = child.kill();
    }
    let out = child.wait_with_output().expect("peer finishes");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "peer failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).expect("peer JSON");
    let sent = report["sent_frames"].as_u64().unwrap();
    let cmds = report["cmd_vel"].as_array().unwrap();
    let counters = {
        let link = app.world.resource::<BridgeLink>();
        link.shared.inbox.lock().unwrap().counters.clone()
    };
    eprintln!(
        "peer sent {sent} frames; bridge {counters:?}; main loop saw {frames}; peer got {} cmd_vel",
        cmds.len()
    );
    assert!(frames >= 10, "garvey took {frames} frames of {sent}");
    // The peer starts after matching, and the topics are reliable: every good frame
    // arrives (one of every ten RGB images has a wrong encoding and is dropped).
    let bad = counters.bad_input.values().sum::<u64>();
    assert!(
        counters.frames + bad + 1 >= sent,
        "lost frames: sent {sent}, paired {}, bad {bad}",
        counters.frames
    );
    assert!(
        counters.bad_input.values().sum::<u64>() >= 1,
        "the peer's bad frames were counted: {:?}",
        counters.bad_input
    );
    // While the peer published, garvey drove (after discovery and the governor's ramp).
    let moving: Vec<&serde_json::Value> = cmds
        .iter()
        .filter(|c| c["t"].as_f64().unwrap() < 0.0 && c["linear"].as_f64().unwrap() > 0.05)
        .collect();
    assert!(
        !moving.is_empty(),
        "no non-zero cmd_vel while sensors were live: {cmds:?}"
    );
    assert!(
        cmds.iter()
            .all(|c| c["linear"].as_f64().unwrap() <= 0.8 + 1e-9),
        "over the speed limit"
    );
    // After silence: a zero within the timeout + 100 ms, and nothing but zeros after it.
    let after: Vec<&serde_json::Value> = cmds
        .iter()
        .filter(|c| c["t"].as_f64().unwrap() >= 0.0)
        .collect();
    let first_zero = after
        .iter()
        .position(|c| c["linear"].as_f64().unwrap() == 0.0 && c["angular"].as_f64().unwrap() == 0.0)
        .unwrap_or_else(|| panic!("no zero cmd_vel after the peer fell silent: {after:?}"));
    let t_zero = after[first_zero]["t"].as_f64().unwrap();
    eprintln!("first zero cmd_vel {t_zero:.3} s after the peer fell silent");
    assert!(
        t_zero <= timeout_s + 0.1,
        "zero velocity {t_zero:.3} s after silence (timeout {timeout_s} s)"
    );
    assert!(
        after[first_zero..]
            .iter()
            .all(|c| c["linear"].as_f64().unwrap() == 0.0),
        "velocity resumed while the sensors were silent: {after:?}"
    );
}
