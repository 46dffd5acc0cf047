//! `garvey sim export`: writes simulated frames in the SUN RGB-D layout. A thin shell over
//! `garvey_sim::export`: argument parsing, the thread pool, the progress bar and the
//! summary.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::taxonomy::Taxonomy;
use garvey_dataset::ImageEncoding;
use garvey_sim::export::{ExportSpec, ExportUnits, export_sunrgbd};
use std::path::PathBuf;

/// Dataset formats `garvey sim export` writes.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// The SUN RGB-D layout of the Frustum PointNets toolbox (see shared/DATA.md).
    Sunrgbd,
}

/// What the frames are taken in.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuildingArg {
    /// Apartments (4-8 rooms).
    Apartment,
    /// Office floors (6-12 rooms).
    Office,
    /// Apartments and offices alternating: every scene class buildings have.
    Mixed,
    /// Single furnished rooms, one scene class after another: balanced and cheap.
    Rooms,
}

/// How images are stored.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageArg {
    /// image/ID.jpg, quality 95 (as SUN RGB-D ships; lossy).
    Jpg,
    /// image/ID.png (lossless, about 10x larger).
    Png,
}

/// Arguments of `garvey sim export`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    garvey sim export --frames 2000 --seed 0 --out data/sim2000\n  \
    garvey sim export --per-class 1200 --labels-only --out data/soor   # 25,200 balanced scenes\n\n\
    Splits go by building (never sharing one); dataset.toml and README.txt in --out describe the run.")]
pub struct ExportArgs {
    /// Output format.
    #[arg(long, value_enum, default_value = "sunrgbd")]
    pub format: ExportFormat,
    /// Number of frames to write.
    #[arg(long, required_unless_present = "per_class")]
    pub frames: Option<usize>,
    /// Balanced scene-classifier data: this many frames per scene class, from single
    /// rooms (implies --building rooms).
    #[arg(long, conflicts_with_all = ["frames", "building"])]
    pub per_class: Option<usize>,
    /// Seed of the first building; building i has seed SEED + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (created; an existing dataset there is refused unless --overwrite).
    #[arg(long)]
    pub out: PathBuf,
    /// Valid depth points kept per frame, chosen at random (0 keeps all).
    #[arg(long, default_value_t = 20_000)]
    pub depth_points: usize,
    /// Write only calib, labels, scene and meta files (no images, no depth): small and fast.
    #[arg(long)]
    pub labels_only: bool,
    /// Image width, pixels.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// What the frames are taken in.
    #[arg(long, value_enum, default_value = "mixed")]
    pub building: BuildingArg,
    /// Camera viewpoints sampled per room.
    #[arg(long, default_value_t = 2)]
    pub views_per_room: usize,
    /// How images are stored.
    #[arg(long, value_enum, default_value = "jpg")]
    pub image_format: ImageArg,
    /// Worker threads (default: all cores). The output is the same for any number.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Replace an existing dataset in --out (only its layout folders and split files).
    #[arg(long)]
    pub overwrite: bool,
}

/// Runs the export and prints its summary.
pub fn run(args: &ExportArgs, cli: &Cli) -> Result<(), CliError> {
    let ExportFormat::Sunrgbd = args.format;
    let taxonomy = Taxonomy::embedded();
    let (frames, units) = match args.per_class {
        Some(n) => (n * taxonomy.num_scenes(), ExportUnits::Rooms),
        None => (
            args.frames.unwrap_or(0),
            match args.building {
                BuildingArg::Apartment => ExportUnits::Apartment,
                BuildingArg::Office => ExportUnits::Office,
                BuildingArg::Mixed => ExportUnits::Mixed,
                BuildingArg::Rooms => ExportUnits::Rooms,
            },
        ),
    };
    let spec = ExportSpec {
        frames,
        seed: args.seed,
        units,
        width: args.width,
        height: args.height,
        depth_points: args.depth_points,
        labels_only: args.labels_only,
        views_per_room: args.views_per_room,
        image: match args.image_format {
            ImageArg::Jpg => ImageEncoding::Jpeg { quality: 95 },
            ImageArg::Png => ImageEncoding::Png,
        },
        overwrite: args.overwrite,
        ..ExportSpec::default()
    };
    let bar = super::progress::bar(
        frames as u64,
        "{spinner} export [{bar:40}] {pos}/{len} frames {per_sec} eta {eta}",
        cli.json,
    );
    let pool = super::progress::worker_pool(args.jobs)?;
    let summary = pool
        .install(|| export_sunrgbd(&spec, &taxonomy, &args.out, &|| bar.inc(1)))
        .with_context(|| format!("exporting to {}", args.out.display()))?;
    bar.finish_and_clear();
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": true, "out": args.out, "frames_per_s": summary.frames_per_s(), "summary": summary })
        );
    } else {
        println!(
            "{}: {} frames from {} {} units in {:.1} s ({:.1} frames/s); train {} / val {} / test {}; {} labels",
            args.out.display(),
            summary.frames,
            summary.units_generated,
            summary.units.name(),
            summary.seconds,
            summary.frames_per_s(),
            summary.split_frames["train"],
            summary.split_frames["val"],
            summary.split_frames["test"],
            summary.labels,
        );
    }
    Ok(())
}
