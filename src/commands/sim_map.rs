//! `garvey sim map`: draws a generated building's floor plan as a PNG — walls, doorways,
//! furniture footprints coloured by class kind, room labels with their true scene class,
//! the targets and the start pose. A thin shell over `garvey_sim::generate` and
//! `garvey_mission::map_drawing` (the one map drawer, which draws core's ground truth).

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_mission::map_drawing::draw_map;
use garvey_sim::generate::{BuildingSpec, generate, scenes_by_name};
use std::path::PathBuf;

/// The building kind to draw.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapBuilding {
    /// An apartment (4-8 rooms).
    Apartment,
    /// An office floor (6-12 rooms).
    Office,
}

/// Arguments of `garvey sim map`.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    /// World seed (the same seed always gives the same building).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Building kind.
    #[arg(long, value_enum, default_value = "apartment")]
    pub building: MapBuilding,
    /// Number of rooms, corridor included (apartments 4-8, offices 6-12); default: random
    /// within the range.
    #[arg(long)]
    pub rooms: Option<u32>,
    /// Scene classes the building must contain, comma separated (e.g. `kitchen,library`).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Vec<String>,
    /// Scene classes whose rooms get their doors shut (as a mission's
    /// `world = { use = "sim", closed_scenes = [...] }`), comma separated.
    #[arg(long, value_delimiter = ',')]
    pub closed_scenes: Vec<String>,
    /// Clutter multiplier, 0..5 (as a mission's `world = { use = "sim", clutter = ... }`).
    #[arg(long, default_value_t = 1.0)]
    pub clutter: f32,
    /// Output PNG.
    #[arg(long, default_value = "map.png")]
    pub out: PathBuf,
}

/// Generates the building and draws it; prints a one-line summary (or JSON).
pub fn run(args: &MapArgs, cli: &Cli) -> Result<(), CliError> {
    let taxonomy = Taxonomy::embedded();
    let kind = match args.building {
        MapBuilding::Apartment => BuildingKind::Apartment,
        MapBuilding::Office => BuildingKind::Office,
    };
    let scenes = scenes_by_name(&args.scenes, &taxonomy).context("--scenes")?;
    let closed_scenes =
        scenes_by_name(&args.closed_scenes, &taxonomy).context("--closed-scenes")?;
    let spec = BuildingSpec {
        rooms: args.rooms,
        scenes,
        closed_scenes,
        clutter: args.clutter,
        ..BuildingSpec::new(kind, args.seed)
    };
    let world = generate(&spec, &taxonomy).context("generating the building")?;
    draw_map(&world.truth(), &taxonomy, &args.out)?;
    let rooms: Vec<String> = world
        .rooms
        .iter()
        .map(|r| taxonomy.scene_name(r.scene).to_string())
        .collect();
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": true, "out": args.out, "seed": args.seed, "rooms": rooms, "objects": world.objects.len() })
        );
    } else {
        println!(
            "{}: {} rooms ({}), {} objects",
            args.out.display(),
            rooms.len(),
            rooms.join(", "),
            world.objects.len()
        );
    }
    Ok(())
}

impl From<garvey_mission::map_drawing::DrawError> for CliError {
    fn from(e: garvey_mission::map_drawing::DrawError) -> Self {
        CliError::BadInput(e.into())
    }
}
