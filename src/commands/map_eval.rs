//! `garvey map eval`: how well garvey finds rooms in the map a robot would have, over
//! seeded buildings: the fraction of the floor assigned to the right room, doorway recall
//! and rooms split or merged. A shell over `garvey_eval::segmentation`.

use crate::Cli;
use crate::exit::CliError;
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_eval::segmentation::score_buildings;
use garvey_maps::SegmentConfig;
use garvey_maps::robot_map::RobotMapDefects;

/// The building kind.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalBuilding {
    /// Apartments (4-8 rooms).
    Apartment,
    /// Office floors (6-12 rooms).
    Office,
}

/// Arguments of `garvey map eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// Building kind.
    #[arg(long, value_enum, default_value = "apartment")]
    pub building: EvalBuilding,
    /// First seed (evaluation seeds are 1-100; 100000 and up are the training split).
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Number of buildings.
    #[arg(long, default_value_t = 50)]
    pub count: u64,
    /// Score the perfect rasterised plan instead of the default robot map's defects.
    #[arg(long)]
    pub perfect: bool,
}

/// Arguments of `garvey map from-sim`.
#[derive(clap::Args, Debug)]
pub struct FromSimArgs {
    /// Building kind.
    #[arg(long, value_enum, default_value = "apartment")]
    pub building: EvalBuilding,
    /// World seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The map's YAML file (the PGM is written beside it).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// The perfect rasterised plan, without the default robot map's defects.
    #[arg(long)]
    pub perfect: bool,
}

/// Generates the building and writes its robot map.
pub fn from_sim(args: &FromSimArgs, cli: &Cli) -> Result<(), CliError> {
    let kind = kind_of(args.building);
    let defects = defects(args.perfect);
    let world = garvey_sim::generate::generate(
        &garvey_sim::generate::BuildingSpec::new(kind, args.seed),
        &Taxonomy::embedded(),
    )
    .map_err(|e| CliError::BadInput(anyhow::anyhow!("building seed {}: {e}", args.seed)))?;
    let truth = world.floor_map(garvey_sim::plugin::MAP_RESOLUTION_M);
    let grid = garvey_sim::map_source::robot_grid(&truth, &defects, args.seed);
    garvey_maps::nav2::save_map(&grid, &args.out).map_err(|e| CliError::BadInput(e.into()))?;
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": true, "map": args.out, "width": grid.width, "height": grid.height, "true_rooms": truth.rooms.rooms.len() })
        );
    } else {
        println!(
            "{}: {} x {} cells of {} m ({:?} seed {}, {} true rooms)",
            args.out.display(),
            grid.width,
            grid.height,
            grid.resolution_m,
            kind,
            args.seed,
            truth.rooms.rooms.len()
        );
    }
    Ok(())
}

fn kind_of(b: EvalBuilding) -> BuildingKind {
    match b {
        EvalBuilding::Apartment => BuildingKind::Apartment,
        EvalBuilding::Office => BuildingKind::Office,
    }
}

fn defects(perfect: bool) -> RobotMapDefects {
    if perfect {
        RobotMapDefects::default()
    } else {
        garvey_sim::map_source::default_defects()
    }
}

/// Scores the buildings and prints the means (or JSON with every building).
pub fn run(args: &EvalArgs, cli: &Cli) -> Result<(), CliError> {
    let kind = kind_of(args.building);
    let defects = defects(args.perfect);
    let seeds: Vec<u64> = (args.first_seed..args.first_seed + args.count.max(1)).collect();
    let summary = score_buildings(
        kind,
        &seeds,
        &defects,
        &SegmentConfig::default(),
        &Taxonomy::embedded(),
    )
    .map_err(|e| CliError::BadInput(anyhow::anyhow!(e)))?;
    if cli.json {
        let v = serde_json::to_value(&summary).map_err(|e| CliError::BadInput(e.into()))?;
        println!("{v}");
        return Ok(());
    }
    println!(
        "{:?}, seeds {}-{} ({} map): area in the right room {:.1} %, doorway recall {:.1} %, rooms split or merged {:.1} %",
        kind,
        seeds[0],
        seeds[seeds.len() - 1],
        if args.perfect { "perfect" } else { "robot" },
        summary.area_correct * 100.0,
        summary.doorway_recall * 100.0,
        summary.split_or_merged * 100.0
    );
    for s in summary.seeds.iter().filter(|s| s.score.area_correct < 0.9) {
        println!(
            "  seed {}: area {:.1} %, doorways {:.1} %, {} true rooms, {} found",
            s.seed,
            s.score.area_correct * 100.0,
            s.score.doorway_recall * 100.0,
            s.score.truth_rooms,
            s.score.found_rooms
        );
    }
    Ok(())
}
