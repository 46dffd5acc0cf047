//! `garvey map from-bag`: a Nav2 map built from a recording's depth frames and poses, as a
//! robot without a map would build one while it drives (garvey-maps' `mapping`). The poses
//! are read first and looked up at each frame's stamp, with the camera's pan and tilt from
//! TF where the bag has it: a recorder writes a frame's TF after its images, so the pose
//! read before a frame is the previous tick's.

use crate::Cli;
use crate::exit::CliError;
use garvey_core::ecs::{CellState, RgbdFrame};
use garvey_core::frames::CameraMount;
use garvey_maps::mapping::{MappingConfig, OccupancyMapper};
use garvey_maps::nav2;
use garvey_record::reader::ReadEnd;
use garvey_record::replay::{BagTopics, read_bag, read_poses};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Arguments of `garvey map from-bag`.
#[derive(clap::Args, Debug)]
pub struct FromBagArgs {
    /// The bag (MCAP) with RGB-D frames, camera_info and poses (TF `map -> base_link` or
    /// odometry), as `garvey mission --record` or `ros2 bag record -s mcap` writes it.
    pub bag: PathBuf,
    /// The map's YAML file (the PGM is written beside it).
    #[arg(long)]
    pub out: PathBuf,
    /// Cell edge, metres.
    #[arg(long, default_value_t = MappingConfig::default().resolution_m)]
    pub resolution: f32,
    /// Every n-th depth pixel in each direction is cast.
    #[arg(long, default_value_t = MappingConfig::default().pixel_stride)]
    pub pixel_stride: usize,
    /// Hits farther than this mark free up to it only, metres.
    #[arg(long, default_value_t = MappingConfig::default().max_range_m)]
    pub max_range_m: f32,
    /// A frame with no pose within this of its stamp is skipped, seconds.
    #[arg(long, default_value_t = 0.2)]
    pub max_pose_gap_s: f64,
    /// Largest RGB/depth stamp difference of one frame, seconds.
    #[arg(long, default_value_t = 0.02)]
    pub pair_tolerance_s: f64,
}

/// What the frames of a bag did to the map.
#[derive(Debug, Default)]
struct Tally {
    used: u64,
    skipped: BTreeMap<String, u64>,
    default_mount: u64,
    rays: u64,
    invalid_depth: u64,
    obstacle_hits: u64,
    beyond_range: u64,
    /// Base positions of the frames used, for the driven distance.
    path: Vec<(f32, f32)>,
}

impl Tally {
    fn skip(&mut self, why: &str) {
        *self.skipped.entry(why.to_string()).or_default() += 1;
    }
}

/// Reads the poses, folds every frame into the map, writes it and prints a summary.
pub fn from_bag(args: &FromBagArgs, cli: &Cli) -> Result<(), CliError> {
    let bad = |m: String| CliError::BadInput(anyhow::anyhow!(m));
    let config = config_of(args).map_err(bad)?;
    let bag = args.bag.display().to_string();
    let topics = BagTopics::default();
    let (track, _) = read_poses(&args.bag, &topics).map_err(|e| CliError::BadInput(e.into()))?;
    if track.tf.is_empty() && track.odom.is_empty() {
        return Err(bad(format!(
            "{bag}: no pose: no TF {} -> {} on {} and no odometry on {}",
            topics.tf_parent,
            topics.tf_child,
            topics.tf.join(", "),
            topics.odom.join(", ")
        )));
    }
    let stamps = track.tf.iter().chain(&track.odom).map(|(t, _)| *t);
    let (t0, t1) = stamps.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
        (a.min(t), b.max(t))
    });
    let bar = super::progress::bar(
        ((t1 - t0) * 1000.0).max(1.0) as u64,
        "{spinner} map [{bar:40}] {percent}% of the bag's time, eta {eta}",
        cli.json,
    );
    let mut mapper = OccupancyMapper::growing(config);
    let mut tally = Tally::default();
    let mount = CameraMount::default();
    let summary = read_bag(&args.bag, &topics, args.pair_tolerance_s, |f| {
        let stamp = f.frame.stamp_s;
        bar.set_position(((stamp - t0) * 1000.0).max(0.0) as u64);
        let Some((frames, assumed_mount)) = track.frames_at(stamp, args.max_pose_gap_s, &mount)
        else {
            tally.skip("no pose near the frame's stamp");
            return true;
        };
        // No camera TF (a third-party bag): the mount's pose at pan 0, tilt 0, as
        // `garvey replay` assumes then too.
        tally.default_mount += assumed_mount as u64;
        let base = frames.map_from_base.translation;
        let frame = RgbdFrame {
            stamp_s: stamp,
            intrinsics: f.frame.intrinsics,
            frames,
            rgb: Vec::new(),
            depth_m: f.frame.depth_m,
        };
        match mapper.insert_frame(&frame) {
            Ok(u) => {
                tally.used += 1;
                tally.rays += u.rays as u64;
                tally.invalid_depth += u.invalid_depth as u64;
                tally.obstacle_hits += u.obstacle_hits as u64;
                tally.beyond_range += u.beyond_range as u64;
                tally.path.push((base.x, base.y));
            }
            Err(e) => {
                tracing::warn!("{bag}: frame at {stamp:.3} s skipped: {e}");
                tally.skip(&e.to_string());
            }
        }
        true
    })
    .map_err(|e| CliError::BadInput(e.into()))?;
    bar.finish_and_clear();
    let damaged = !matches!(summary.read.end, ReadEnd::Complete | ReadEnd::Stopped);
    let seen = tally.used + tally.skipped.values().sum::<u64>();
    if seen == 0 {
        let why = if damaged {
            format!(" before the damage ({})", summary.read.end_text())
        } else {
            String::new()
        };
        return Err(bad(format!(
            "{bag}: no depth frames{why}: no RGB image on {} paired with depth on {} \
             (camera_info on {}); {} messages read",
            topics.rgb.join(" or "),
            topics.depth.join(" or "),
            topics.camera_info.join(" or "),
            summary.read.messages
        )));
    }
    if tally.used == 0 {
        return Err(bad(format!(
            "{bag}: none of its {seen} depth frames could be used: {:?}",
            tally.skipped
        )));
    }
    if damaged {
        tracing::warn!(
            "{bag}: {}; the map holds the frames before it",
            summary.read.end_text()
        );
    }
    let grid = mapper.to_grid();
    nav2::save_map(&grid, &args.out).map_err(|e| CliError::BadInput(e.into()))?;
    let count = |s| grid.cells.iter().filter(|c| **c == s).count();
    let (free, occupied) = (count(CellState::Free), count(CellState::Occupied));
    let driven_m: f32 = tally
        .path
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
        .sum();
    let start = tally.path[0];
    // The route at a point per half metre: enough to judge the map near it, short on a
    // long bag.
    let mut route = vec![start];
    for &p in &tally.path {
        let last = route[route.len() - 1];
        if (p.0 - last.0).hypot(p.1 - last.1) >= 0.5 {
            route.push(p);
        }
    }
    if cli.json {
        println!(
            "{}",
            serde_json::json!({
                "ok": true,
                "bag": args.bag,
                "map": args.out,
                "stopped": summary.read.end_text(),
                "frames_used": tally.used,
                "frames_skipped": tally.skipped.values().sum::<u64>(),
                "skipped": tally.skipped,
                "frames_without_camera_tf": tally.default_mount,
                "rays": tally.rays,
                "invalid_depth_pixels": tally.invalid_depth,
                "obstacle_hits": tally.obstacle_hits,
                "rays_beyond_range": tally.beyond_range,
                "width": grid.width,
                "height": grid.height,
                "resolution_m": grid.resolution_m,
                "origin": [grid.origin.x, grid.origin.y],
                "free_cells": free,
                "occupied_cells": occupied,
                "start": [start.0, start.1],
                "driven_m": driven_m,
                "route": route.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
            })
        );
        return Ok(());
    }
    println!(
        "{}: {} x {} cells of {} m from {} frames of {bag} ({} skipped), {driven_m:.1} m driven",
        args.out.display(),
        grid.width,
        grid.height,
        grid.resolution_m,
        tally.used,
        seen - tally.used,
    );
    println!(
        "  {free} free cells, {occupied} occupied; {} invalid depth pixels of {} sampled",
        tally.invalid_depth,
        tally.invalid_depth + tally.rays
    );
    for (why, n) in &tally.skipped {
        println!("  skipped {n}: {why}");
    }
    if tally.default_mount > 0 {
        println!(
            "  {} frames had no camera TF ({} -> {}): the camera was taken at pan 0, tilt 0",
            tally.default_mount, topics.tf_child, topics.tf_camera
        );
    }
    if damaged {
        println!("  the bag is {}", summary.read.end_text());
    }
    Ok(())
}

/// The mapping settings of the arguments, or which argument is wrong.
fn config_of(args: &FromBagArgs) -> Result<MappingConfig, String> {
    let positive = |name: &str, v: f32| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!(
                "--{name} must be a positive number of metres, got {v}"
            ))
        }
    };
    positive("resolution", args.resolution)?;
    positive("max-range-m", args.max_range_m)?;
    if args.pixel_stride == 0 {
        return Err("--pixel-stride must be at least 1".into());
    }
    Ok(MappingConfig {
        resolution_m: args.resolution,
        pixel_stride: args.pixel_stride,
        max_range_m: args.max_range_m,
        ..MappingConfig::default()
    })
}
