//! `garvey map`: the maps a robot can have. `segment` cuts a Nav2 map (YAML plus PGM or
//! PNG, read as map_server reads it) into rooms and doorways and draws them; `from-bag`
//! builds one from a recording's depth (`map_from_bag`); `eval` (with
//! the simulator) scores the rooms garvey segments in simulated robot maps against the
//! generator's own rooms. Thin shells over garvey-maps and garvey-eval.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_maps::draw::draw_rooms;
use garvey_maps::{SegmentConfig, Segmentation, nav2, rooms_file, segment};
use std::path::PathBuf;

/// Arguments of `garvey map`.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: MapCommand,
}

/// The `map` subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum MapCommand {
    /// Segment a Nav2 map (map_server YAML) into rooms and doorways; draw them with --out.
    Segment(SegmentArgs),
    /// Build a map from a recording's depth frames and poses (free along each ray,
    /// obstacles at the hits) and write it as a Nav2 map (YAML and PGM).
    ///
    /// Every RGB-D frame of the bag is folded into a log-odds occupancy grid that grows
    /// with the robot: each cast depth pixel (every 4th in each direction by default)
    /// marks the cells along its ray free and, where it hits something 0.05-1.4 m above
    /// the floor within 4 m, its cell occupied. The pose of each frame is the bag's TF
    /// `map -> base_link` (or its odometry) at the frame's stamp, the camera's pan and tilt
    /// its TF `base_link -> camera_link` (pan 0, tilt 0 where it has none). Unseen cells
    /// stay unknown. A bag cut short gives the map of the frames before the cut. Reads
    /// what `garvey mission --record` writes and ZED-style ROS 2 bags (the topics of
    /// `garvey replay`).
    FromBag(crate::commands::map_from_bag::FromBagArgs),
    #[cfg(feature = "sim")]
    /// Write the map a robot would have of a generated building as a Nav2 map (YAML and
    /// PGM, as map_saver writes them): to try `map segment` or a robot config's `map`.
    FromSim(crate::commands::map_eval::FromSimArgs),
    #[cfg(feature = "sim")]
    /// Score the rooms garvey segments in simulated robot maps against the generator's
    /// rooms (area assigned to the right room, doorway recall, rooms split or merged).
    Eval(crate::commands::map_eval::EvalArgs),
}

/// Arguments of `garvey map segment`.
#[derive(clap::Args, Debug)]
pub struct SegmentArgs {
    /// The map's YAML file (image, resolution, origin, negate, occupied_thresh,
    /// free_thresh, mode), as map_server and slam_toolbox write it.
    pub map: PathBuf,
    /// A rooms file drawn by hand (`[[room]] name = "kitchen", polygon = [[x, y], ...]`):
    /// its rooms replace the segmentation.
    #[arg(long)]
    pub rooms: Option<PathBuf>,
    /// Draw the rooms (one colour each), doorways (red) and obstacles to this PNG.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Openings narrower than twice this separate rooms, metres (the default suits doors
    /// up to 1.1 m).
    #[arg(long, default_value_t = SegmentConfig::default().door_closing_radius_m)]
    pub door_closing_radius_m: f32,
}

/// Loads, segments, draws and prints the rooms (or JSON: `rooms` with id, name, area and
/// polygon, and `doorways`).
pub fn run(args: &MapArgs, cli: &Cli) -> Result<(), CliError> {
    match &args.command {
        MapCommand::Segment(a) => segment_map(a, cli),
        MapCommand::FromBag(a) => crate::commands::map_from_bag::from_bag(a, cli),
        #[cfg(feature = "sim")]
        MapCommand::Eval(a) => crate::commands::map_eval::run(a, cli),
        #[cfg(feature = "sim")]
        MapCommand::FromSim(a) => crate::commands::map_eval::from_sim(a, cli),
    }
}

fn segment_map(args: &SegmentArgs, cli: &Cli) -> Result<(), CliError> {
    if !(args.door_closing_radius_m.is_finite() && args.door_closing_radius_m > 0.0) {
        return Err(CliError::BadInput(anyhow::anyhow!(
            "--door-closing-radius-m must be a positive number of metres, got {}",
            args.door_closing_radius_m
        )));
    }
    let mut grid = nav2::load_map(&args.map).map_err(|e| CliError::BadInput(e.into()))?;
    // As the robot takes a map file (`garvey_maps::holes`).
    garvey_maps::holes::fill_small_holes(&mut grid, garvey_maps::holes::MAX_HOLE_M2);
    if !grid.cells.contains(&garvey_core::ecs::CellState::Free) {
        return Err(CliError::BadInput(anyhow::anyhow!(
            "{}: the map has no free cell, so it has no floor to find rooms in",
            args.map.display()
        )));
    }
    let (seg, names): (Segmentation, Vec<Option<String>>) = match &args.rooms {
        Some(path) => {
            let rooms = rooms_file::load_rooms(path).map_err(|e| CliError::BadInput(e.into()))?;
            let names = rooms.iter().map(|r| r.name.clone()).collect();
            (rooms_file::rasterize(&grid, &rooms), names)
        }
        None => {
            let config = SegmentConfig {
                door_closing_radius_m: args.door_closing_radius_m,
                ..SegmentConfig::default()
            };
            (segment(&grid, &config), Vec::new())
        }
    };
    if let Some(out) = &args.out {
        draw_rooms(&grid, &seg)
            .save(out)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    let name_of = |id: u16| names.get(id as usize).cloned().flatten();
    let rooms: Vec<serde_json::Value> = seg
        .graph
        .rooms
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id.0,
                "name": name_of(r.id.0),
                "area_m2": seg.area_m2(r.id),
                "polygon": r.polygon.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let doorways: Vec<serde_json::Value> = seg
        .graph
        .doorways
        .iter()
        .map(|d| {
            serde_json::json!({
                "a": d.a.0, "b": d.b.0, "center": [d.center.x, d.center.y], "width_m": d.width_m,
            })
        })
        .collect();
    if cli.json {
        println!(
            "{}",
            serde_json::json!({
                "ok": true, "map": args.map, "image": args.out,
                "rooms": rooms, "doorways": doorways,
            })
        );
        return Ok(());
    }
    println!(
        "{}: {} x {} cells of {} m; {} rooms, {} doorways",
        args.map.display(),
        grid.width,
        grid.height,
        grid.resolution_m,
        rooms.len(),
        doorways.len()
    );
    for r in &seg.graph.rooms {
        let name = name_of(r.id.0)
            .map(|n| format!(" ({n})"))
            .unwrap_or_default();
        let c = r.centroid();
        println!(
            "  room {}{name}: {:.1} m², around ({:.2}, {:.2})",
            r.id.0,
            seg.area_m2(r.id),
            c.x,
            c.y
        );
    }
    for d in &seg.graph.doorways {
        println!(
            "  doorway {} <-> {} at ({:.2}, {:.2}), {:.2} m wide",
            d.a.0, d.b.0, d.center.x, d.center.y, d.width_m
        );
    }
    if let Some(out) = &args.out {
        println!("drawn to {}", out.display());
    }
    Ok(())
}
