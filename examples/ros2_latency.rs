//! End-to-end latency of `garvey ros2` over loopback: image in, scene belief out.
//!
//! A Python Cyclone DDS peer (`plugins/ros2/tests/cyclone_peer.py`) plays a ZED2 at W x H
//! (bgra8 RGB, 32FC1 depth, camera_info, odometry) at R Hz. garvey runs the robot's
//! mission file exactly as `garvey ros2` builds it (bridge, perception, SOOR, planner,
//! viewpoint), on a private DDS domain on 127.0.0.1. Reported: frames sent, paired, taken,
//! dropped, and the latency from an image's header stamp to the end of the tick that
//! consumed it (after Perceive and Understand), p50 / p95 / max, plus the tick time.
//!
//! The peer's images are frames garvey's simulator rendered in five furnished rooms
//! (`rendered`, the default), so the detector meets as many proposals as it would in a
//! real room, or one flat colour at 2 m (`uniform`, nearly no proposals). The peer's
//! odometry does not match the rendered views: this measures time, not maps.
//!
//! `cargo run --release --example ros2_latency -- [seconds] [width] [height] [rate_hz] [perception] [images]`
//! (defaults: 20 640 480 15 onnx rendered; the mission is `scenarios/robot.toml`).

#[path = "../src/registry.rs"]
mod registry;

use garvey_core::mission::Mission;
use garvey_core::prelude::*;
use garvey_core::taxonomy::Taxonomy;
use garvey_ros2::plugin::BridgeLink;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CYCLONE_LOOPBACK: &str = r#"<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>"#;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (seconds, width, height, rate) = (arg(0, 20.0), arg(1, 640.0), arg(2, 480.0), arg(3, 15.0));
    let perception = args.get(4).cloned().unwrap_or_else(|| "onnx".into());
    let images = args.get(5).cloned().unwrap_or_else(|| "rendered".into());
    let frames_dir = match images.as_str() {
        "rendered" => Some(render_peer_frames(width as u32, height as u32)?),
        "uniform" => None,
        other => anyhow::bail!("images must be `rendered` or `uniform`, not `{other}`"),
    };
    let domain = 150 + (std::process::id() % 50) as u16;
    // The robot's own file, moved to a private domain on loopback and to the peer's size.
    let text = std::fs::read_to_string("scenarios/robot.toml")?
        .replace("domain_id = 0 ", &format!("domain_id = {domain} "))
        .replace("networks = []", "networks = [\"127.0.0.1\"]")
        .replace("width = 640 ", &format!("width = {} ", width as u32))
        .replace("height = 480\n", &format!("height = {}\n", height as u32))
        .replace("rate_hz = 15\n", &format!("rate_hz = {rate}\n"));
    let mut mission = Mission::from_toml_str(&text, "scenarios/robot.toml (loopback)")?;
    // `onnx` keeps the file's perception settings (its proposal cap).
    if perception != "onnx" {
        mission.set_plugin("perception", &perception);
    }
    let taxonomy = Taxonomy::embedded();
    let registry = registry::plugins();
    mission.validate(&taxonomy, &registry)?;
    let mut app = mission.build_app(taxonomy, &registry, 1)?;

    let py = garvey_ros_msgs::interop::python_or_skip("the ROS 2 latency benchmark")
        .ok_or_else(|| anyhow::anyhow!("the benchmark needs the interop Python"))?;
    let mut peer = Command::new(py);
    if let Some(dir) = &frames_dir {
        peer.arg("plugins/ros2/tests/cyclone_peer.py")
            .arg("--frames")
            .arg(dir);
    } else {
        peer.arg("plugins/ros2/tests/cyclone_peer.py");
    }
    let mut child = peer
        .args(["--domain", &domain.to_string()])
        .args(["--publish-s", &seconds.to_string(), "--silent-s", "1.0"])
        .args(["--width", &(width as u32).to_string()])
        .args(["--height", &(height as u32).to_string()])
        .args(["--rate", &rate.to_string()])
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .env("ROS_DISTRO", "jazzy")
        .stdout(Stdio::piped())
        .spawn()?;
    let deadline = Instant::now() + Duration::from_secs_f64(seconds + 20.0);
    let (mut latencies_ms, mut tick_ms) = (Vec::new(), Vec::new());
    // When the mission ended, if it did: a mission over (a target found) stops planning,
    // and the ticks after it are cheaper, so the figures say so.
    let started = Instant::now();
    let mut ended_after_s = None;
    while Instant::now() < deadline {
        let ready = app
            .world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(100));
        let t0 = Instant::now();
        app.update();
        if ready {
            tick_ms.push(t0.elapsed().as_secs_f64() * 1e3);
            let link = app.world.resource::<BridgeLink>();
            let now_s = link.mission_s(Instant::now());
            if let Some(f) = &app.world.resource::<LatestFrame>().0 {
                latencies_ms.push((now_s - f.stamp_s) * 1e3);
            }
        }
        if ended_after_s.is_none() && app.world.resource::<MissionStatus>().is_over() {
            ended_after_s = Some(started.elapsed().as_secs_f64());
        }
        if child.try_wait()?.is_some() {
            break;
        }
    }
    let out = child.wait_with_output()?;
    if let Some(dir) = &frames_dir {
        let _ = std::fs::remove_dir_all(dir);
    }
    let stats = app
        .world
        .get_resource::<garvey_perception::plugin::PerceptionStats>()
        .cloned()
        .unwrap_or_default();
    let peer: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or(serde_json::json!({ "sent_frames": -1 }));
    let counters = app
        .world
        .resource::<BridgeLink>()
        .shared
        .inbox
        .lock()
        .map_err(|_| anyhow::anyhow!("bridge inbox poisoned"))?
        .counters
        .clone();
    latencies_ms.sort_by(f64::total_cmp);
    tick_ms.sort_by(f64::total_cmp);
    let pct = |v: &[f64], p: f64| {
        v.get(((v.len() as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "{}",
        serde_json::json!({
            "image": format!("{}x{} bgra8 + 32FC1 at {rate} Hz for {seconds} s, {images}", width as u32, height as u32),
            "perception_frames": stats.frames,
            "detections_per_frame": stats.detections as f64 / stats.frames.max(1) as f64,
            "sent": peer["sent_frames"],
            "paired_by_bridge": counters.frames,
            "taken_by_app": latencies_ms.len(),
            "dropped_queue": counters.frames_dropped_queue,
            "unpaired_images": counters.images_unpaired,
            "bad_input": counters.bad_input,
            "latency_ms": { "p50": pct(&latencies_ms, 0.5), "p95": pct(&latencies_ms, 0.95), "max": latencies_ms.last() },
            "tick_ms": { "p50": pct(&tick_ms, 0.5), "p95": pct(&tick_ms, 0.95) },
            "plugins": app.plugin_names(),
            "mission_outcome": app.world.resource::<MissionStatus>().outcome.as_ref().map(|o| format!("{o:?}")),
            "mission_ended_after_s": ended_after_s,
        })
    );
    Ok(())
}

/// Renders the peer's frames (bgra8 and little-endian 32FC1, `rgb_N.bgra`, `depth_N.f32`)
/// in five furnished rooms, three pan angles each, into a fresh temporary folder.
fn render_peer_frames(width: u32, height: u32) -> anyhow::Result<std::path::PathBuf> {
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount};
    use garvey_sim::camera::{RayScene, RenderSettings};
    let taxonomy = Taxonomy::embedded();
    let dir = std::env::temp_dir().join(format!("garvey_ros2_latency_{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let k = CameraIntrinsics::zed2_like(width, height);
    let mut n = 0;
    for (scene, seed) in [
        ("living_room", 7),
        ("kitchen", 3),
        ("office", 5),
        ("bedroom", 2),
        ("conference_room", 4),
    ] {
        let id = taxonomy.scene_id(scene)?;
        let world = garvey_sim::generate::generate_room(id, seed, &taxonomy);
        let rays = RayScene::new(&world);
        for pan in [-0.6f32, 0.0, 0.6] {
            let frames = CameraFrames::new(world.start, &CameraMount::default(), pan, -0.2);
            let f = rays.render(&frames, &k, &RenderSettings::default(), n);
            let bgra: Vec<u8> = f
                .rgb
                .chunks_exact(3)
                .flat_map(|p| [p[2], p[1], p[0], 255])
                .collect();
            let depth: Vec<u8> = f.depth_m.iter().flat_map(|d| d.to_le_bytes()).collect();
            std::fs::write(dir.join(format!("rgb_{n}.bgra")), bgra)?;
            std::fs::write(dir.join(format!("depth_{n}.f32")), depth)?;
            n += 1;
        }
    }
    Ok(dir)
}
