//! `garvey replay BAG.mcap`: run perception and scene understanding on a ROS 2 bag, print
//! each room's scene belief over time and the final objects.
//!
//! Frames go through the same App as a live run, with whatever `perception` and `scene`
//! plugins this binary has (or the ones named on the command line). A damaged bag is
//! processed as far as it is readable, and the report says where and why it stopped.

use crate::exit::CliError;
use crate::{Cli, registry};
use anyhow::Context;
use garvey_core::App;
use garvey_core::ecs::{
    DetectedObject, FloorMap, FrameCaptured, LatestFrame, MissionClock, RgbdFrame, Room,
    SceneBelief,
};
use garvey_core::frames::{CameraFrames, CameraMount};
use garvey_core::mission::{ActiveMission, Mission};
use garvey_core::plugin::PluginSettings;
use garvey_core::taxonomy::Taxonomy;
use garvey_mission::runner::Runner;
use garvey_record::replay::{BagTopics, read_bag, read_poses};
use garvey_record::{RecordPlugin, install_ctrl_c_handler, stop_requested};
use std::path::PathBuf;

/// Arguments of `garvey replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The bag (MCAP, e.g. from `ros2 bag record -s mcap` or `garvey ... --record`).
    pub bag: PathBuf,
    /// Use only these topics (comma-separated), e.g. the RGB, depth, camera_info and odom
    /// topics of one camera. Default: the ZED2 names of both wrapper generations, /odom, /tf.
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Record the replayed run (frames, beliefs, objects) to this MCAP file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Perception plugin (default: `onnx` if this binary has it).
    #[arg(long)]
    pub perception: Option<String>,
    /// Scene plugin (default: `soor` if this binary has it).
    #[arg(long)]
    pub scene: Option<String>,
    /// Largest RGB/depth stamp difference of one frame, seconds.
    #[arg(long, default_value_t = 0.02)]
    pub pair_tolerance_s: f64,
    /// A frame's pose (TF, else odometry) is looked up at its stamp: samples farther than
    /// this are not used, seconds (then the newest pose read before the frame is).
    #[arg(long, default_value_t = 0.2)]
    pub max_pose_gap_s: f64,
    /// Print the beliefs at most this often, bag seconds.
    #[arg(long, default_value_t = 1.0)]
    pub print_every_s: f64,
    /// Stop after this many frames.
    #[arg(long)]
    pub max_frames: Option<u64>,
}

/// The mission a replay runs under: no world plugin (the bag is the world).
const REPLAY_MISSION: &str = r#"
[mission]
name = "replay"
[world]
building = "apartment"
[target]
class = "keys"
[budget]
time_s = 1e12
"#;

fn beliefs(app: &mut App, taxonomy: &Taxonomy) -> Vec<serde_json::Value> {
    let mut q = app.world.query::<(&Room, &SceneBelief)>();
    let mut out: Vec<serde_json::Value> = q
        .iter(&app.world)
        .map(|(r, b)| {
            let top: Vec<serde_json::Value> = b
                .top_k(3)
                .into_iter()
                .map(|(c, p)| serde_json::json!({ "scene": taxonomy.scene_name(c), "p": p }))
                .collect();
            serde_json::json!({ "room": r.id.0, "top": top, "frames": b.frames, "evidence": b.evidence })
        })
        .collect();
    out.sort_by_key(|v| v["room"].as_u64());
    out
}

/// Replays the bag; exit 2 for an unreadable file or unknown plugin.
pub fn run(args: &ReplayArgs, cli: &Cli) -> Result<(), CliError> {
    let mut topics = BagTopics::default();
    if !args.topics.is_empty() {
        topics
            .restrict(&args.topics)
            .map_err(|e| CliError::BadInput(anyhow::anyhow!("--topics: {e}")))?;
    }
    let taxonomy = Taxonomy::embedded();
    let mission = Mission::from_toml_str(REPLAY_MISSION, "replay")?;
    let registry = registry::plugins();
    let mut app = App::new();
    app.insert_resource(taxonomy.clone())
        .insert_resource(ActiveMission {
            file: mission.file.clone(),
            seed: 0,
            origin: "replay".into(),
        })
        .insert_resource(FloorMap::open(100.0))
        .insert_resource(MissionClock {
            external: true,
            ..MissionClock::default()
        });
    let mut pipeline = Vec::new();
    for (role, chosen, default) in [
        ("perception", &args.perception, "onnx"),
        ("scene", &args.scene, "soor"),
    ] {
        let name = chosen.clone().unwrap_or_else(|| default.to_string());
        if chosen.is_none() && !registry.contains(role, &name) {
            tracing::warn!("no `{name}` {role} plugin in this binary; replay runs without {role}");
            continue;
        }
        // A default plugin that cannot start (its model is not trained yet) is skipped with
        // a warning; one the user asked for by name is an error.
        let built = registry
            .build(&PluginSettings::empty(role, &name))
            .and_then(|p| app.add_boxed_plugin(p).map(|_| ()));
        match built {
            Ok(_) => pipeline.push(format!("{role}={name}")),
            Err(e) if chosen.is_none() => {
                tracing::warn!(
                    "{role} plugin `{name}` cannot start ({e}); replay runs without {role}"
                )
            }
            Err(e) => return Err(e.into()),
        }
    }
    if let Some(path) = &args.record {
        app.add_plugin(RecordPlugin::to_file(path))
            .with_context(|| format!("recording to {}", path.display()))?;
    }
    install_ctrl_c_handler();
    if !cli.json {
        println!(
            "replaying {} through [{}]",
            args.bag.display(),
            if pipeline.is_empty() {
                "no perception or scene plugin: frames are decoded and counted only".to_string()
            } else {
                pipeline.join(", ")
            }
        );
    }

    // Each frame's camera where it was at the frame's stamp: a recorder writes a frame's
    // TF after its images, so the newest pose read before a frame is the previous tick's,
    // and the pan-tilt's pose is in TF too.
    let (track, _) = read_poses(&args.bag, &topics).map_err(|e| CliError::BadInput(e.into()))?;
    let mut frames_without_camera_tf = 0u64;
    let mount = CameraMount::default();
    // The one runner ticks the app, once per paired frame, under the replay's budget.
    let mut runner = Runner::new(&mission.file.budget);
    let mut ended = false;
    let mut first_stamp: Option<f64> = None;
    let mut last_print: Option<f64> = None;
    let mut frames = 0u64;
    let mut timeline = Vec::new();
    let summary = read_bag(&args.bag, &topics, args.pair_tolerance_s, |f| {
        let t0 = *first_stamp.get_or_insert(f.frame.stamp_s);
        let t_s = f.frame.stamp_s - t0;
        {
            let mut clock = app.world.resource_mut::<MissionClock>();
            clock.dt_s = (t_s - clock.time_s).max(0.0);
            clock.time_s = t_s;
        }
        let (camera, assumed_mount) = track
            .frames_at(f.frame.stamp_s, args.max_pose_gap_s, &mount)
            .unwrap_or_else(|| {
                let pose = f.pose.unwrap_or_default();
                (CameraFrames::new(pose, &mount, 0.0, 0.0), true)
            });
        frames_without_camera_tf += assumed_mount as u64;
        app.world.resource_mut::<LatestFrame>().0 = Some(RgbdFrame {
            stamp_s: t_s,
            intrinsics: f.frame.intrinsics,
            frames: camera,
            rgb: f.frame.rgb,
            depth_m: f.frame.depth_m,
        });
        {
            let mut hb = app
                .world
                .resource_mut::<garvey_core::safety::SensorHeartbeat>();
            hb.camera_s = Some(t_s);
            hb.odometry_s = f.pose.map(|_| t_s);
        }
        app.world.write_message(FrameCaptured { stamp_s: t_s });
        ended = runner.tick(&mut app).is_some();
        frames += 1;
        if last_print.is_none_or(|p| t_s - p >= args.print_every_s) {
            last_print = Some(t_s);
            let b = beliefs(&mut app, &taxonomy);
            if !cli.json {
                for r in &b {
                    let top: Vec<String> = r["top"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(|s| {
                            format!(
                                "{} {:.2}",
                                s["scene"].as_str().unwrap_or("?"),
                                s["p"].as_f64().unwrap_or(0.0)
                            )
                        })
                        .collect();
                    println!(
                        "t={t_s:7.2}s room {}: {} ({} frames)",
                        r["room"],
                        top.join(", "),
                        r["frames"]
                    );
                }
            }
            timeline.push(serde_json::json!({ "t_s": t_s, "rooms": b }));
        }
        !ended && !stop_requested() && args.max_frames.is_none_or(|m| frames < m)
    })
    .map_err(|e| CliError::BadInput(e.into()))?;
    let final_beliefs = beliefs(&mut app, &taxonomy);
    let mut q = app.world.query::<&DetectedObject>();
    let mut objects: Vec<serde_json::Value> = q
        .iter(&app.world)
        .map(|o| {
            serde_json::json!({
                "id": o.id.0,
                "class": taxonomy.object_name(o.class),
                "confidence": o.confidence,
                "center": [o.bbox.center.x, o.bbox.center.y, o.bbox.center.z],
                "size": [o.bbox.half_extents.x * 2.0, o.bbox.half_extents.y * 2.0, o.bbox.half_extents.z * 2.0],
                "observations": o.observations,
            })
        })
        .collect();
    objects.sort_by_key(|o| o["id"].as_u64());
    drop(app); // finalises --record
    if cli.json {
        println!(
            "{}",
            serde_json::json!({
                "ok": true,
                "bag": args.bag,
                "pipeline": pipeline,
                "frames": frames,
                "frames_without_camera_tf": frames_without_camera_tf,
                "read": summary.read,
                "stopped": summary.read.end_text(),
                "topics": summary.topics,
                "bad_input": summary.bad_input,
                "pairing": summary.pairing,
                "beliefs_over_time": timeline,
                "final_beliefs": final_beliefs,
                "objects": objects,
            })
        );
    } else {
        println!(
            "frames: {frames} paired ({} unpaired images, {} rejected pairs)",
            summary.pairing.unpaired, summary.pairing.rejected
        );
        for (topic, n) in &summary.topics {
            println!("  {topic}: {n} messages");
        }
        if frames_without_camera_tf > 0 {
            println!(
                "  {frames_without_camera_tf} frames without the camera's TF ({} -> {}) near their stamp: the camera taken at its mount's pose, pan 0, tilt 0",
                topics.tf_child, topics.tf_camera
            );
        }
        for (what, n) in &summary.bad_input {
            println!("  dropped {n}: {what}");
        }
        for (offset, why) in &summary.read.skipped_chunks {
            println!("  skipped the chunk at byte {offset}: {why}");
        }
        println!(
            "read: {} ({} chunks, {} bytes)",
            summary.read.end_text(),
            summary.read.chunks,
            summary.read.bytes_read
        );
        println!("objects: {}", objects.len());
        for o in &objects {
            println!(
                "  #{} {} {:.2} at ({:.2}, {:.2}, {:.2})",
                o["id"],
                o["class"].as_str().unwrap_or("?"),
                o["confidence"].as_f64().unwrap_or(0.0),
                o["center"][0].as_f64().unwrap_or(0.0),
                o["center"][1].as_f64().unwrap_or(0.0),
                o["center"][2].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(())
}
