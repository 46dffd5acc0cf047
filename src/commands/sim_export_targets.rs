//! `garvey sim export-targets`: close looks at support surfaces for the target detector
//! (`training/targets/`). A thin shell over `garvey_sim::export_targets`.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::export_targets::{TargetExportSpec, export_targets};
use std::path::PathBuf;

/// Arguments of `garvey sim export-targets`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    garvey sim export-targets --first-seed 300000 --buildings 200 --out /work/data/targets/sim   # training data\n  \
    garvey sim export-targets --first-seed 1 --buildings 40 --out /work/data/targets/eval        # evaluation seeds\n\n\
    Writes frames/NNNNNN.png, labels.jsonl (targets, distractors and surfaces in view, as boxes of their \
    visible pixels) and dataset.json. Apartments and office floors alternate; splits go by building.")]
pub struct ExportTargetsArgs {
    /// Seed of the first building; building i has seed SEED + i. Seeds 1-100 are the
    /// evaluation suites': train on others (the default).
    #[arg(long, default_value_t = 300_000)]
    pub first_seed: u64,
    /// Buildings to generate.
    #[arg(long, default_value_t = 100)]
    pub buildings: u64,
    /// Looks at each of a building's six targets.
    #[arg(long, default_value_t = 4)]
    pub looks_per_target: usize,
    /// Looks per building at surfaces with no target (negatives).
    #[arg(long, default_value_t = 6)]
    pub negative_looks: usize,
    /// Image width, pixels (the camera's native size: the detector does not downscale).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Nearest camera-to-spot distance, metres.
    #[arg(long, default_value_t = 0.6)]
    pub min_distance_m: f32,
    /// Farthest camera-to-spot distance, metres.
    #[arg(long, default_value_t = 3.0)]
    pub max_distance_m: f32,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (default: all cores). The output is the same for any number.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Leave out the look-alikes (coins, pens, dark cases, small boxes) scattered on
    /// surfaces: for the benchmark's figures without distractors.
    #[arg(long)]
    pub no_lookalikes: bool,
    /// Replace an existing export in --out.
    #[arg(long)]
    pub overwrite: bool,
}

/// Runs the export and prints its summary.
pub fn run(args: &ExportTargetsArgs, cli: &Cli) -> Result<(), CliError> {
    let taxonomy = Taxonomy::embedded();
    let spec = TargetExportSpec {
        first_seed: args.first_seed,
        units: args.buildings,
        looks_per_target: args.looks_per_target,
        negative_looks: args.negative_looks,
        width: args.width,
        height: args.height,
        distance_m: (args.min_distance_m, args.max_distance_m),
        lookalikes: !args.no_lookalikes,
        overwrite: args.overwrite,
        ..TargetExportSpec::default()
    };
    let bar = super::progress::bar(
        args.buildings,
        "{spinner} export-targets [{bar:40}] {pos}/{len} buildings {per_sec} eta {eta}",
        cli.json,
    );
    let pool = super::progress::worker_pool(args.jobs)?;
    let summary = pool
        .install(|| export_targets(&spec, &taxonomy, &args.out, &|| bar.inc(1)))
        .with_context(|| format!("exporting to {}", args.out.display()))?;
    bar.finish_and_clear();
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": true, "out": args.out, "summary": summary })
        );
    } else {
        println!(
            "{}: {} frames, {} target boxes, from {} buildings in {:.1} s; {:?}",
            args.out.display(),
            summary.frames,
            summary.targets,
            args.buildings as usize - summary.skipped_seeds.len(),
            summary.seconds,
            summary.frames_per_split,
        );
    }
    Ok(())
}
