//! Throughput and latency of the bridge with a ZED2-like peer over loopback.
//!
//! A Python Cyclone DDS peer (`tests/cyclone_peer.py`) publishes W x H bgra8 RGB, 32FC1
//! depth, camera_info and odometry at R Hz; garvey's App runs at the camera's pace with
//! the bridge as `world`. Reported: frames sent, paired, taken by the App, dropped or
//! unpaired, and latency from the image's header stamp (the peer's wall clock) to the end
//! of the tick that consumed it (after Perceive and Understand), p50/p95/max.
//!
//! `cargo run -p garvey-ros2 --example zed_loopback -- [seconds] [width] [height] [rate_hz]`

use garvey_core::prelude::*;
use garvey_ros2::plugin::BridgeLink;
use garvey_ros2::{Ros2Config, Ros2Plugin};
use std::net::Ipv4Addr;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CYCLONE_LOOPBACK: &str = r#"<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>"#;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (seconds, width, height, rate) = (arg(0, 20.0), arg(1, 640.0), arg(2, 480.0), arg(3, 15.0));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let py = garvey_record::interop::python_or_skip("the loopback benchmark")
        .expect("the benchmark needs the interop Python (pip could not reach the index)");
    let domain = 150 + (std::process::id() % 50) as u16;
    let config = Ros2Config {
        domain_id: domain,
        networks: vec![Ipv4Addr::LOCALHOST],
        frame_queue: 8,
        ..Ros2Config::default()
    };
    let mut app = App::new();
    app.add_plugin(Ros2Plugin::new(config))
        .expect("bridge starts");
    let mut child = Command::new(py)
        .arg(root.join("plugins/ros2/tests/cyclone_peer.py"))
        .args([
            "--domain",
            &domain.to_string(),
            "--publish-s",
            &seconds.to_string(),
            "--silent-s",
            "1.0",
        ])
        .args([
            "--width",
            &(width as u32).to_string(),
            "--height",
            &(height as u32).to_string(),
        ])
        .args(["--rate", &rate.to_string()])
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .env("ROS_DISTRO", "jazzy")
        .stdout(Stdio::piped())
        .spawn()
        .expect("python peer");
    let deadline = Instant::now() + Duration::from_secs_f64(seconds + 20.0);
    let mut latencies_ms = Vec::new();
    let mut tick_ms = Vec::new();
    while Instant::now() < deadline {
        let ready = app
            .world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(100));
        let t0 = Instant::now();
        app.update();
        tick_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        if ready {
            let link = app.world.resource::<BridgeLink>();
            let now_s = link.mission_s(Instant::now());
            if let Some(f) = &app.world.resource::<LatestFrame>().0 {
                latencies_ms.push((now_s - f.stamp_s) * 1e3);
            }
        }
        if child.try_wait().expect("status").is_some() {
            break;
        }
    }
    let out = child.wait_with_output().expect("peer output");
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or(serde_json::json!({ "sent_frames": -1 }));
    let counters = app
        .world
        .resource::<BridgeLink>()
        .shared
        .inbox
        .lock()
        .unwrap()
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
            "image": format!("{}x{} bgra8 + 32FC1 at {rate} Hz for {seconds} s", width as u32, height as u32),
            "sent": report["sent_frames"],
            "paired_by_bridge": counters.frames,
            "taken_by_app": latencies_ms.len(),
            "dropped_queue": counters.frames_dropped_queue,
            "unpaired_images": counters.images_unpaired,
            "bad_input": counters.bad_input,
            "latency_ms": { "p50": pct(&latencies_ms, 0.5), "p95": pct(&latencies_ms, 0.95), "max": latencies_ms.last() },
            "app_tick_ms": { "p50": pct(&tick_ms, 0.5), "p95": pct(&tick_ms, 0.95) },
            "plugins": app.plugin_names(),
        })
    );
}
