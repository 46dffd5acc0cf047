//! `garvey ros2` stops cleanly on SIGTERM and SIGHUP, as on Ctrl-C: it says so, ends the
//! run as interrupted (exit 1: not found), and leaves a finalised recording behind, which
//! a service manager's stop or a closed terminal would otherwise cut off mid-chunk.
//!
//! No DDS peer is needed: with no camera the bridge holds the base at zero, and the run
//! waits for its signal.
#![cfg(unix)]

use garvey_record::reader::{ReadEnd, read_messages};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// scenarios/robot.toml on a DDS domain of this test's own, on loopback only.
fn robot_mission(dir: &Path, domain: u32) -> std::path::PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/robot.toml")).unwrap();
    let text = text
        .replace("domain_id = 0 ", &format!("domain_id = {domain} "))
        .replace("networks = []", "networks = [\"127.0.0.1\"]")
        .replace(
            "model = \"assets/models/",
            &format!("model = \"{}/assets/models/", root.display()),
        );
    assert!(
        text.contains(&format!("domain_id = {domain}")),
        "robot.toml changed"
    );
    let path = dir.join("robot.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn stops_cleanly_on(signal: libc::c_int, name: &str, domain: u32) {
    let dir = tempfile::tempdir().unwrap();
    let mission = robot_mission(dir.path(), domain);
    let bag = dir.path().join("run.mcap");
    // To a file, not a pipe: nobody reads a pipe while the run goes on, and DDS warnings
    // would fill it and block the process.
    let log = dir.path().join("stderr.log");
    let mut child = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(["ros2", "--config"])
        .arg(&mission)
        .arg("--record")
        .arg(&bag)
        .args(["--duration-s", "120"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .expect("garvey ros2 starts");
    // The recording is opened once the models are loaded and the App is built; a second
    // later the main loop is ticking.
    let ready_by = Instant::now() + Duration::from_secs(60);
    while !bag.exists() {
        assert!(
            Instant::now() < ready_by,
            "{name}: garvey ros2 never started recording"
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "{name}: garvey ros2 exited early ({status}): {}",
                std::fs::read_to_string(&log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(1));
    // SAFETY: a plain kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
    let exit_by = Instant::now() + Duration::from_secs(20);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > exit_by {
            let _ = child.kill();
            panic!("{name}: garvey ros2 did not stop within 20 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = child.wait().unwrap();
    let stderr = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(status.code(), Some(1), "{name}: {stderr}");
    assert!(
        stderr.contains("stopping: zero velocity"),
        "{name}: {stderr}"
    );
    let mut messages = 0;
    let report = read_messages(&bag, |_| {
        messages += 1;
        true
    })
    .unwrap();
    assert_eq!(
        report.end,
        ReadEnd::Complete,
        "{name}: {}",
        report.end_text()
    );
    eprintln!("{name}: stopped, recording complete ({messages} messages)");
}

#[test]
fn sigterm_and_sighup_stop_the_robot_run_and_finalise_the_recording() {
    let domain = 150 + std::process::id() % 50;
    stops_cleanly_on(libc::SIGTERM, "SIGTERM", domain);
    stops_cleanly_on(libc::SIGHUP, "SIGHUP", domain);
}
