//! Interop with a real third-party DDS: a Python Eclipse Cyclone DDS peer plays the ZED2
//! and the base over loopback; garvey's bridge must consume its frames and odometry and
//! answer on cmd_vel, and after the peer falls silent a zero velocity must follow within
//! the sensor timeout (plus the 100 ms the bridge allows itself). The fault test then
//! stalls the main loop, makes odometry jump 5 m and the clock go back, floods the bridge,
//! presses the e-stop in the flood, sends NaN odometry and an oversized image and kills the
//! I/O thread, and checks every cmd_vel the base received.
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

/// A domain of our own, so parallel test runs on one machine do not meet; `test` keeps
/// the tests of one run apart.
fn domain(test: u32) -> u16 {
    100 + ((std::process::id() + 50 * test) % 100) as u16
}

/// Starts the Cyclone DDS peer on `domain` with `args`, on loopback.
fn start_peer(py: &std::path::Path, domain: u16, args: &[&str]) -> std::process::Child {
    Command::new(py)
        .arg(repo_root().join("plugins/ros2/tests/cyclone_peer.py"))
        .args(["--domain", &domain.to_string()])
        .args(args)
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .env("ROS_DISTRO", "jazzy")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python peer starts")
}

/// The peer's JSON report once it has finished (killed first if `deadline` passed);
/// panics with its stderr if it failed.
fn peer_report(mut child: std::process::Child, deadline: Instant) -> serde_json::Value {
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
    serde_json::from_str(stdout.trim()).expect("peer JSON")
}

/// The bridge's defaults on loopback, on the domain of `test`.
fn loopback_config(test: u32) -> (u16, Ros2Config) {
    // SAFETY (env): set before any thread of ours reads it; the child gets it too.
    unsafe { std::env::set_var("ROS_DISTRO", "jazzy") };
    let domain = domain(test);
    let config = Ros2Config {
        domain_id: domain,
        networks: vec![Ipv4Addr::LOCALHOST],
        ..Ros2Config::default()
    };
    (domain, config)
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
    let (domain, config) = loopback_config(0);
    let timeout_s = config.sensor_timeout_s;
    let mut app = App::new();
    app.add_systems(Stage::Decide, drive_forward);
    app.add_plugin(Ros2Plugin::new(config)).unwrap();

    let publish_s = 6.0;
    let mut child = start_peer(
        &py,
        domain,
        &[
            "--publish-s",
            &publish_s.to_string(),
            "--silent-s",
            "1.5",
            "--bad-every",
            "10",
        ],
    );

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
    let report = peer_report(child, deadline);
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

/// Mission seconds as wall-clock epoch seconds, the clock of the peer's source timestamps.
fn epoch_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// A received cmd_vel: publisher's timestamp (epoch s), forward speed, turn rate.
fn commands(report: &serde_json::Value) -> Vec<(f64, f64, f64)> {
    let mut cmds: Vec<(f64, f64, f64)> = report["cmd_vel"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["src"].as_f64().unwrap(),
                c["linear"].as_f64().unwrap(),
                c["angular"].as_f64().unwrap(),
            )
        })
        .collect();
    cmds.sort_by(|a, b| a.0.total_cmp(&b.0));
    cmds
}

/// How much faster `b` is than `a` along one axis; a change of direction counts whole.
fn speed_up(a: f64, b: f64) -> f64 {
    if a * b > 0.0 {
        b.abs() - a.abs()
    } else {
        b.abs()
    }
}

/// The first command at or after `t` with zero velocity: its time after `t`.
fn zero_after(cmds: &[(f64, f64, f64)], t: f64) -> Option<f64> {
    cmds.iter()
        .find(|c| c.0 >= t && c.1 == 0.0 && c.2 == 0.0)
        .map(|c| c.0 - t)
}

#[test]
fn cyclone_faults_stop_the_base_in_time_and_never_make_it_jump() {
    let Some(py) = python() else { return };
    let (domain, config) = loopback_config(1);
    let limits = garvey_core::safety::SafetyLimits::default();
    let timeout_s = config.sensor_timeout_s;
    let mut app = App::new();
    app.add_systems(Stage::Decide, drive_forward);
    app.add_plugin(Ros2Plugin::new(config.clone())).unwrap();

    // Seconds after the peer starts publishing (garvey counts from its first frame).
    let publish_s = 10.0;
    let (stall_at, stall_s, kill_at) = (1.5, 1.0, 8.2);
    let mut child = start_peer(
        &py,
        domain,
        &[
            "--publish-s",
            &publish_s.to_string(),
            "--silent-s",
            "1.0",
            "--flood-from",
            "4",
            "--flood-until",
            "7",
            "--flood-x",
            "10",
            "--estop-at",
            "5",
            "--estop-release-at",
            "6",
            "--nan-odom-at",
            "7.5",
            "--odom-jump-at",
            "3",
            "--clock-back-at",
            "3.5",
            "--oversized-image-at",
            "7.7",
        ],
    );

    let deadline = Instant::now() + Duration::from_secs_f64(publish_s + 20.0);
    let mut first_frame: Option<Instant> = None;
    let (mut stall_epoch, mut kill_epoch) = (None, None);
    let mut outcome = None;
    while Instant::now() < deadline {
        let ready = app
            .world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(50));
        if ready && first_frame.is_none() {
            first_frame = Some(Instant::now());
        }
        let since = first_frame.map_or(0.0, |t| t.elapsed().as_secs_f64());
        if since >= stall_at && stall_epoch.is_none() {
            // The main loop stalls (ONNX, the disk): the bridge must stop the base itself.
            stall_epoch = Some(epoch_now());
            std::thread::sleep(Duration::from_secs_f64(stall_s));
        }
        if since >= kill_at && kill_epoch.is_none() {
            kill_epoch = Some(epoch_now());
            app.world
                .resource::<BridgeLink>()
                .shared
                .kill_io_thread_for_fault_test();
        }
        app.update();
        let status = app.world.resource::<MissionStatus>();
        if outcome.is_none() && status.outcome.is_some() {
            outcome = status.outcome.clone();
            // What `garvey ros2` does then: zero from a node of its own.
            garvey_ros2::bridge::publish_zero_from_a_fresh_node(&config, Duration::from_secs(1))
                .expect("a fresh node publishes zero");
        }
        if child.try_wait().expect("peer status").is_some() {
            break;
        }
    }
    let report = peer_report(child, deadline);
    let cmds = commands(&report);
    let counters = app
        .world
        .resource::<BridgeLink>()
        .shared
        .lock_inbox()
        .counters
        .clone();
    eprintln!(
        "peer faults {}; bridge {counters:?}; peer got {} cmd_vel",
        report["faults"],
        cmds.len()
    );
    assert!(
        cmds.iter().any(|c| c.1 > 0.1),
        "garvey never drove: {cmds:?}"
    );

    // 1. Every published command speeds up by at most the acceleration limit over the time
    //    since the previous one (a tick's worth at most), across the stall, the e-stop and
    //    its release. 5 ms of slack for the gap between the limiter's clock and the stamp.
    let mut worst: f64 = 0.0;
    for pair in cmds.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let dt = (b.0 - a.0).clamp(0.0, 0.25) + 0.005;
        let v = speed_up(a.1, b.1) - limits.max_linear_accel_mps2 as f64 * dt;
        let w = speed_up(a.2, b.2) - limits.max_angular_accel_rps2 as f64 * dt;
        worst = worst.max(v).max(w);
        assert!(
            v <= 1e-6 && w <= 1e-6,
            "a jump from {a:?} to {b:?} ({:.3} s apart)",
            b.0 - a.0
        );
    }
    eprintln!("largest speed-up beyond the limit: {worst:+.4}");

    // 2. A stalled main loop: zero within the timeout (and 100 ms).
    let stall = stall_epoch.expect("the main loop stalled");
    let t = zero_after(&cmds, stall).expect("a zero after the stall");
    eprintln!("stall: zero {t:.3} s after the main loop stopped");
    assert!(t <= timeout_s + 0.1, "zero {t:.3} s after the stall");

    // 3. The e-stop in a 10x flood: zero within 100 ms, and nothing else until released.
    let estop = report["faults"]["estop"].as_f64().expect("e-stop sent");
    let release = report["faults"]["estop_release"]
        .as_f64()
        .expect("released");
    let t = zero_after(&cmds, estop).expect("a zero after the e-stop");
    eprintln!("e-stop in a flood: zero {t:.3} s after it was sent");
    assert!(t <= 0.1, "zero {t:.3} s after the e-stop");
    assert!(
        cmds.iter()
            .filter(|c| c.0 > estop + t && c.0 < release)
            .all(|c| c.1 == 0.0 && c.2 == 0.0),
        "moved while the e-stop was pressed"
    );

    // 4. NaN odometry is dropped and counted, not driven on.
    assert!(
        counters.bad_input.get("/odom pose").copied().unwrap_or(0) >= 1,
        "NaN odometry not counted: {:?}",
        counters.bad_input
    );

    // 5. An image that claims more pixels than it carries is refused, not decoded; the
    //    odometry jump and the clock going back crash nothing and move nothing faster
    //    (checked with every command above).
    let rgb_refused: u64 = counters
        .bad_input
        .iter()
        .filter(|(k, _)| k.starts_with("/zed/zed_node/rgb/color/rect/image"))
        .map(|(_, n)| n)
        .sum();
    assert!(
        rgb_refused >= 1,
        "oversized image: {:?}",
        counters.bad_input
    );
    for fault in ["odom_jump", "clock_back", "oversized_image"] {
        assert!(report["faults"][fault].is_number(), "{fault} was not sent");
    }

    // 6. A dead I/O thread ends the mission, and zero still reaches the base, from a
    //    fresh node, with nothing but zero after the kill.
    let kill = kill_epoch.expect("the I/O thread was killed");
    assert!(
        matches!(&outcome, Some(MissionOutcome::Aborted { reason }) if reason.contains("I/O thread died")),
        "{outcome:?}"
    );
    let t = zero_after(&cmds, kill).expect("a zero from the fresh node after the kill");
    eprintln!("I/O thread killed: zero from a fresh node {t:.3} s later");
    assert!(
        cmds.iter()
            .filter(|c| c.0 > kill + 0.05)
            .all(|c| c.1 == 0.0 && c.2 == 0.0),
        "moved after the I/O thread died"
    );
}

#[test]
fn cyclone_map_server_map_and_its_update_and_tf_give_the_floor_map_and_the_pose() {
    let Some(py) = python() else { return };
    let (domain, config) = loopback_config(2);
    let config = Ros2Config {
        map_topic: true,
        pose_source: garvey_ros2::config::PoseSource::Tf,
        tf_parent: "map".into(),
        ..config
    };
    // The peer publishes its map before garvey exists: transient-local must deliver it.
    let mut child = start_peer(
        &py,
        domain,
        &[
            "--map",
            "--tf",
            "--publish-s",
            "6",
            "--silent-s",
            "0.5",
            "--map-update-at",
            "3",
        ],
    );
    std::thread::sleep(Duration::from_millis(500));
    let mut app = App::new();
    app.add_plugin(Ros2Plugin::new(config)).unwrap();
    assert!(
        app.world.get_resource::<FloorMap>().is_none(),
        "no open room: the search waits for /map"
    );
    let deadline = Instant::now() + Duration::from_secs(25);
    let mut pose_x = None;
    let mut first: Option<FloorMap> = None;
    while Instant::now() < deadline && child.try_wait().expect("peer status").is_none() {
        app.world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(50));
        app.update();
        if first.is_none() {
            first = app.world.get_resource::<FloorMap>().cloned();
        }
        let mut robots = app.world.query::<&RobotPose>();
        pose_x = robots.iter(&app.world).next().map(|p| p.0.x);
    }
    let _ = child.kill();
    let out = child.wait_with_output().expect("peer finishes");
    let counters = app
        .world
        .resource::<BridgeLink>()
        .shared
        .lock_inbox()
        .counters
        .clone();
    eprintln!("bridge {counters:?}");
    let map = app.world.get_resource::<FloorMap>().unwrap_or_else(|| {
        panic!(
            "no floor map from /map; peer: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let first = first.expect("the first map");
    assert_eq!((first.grid.width, first.grid.height), (168, 88));
    assert_eq!(first.rooms.rooms.len(), 2, "two rooms segmented");
    assert_eq!(first.rooms.doorways.len(), 1, "joined by one doorway");
    // The update (the map grown by a third room, as slam_toolbox republishes it) replaced
    // it, and the first two rooms kept their ids.
    assert_eq!(counters.maps_received, 2);
    assert_eq!(counters.map_updates_applied, 1);
    assert_eq!((map.grid.width, map.grid.height), (248, 88));
    assert_eq!(map.rooms.rooms.len(), 3, "three rooms segmented");
    assert_eq!(map.rooms.doorways.len(), 2);
    for room in &first.rooms.rooms {
        let c = room.polygon.iter().sum::<glam::Vec2>() / room.polygon.len() as f32;
        assert_eq!(
            map.rooms.room_at(c),
            Some(room.id),
            "room {:?} kept its id",
            room.id
        );
    }
    let origin = app.world.resource::<MapOrigin>();
    assert!(
        origin.description.starts_with("ROS 2 /map"),
        "{}",
        origin.description
    );
    assert!(!origin.simulator_truth);
    // The pose came along map -> odom -> base_link: odom sits 1 m into the map, and the
    // peer moves base_link along x.
    assert!(pose_x.is_some_and(|x| x > 1.05), "pose x {pose_x:?}");
}

/// No map at all (`map_from_depth`): the bridge builds one from the peer's depth frames
/// (a wall 2 m ahead, the chair moving along x) and the odometry, and hands it over as the
/// floor map: the floor between the chair and the wall free, the wall occupied, named as
/// a map built from depth.
#[test]
fn cyclone_depth_frames_build_the_floor_map_when_there_is_none() {
    let Some(py) = python() else { return };
    let (domain, config) = loopback_config(3);
    let config = Ros2Config {
        map_from_depth: true,
        map_update_s: 1.0,
        ..config
    };
    // 320 x 240: every 4th column cast is a ray every 1.4 degrees, dense enough that the
    // floor 1.2 m ahead is crossed by rays in every cell.
    let mut child = start_peer(
        &py,
        domain,
        &[
            "--publish-s",
            "5",
            "--silent-s",
            "0.5",
            "--width",
            "320",
            "--height",
            "240",
        ],
    );
    let mut app = App::new();
    app.add_plugin(Ros2Plugin::new(config)).unwrap();
    assert!(
        app.world.get_resource::<FloorMap>().is_none(),
        "no open room: the search waits for the map built from depth"
    );
    let deadline = Instant::now() + Duration::from_secs(25);
    let mut pose = None;
    while Instant::now() < deadline && child.try_wait().expect("peer status").is_none() {
        app.world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(50));
        app.update();
        let mut robots = app.world.query::<&RobotPose>();
        pose = robots.iter(&app.world).next().map(|p| p.0);
    }
    let _ = child.kill();
    let out = child.wait_with_output().expect("peer finishes");
    let map = app.world.get_resource::<FloorMap>().unwrap_or_else(|| {
        panic!(
            "no floor map built from depth; peer: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let origin = app.world.resource::<MapOrigin>();
    assert!(
        origin.description.contains("built from depth"),
        "{}",
        origin.description
    );
    let pose = pose.expect("a pose");
    let g = &map.grid;
    let state = |dx: f32| {
        let p =
            glam::Vec2::new(pose.x, pose.y) + glam::Vec2::new(pose.yaw.cos(), pose.yaw.sin()) * dx;
        g.cell_of(p).map(|(x, y)| g.get(x, y))
    };
    let line: String = (0..60)
        .map(|i| match state(-1.0 + i as f32 * 0.1) {
            Some(CellState::Free) => '.',
            Some(CellState::Occupied) => '#',
            Some(CellState::Unknown) => '?',
            None => ' ',
        })
        .collect();
    eprintln!("pose {pose:?}, -1 m to 5 m ahead: {line}");
    assert_eq!(state(0.0), Some(CellState::Free), "under the chair");
    assert_eq!(
        state(1.2),
        Some(CellState::Free),
        "between the chair and the wall"
    );
    // The wall: occupied cells across the view 1.5-3 m ahead (the map taken last is up
    // to a second older than the pose, and the wall moved with the chair).
    let ahead = |dx: f32, dy: f32| {
        let p = glam::Vec2::new(pose.x + dx, pose.y + dy);
        g.cell_of(p).map(|(x, y)| g.get(x, y))
    };
    let wall = (0..30)
        .flat_map(|i| (0..21).map(move |j| (1.5 + i as f32 * 0.05, -0.5 + j as f32 * 0.05)))
        .filter(|&(dx, dy)| ahead(dx, dy) == Some(CellState::Occupied))
        .count();
    assert!(
        wall >= 5,
        "the wall about 2 m ahead of the camera: {wall} cells"
    );
    assert!(!map.rooms.rooms.is_empty(), "rooms segmented in it");
}
