//! `garvey sim render`: one simulated camera frame as a PNG for people to look at — the
//! RGB image, the colour-mapped depth image and the ground-truth 2D boxes side by side.
//! A thin shell over `garvey_sim::camera` and `garvey_sim::ground_truth`.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::ecs::{CameraIntrinsics, RoomId};
use garvey_core::frames::{CameraFrames, CameraMount};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::camera::{RayScene, RenderSettings, save_preview};
use garvey_sim::generate::{BuildingSpec, generate, sample_viewpoints};
use garvey_sim::ground_truth::frame_truth;
use std::path::PathBuf;
use std::time::Instant;

/// The building `garvey sim render` generates.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum RenderBuilding {
    /// An apartment (4-8 rooms).
    Apartment,
    /// An office floor (6-12 rooms).
    Office,
}

/// Arguments of `garvey sim render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// World seed; the sensor noise uses it too.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Building kind.
    #[arg(long, value_enum, default_value = "apartment")]
    pub building: RenderBuilding,
    /// Room to look into (index as `garvey sim map` labels it); default: the room with
    /// the most furniture.
    #[arg(long)]
    pub room: Option<u32>,
    /// Which of the room's sampled robot viewpoints to use.
    #[arg(long, default_value_t = 0)]
    pub view: usize,
    /// Image width, pixels (ZED2-like intrinsics, 110 degrees horizontal field of view).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Render without depth noise, dropout or image noise.
    #[arg(long)]
    pub noiseless: bool,
    /// Output PNG.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `garvey sim render`.
pub fn run(args: &RenderArgs, cli: &Cli) -> Result<(), CliError> {
    if args.width < 16 || args.height < 16 || args.width > 4096 || args.height > 4096 {
        return Err(anyhow::anyhow!(
            "--width {} --height {}: each must be between 16 and 4096 pixels",
            args.width,
            args.height
        )
        .into());
    }
    let taxonomy = Taxonomy::embedded();
    let kind = match args.building {
        RenderBuilding::Apartment => BuildingKind::Apartment,
        RenderBuilding::Office => BuildingKind::Office,
    };
    let world = generate(&BuildingSpec::new(kind, args.seed), &taxonomy)
        .with_context(|| format!("generating the {kind:?} of seed {}", args.seed))?;
    let room = match args.room {
        Some(r) if (r as usize) < world.rooms.len() => RoomId(r as u16),
        Some(r) => {
            return Err(anyhow::anyhow!(
                "--room {r}: the building of seed {} has rooms 0..={}",
                args.seed,
                world.rooms.len() - 1
            )
            .into());
        }
        None => world
            .rooms
            .iter()
            .max_by_key(|r| {
                (
                    world.objects.iter().filter(|o| o.room == r.id).count(),
                    std::cmp::Reverse(r.id.0),
                )
            })
            .map(|r| r.id)
            .context("the generated building has no rooms")?,
    };
    let views = sample_viewpoints(&world, room, args.view + 1, args.seed);
    let view = views.get(args.view).copied().with_context(|| {
        format!(
            "--view {}: room {} has only {} reachable viewpoints",
            args.view,
            room.0,
            views.len()
        )
    })?;
    let frames = CameraFrames::new(
        view.pose,
        &CameraMount::default(),
        view.pan_rad,
        view.tilt_rad,
    );
    let k = CameraIntrinsics::zed2_like(args.width, args.height);
    let settings = if args.noiseless {
        RenderSettings::noiseless()
    } else {
        RenderSettings::default()
    };
    let started = Instant::now();
    let scene = RayScene::new(&world);
    let built_ms = started.elapsed().as_secs_f64() * 1e3;
    let started = Instant::now();
    let frame = scene.render(&frames, &k, &settings, args.seed);
    let render_ms = started.elapsed().as_secs_f64() * 1e3;
    let truth = frame_truth(&world, &frame, &frames, &k);
    let scene_name = taxonomy.scene_name(world.rooms[room.0 as usize].scene);
    let title = format!(
        "seed {} room {} ({scene_name}) view {}: robot at ({:.2}, {:.2}) heading {:.0}°, pan {:.0}° tilt {:.0}° — {} objects visible",
        args.seed,
        room.0,
        args.view,
        view.pose.x,
        view.pose.y,
        view.pose.yaw.to_degrees(),
        view.pan_rad.to_degrees(),
        view.tilt_rad.to_degrees(),
        truth.objects.len()
    );
    save_preview(
        &args.out,
        &frame,
        &truth,
        &taxonomy,
        &title,
        settings.max_range_m,
    )
    .map_err(anyhow::Error::from)?;
    let valid = frame.depth_m.iter().filter(|z| z.is_finite()).count();
    if cli.json {
        let objects: Vec<_> = truth
            .objects
            .iter()
            .map(|o| {
                serde_json::json!({
                    "id": o.id.0,
                    "class": taxonomy.object_name(o.class),
                    "pixels": o.pixels,
                    "visibility": o.visibility,
                    "bbox_2d": o.bbox_2d,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "ok": true,
                "out": args.out.display().to_string(),
                "room": room.0,
                "scene": scene_name,
                "width": args.width,
                "height": args.height,
                "primitives": scene.primitive_count(),
                "scene_build_ms": built_ms,
                "render_ms": render_ms,
                "valid_depth_fraction": valid as f64 / frame.depth_m.len() as f64,
                "objects": objects,
            })
        );
    } else {
        println!(
            "wrote {}: room {} ({scene_name}), {} objects visible, {} primitives, rendered {}x{} in {render_ms:.1} ms, {:.1}% valid depth",
            args.out.display(),
            room.0,
            truth.objects.len(),
            scene.primitive_count(),
            args.width,
            args.height,
            100.0 * valid as f64 / frame.depth_m.len() as f64
        );
    }
    Ok(())
}
