//! `garvey perception eval --targets`: the target-detection benchmark. A thin shell over
//! `garvey_perception::target_eval`.

use crate::Cli;
use crate::exit::CliError;
use garvey_core::taxonomy::Taxonomy;
use garvey_perception::target_detector::{TargetDetector, TargetDetectorConfig};
use garvey_perception::target_eval::{Recall, TargetEvalRule, evaluate_targets};
use std::path::{Path, PathBuf};

/// Options of the target benchmark.
#[derive(clap::Args, Debug, Clone)]
pub struct TargetEvalArgs {
    /// With --targets: the target detector (a sidecar `.toml` must sit beside it).
    #[arg(long, default_value = "assets/models/target_detector.onnx")]
    pub target_model: PathBuf,
    /// With --targets: score threshold of a hit, the verifier's probability (default: the
    /// sidecar's per class).
    #[arg(long)]
    pub target_threshold: Option<f32>,
    /// With --targets: the second stage that checks each peak on a closer crop.
    #[arg(long, default_value = "assets/models/target_verifier.onnx")]
    pub target_verifier: PathBuf,
    /// With --targets: run the first stage alone, at its own sidecar's thresholds.
    #[arg(long)]
    pub no_verifier: bool,
    /// With --targets: the headline counts targets with at least this many visible pixels.
    #[arg(long, default_value_t = 16)]
    pub min_pixels: u32,
    /// With --targets: ...and at most this far from the camera, metres.
    #[arg(long, default_value_t = 2.5)]
    pub max_distance_m: f32,
}

fn pct(r: &Recall) -> String {
    match r.recall {
        Some(v) => format!("{:5.1}% of {:>4}", 100.0 * v, r.targets),
        None => "    - of    0".into(),
    }
}

/// Runs the benchmark and prints (or writes as JSON) its figures.
pub fn run(
    data: &Path,
    split: &str,
    limit: Option<usize>,
    args: &TargetEvalArgs,
    cli: &Cli,
) -> Result<(), CliError> {
    if !["train", "val", "test", "all"].contains(&split) {
        return Err(anyhow::anyhow!("--split `{split}`: expected train, val, test or all").into());
    }
    let taxonomy = Taxonomy::embedded();
    let config = TargetDetectorConfig {
        model: args.target_model.clone(),
        score_threshold: args.target_threshold,
        verifier: (!args.no_verifier).then(|| args.target_verifier.clone()),
        ..Default::default()
    };
    let mut detector = TargetDetector::load(&config, &taxonomy).map_err(anyhow::Error::from)?;
    let rule = TargetEvalRule {
        min_pixels: args.min_pixels,
        max_distance_m: args.max_distance_m,
        ..Default::default()
    };
    let frames = garvey_perception::target_eval::read_looks(data, split)
        .map_err(anyhow::Error::from)?
        .len();
    let bar = super::progress::bar(
        limit.map_or(frames, |l| l.min(frames)) as u64,
        "{spinner} targets [{bar:40}] {pos}/{len} frames eta {eta}",
        cli.json,
    );
    let report = evaluate_targets(&mut detector, &taxonomy, data, split, limit, rule, &|| {
        bar.inc(1)
    })
    .map_err(anyhow::Error::from)?;
    bar.finish_and_clear();
    if cli.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
        );
        return Ok(());
    }
    let thresholds: Vec<String> = report
        .score_thresholds
        .iter()
        .map(|(c, t)| format!("{c} {t:.2}"))
        .collect();
    println!(
        "{} surface looks of {} ({}), thresholds {}",
        report.frames,
        data.display(),
        report.split,
        thresholds.join(", ")
    );
    println!(
        "recall, targets at or below the camera, >= {} px, <= {} m: {}",
        rule.min_pixels,
        rule.max_distance_m,
        pct(&report.recall)
    );
    println!("  class    recall           false per 100 looks");
    for (class, r) in &report.recall_by_class {
        let fp = report
            .false_per_100_looks_by_class
            .get(class)
            .copied()
            .unwrap_or(0.0);
        println!("  {class:<8} {}   {fp:5.2}", pct(r));
    }
    println!("by visible pixels (all targets):");
    for b in &report.recall_by_pixels {
        println!("  {:<8} {}", b.bin, pct(&b.recall));
    }
    println!(
        "by distance, m (>= {} px, at or below the camera):",
        rule.min_pixels
    );
    for b in &report.recall_by_distance {
        println!("  {:<8} {}", b.bin, pct(&b.recall));
    }
    println!(
        "{} detections, {} false: {:.2} false targets per 100 surface looks, precision {}; {:.1} ms per frame",
        report.detections,
        report.false_positives,
        report.false_per_100_looks,
        report
            .precision
            .map_or("-".into(), |p| format!("{:.1}%", 100.0 * p)),
        report.mean_ms
    );
    Ok(())
}
