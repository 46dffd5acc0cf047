//! `garvey perception eval|run`: the ONNX perception pipeline on a SUN RGB-D-layout
//! dataset. A thin shell over `garvey_perception::evaluation` and `::draw`.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::taxonomy::Taxonomy;
use garvey_dataset::{ClassAliases, ClassMapper, DatasetReader, SkipReport, Split};
use garvey_perception::detector::{Detector, FrameInput};
use garvey_perception::evaluation::{EvalOptions, ProposalSource};
use garvey_perception::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use std::path::PathBuf;

/// Arguments of `garvey perception`.
#[derive(clap::Args, Debug)]
pub struct PerceptionArgs {
    #[command(subcommand)]
    pub command: PerceptionCommand,
}

/// Models to load (defaults: the committed ones).
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// The 2D detector (a sidecar `.toml` must sit beside it): garvey's own, or a
    /// COCO-trained torchvision Faster R-CNN exported with
    /// training/coco/export_torchvision.py, whose sidecar maps COCO classes to the taxonomy.
    #[arg(long, default_value = "assets/models/detector2d.onnx")]
    pub detector: PathBuf,
    /// The Frustum PointNet.
    #[arg(long, default_value = "assets/models/frustum_pointnet.onnx")]
    pub box_model: PathBuf,
    /// Proposal score threshold (default: the detector sidecar's).
    #[arg(long)]
    pub score_threshold: Option<f32>,
}

impl ModelArgs {
    fn load(&self, taxonomy: &Taxonomy) -> anyhow::Result<OnnxPipeline> {
        let config = OnnxPipelineConfig {
            detector_model: self.detector.clone(),
            box_model: self.box_model.clone(),
            score_threshold: self.score_threshold,
            ..Default::default()
        };
        Ok(OnnxPipeline::load(&config, taxonomy)?)
    }
}

/// The perception subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum PerceptionCommand {
    /// 2D AP@0.5 and recall, 3D AP@0.25 and mAP (10 Frustum PointNets classes), mean 3D
    /// IoU and per-stage latency on a dataset split; with --targets, the target detector's
    /// recall and false targets per 100 surface looks on a `garvey sim export-targets`
    /// directory.
    #[command(
        after_help = "Examples:\n  garvey perception eval --data data/sim_perception --json\n  \
        garvey sim export-targets --first-seed 1 --buildings 40 --out data/targets_eval\n  \
        garvey perception eval --targets --data data/targets_eval --split all --json"
    )]
    Eval {
        /// A SUN RGB-D-layout dataset (e.g. from `garvey sim export`), or with --targets a
        /// `garvey sim export-targets` directory.
        #[arg(long)]
        data: PathBuf,
        /// Which split (train, val, test; with --targets also `all`).
        #[arg(long, default_value = "test")]
        split: String,
        /// Benchmark the search-target detector instead of the furniture pipeline.
        #[arg(long)]
        targets: bool,
        #[command(flatten)]
        target_args: super::perception_targets::TargetEvalArgs,
        /// Evaluate at most this many frames.
        #[arg(long)]
        limit: Option<usize>,
        /// Where the 3D stage's 2D boxes come from: `detector` (the deployed pipeline) or
        /// `ground-truth` (the labelled boxes: the box network alone).
        #[arg(long, default_value = "detector", value_parser = ["detector", "ground-truth"])]
        proposals: String,
        /// Also write the 3D detections as a labels-only dataset here (calib, scene, meta
        /// copied), e.g. for `garvey soor eval --data DIR` on detected boxes.
        #[arg(long, value_name = "DIR")]
        write_labels: Option<PathBuf>,
        /// With --write-labels: only detections scoring at least this become labels (0.3
        /// gave the best scene classification with the committed models).
        #[arg(long, default_value_t = 0.3)]
        labels_min_score: f32,
        /// A class alias table replacing the embedded assets/class_aliases.toml (raw SUN
        /// RGB-D names -> taxonomy classes).
        #[arg(long, value_name = "FILE")]
        class_aliases: Option<PathBuf>,
        #[command(flatten)]
        models: ModelArgs,
    },
    /// Draw one frame's 2D proposals and projected 3D boxes.
    #[command(
        after_help = "Example:\n  garvey perception run --data data/sim_perception --frame 12 --out boxes.png"
    )]
    Run {
        /// A SUN RGB-D-layout dataset.
        #[arg(long)]
        data: PathBuf,
        /// Frame id.
        #[arg(long)]
        frame: u32,
        /// PNG to write.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        models: ModelArgs,
    },
}

/// Says once what the lenient dataset reads left out.
fn warn_skips(skips: &SkipReport) {
    for line in skips.summary_lines() {
        tracing::warn!("{line}");
    }
}

fn parse_split(s: &str) -> anyhow::Result<Split> {
    Split::ALL
        .into_iter()
        .find(|x| x.name() == s)
        .with_context(|| format!("--split `{s}`: expected train, val or test"))
}

/// Runs a perception subcommand.
pub fn run(args: &PerceptionArgs, cli: &Cli) -> Result<(), CliError> {
    let taxonomy = Taxonomy::embedded();
    match &args.command {
        PerceptionCommand::Eval {
            data,
            split,
            targets: true,
            target_args,
            limit,
            ..
        } => super::perception_targets::run(data, split, *limit, target_args, cli),
        PerceptionCommand::Eval {
            data,
            split,
            limit,
            proposals,
            write_labels,
            labels_min_score,
            class_aliases,
            models,
            ..
        } => {
            let split = parse_split(split)?;
            let source = if proposals == "ground-truth" {
                ProposalSource::GroundTruth
            } else {
                ProposalSource::Detector
            };
            let class_aliases = match class_aliases {
                Some(path) => ClassAliases::load(path).map_err(anyhow::Error::from)?,
                None => ClassAliases::embedded(),
            };
            let mut pipeline = models.load(&taxonomy)?;
            let options = EvalOptions {
                split,
                limit: *limit,
                source,
                write_labels: write_labels.clone(),
                labels_min_score: *labels_min_score,
                class_aliases,
            };
            let report = garvey_perception::evaluation::evaluate_pipeline(
                &mut pipeline,
                data,
                &taxonomy,
                &options,
            )
            .map_err(anyhow::Error::from)?;
            warn_skips(&report.skipped);
            if cli.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
                );
            } else {
                println!(
                    "{} frames of {} ({}), 2D boxes from the {}",
                    report.frames,
                    report.data,
                    report.split,
                    report.proposals.replace('_', " ")
                );
                println!(
                    "{:<16} {:>7} {:>8} {:>7} {:>6}",
                    "class", "AP2D", "recall", "AP3D", "n"
                );
                for (name, n) in &report.positives {
                    println!(
                        "{:<16} {:>7.3} {:>8.3} {:>7.3} {:>6}",
                        name,
                        report.ap2d.get(name).copied().unwrap_or(0.0),
                        report.recall2d.get(name).copied().unwrap_or(0.0),
                        report.ap3d.get(name).copied().unwrap_or(0.0),
                        n
                    );
                }
                println!(
                    "3D mAP@0.25 (Frustum PointNets classes): {:.1}",
                    100.0 * report.map3d
                );
                println!("mean 3D IoU: {:.3}", report.miou3d);
                let lat: Vec<String> = report
                    .latency_ms
                    .iter()
                    .map(|(k, v)| format!("{k} {v:.1}"))
                    .collect();
                let kinds: Vec<String> = report
                    .recall2d_by_kind
                    .iter()
                    .map(|(k, v)| format!("{k} {:.1}%", 100.0 * v))
                    .collect();
                println!("2D recall by kind: {}", kinds.join(", "));
                for (kind, levels) in &report.recall2d_by_difficulty {
                    let text: Vec<String> = ["easy", "moderate", "hard", "all"]
                        .iter()
                        .filter_map(|l| levels.get(*l).map(|r| (l, r)))
                        .map(|(l, r)| format!("{l} {:.1}% of {}", 100.0 * r.recall, r.positives))
                        .collect();
                    println!("  {kind} by difficulty: {}", text.join(", "));
                }
                println!("latency ms/frame: {}", lat.join(", "));
                println!(
                    "{:.1} proposals per frame; rate {:.1} Hz; Rust overhead {:.1}% of the ONNX Runtime session time",
                    report.proposals_per_frame,
                    report.rate_hz,
                    100.0 * report.rust_overhead_ratio
                );
                println!("warnings: {:?}", report.warnings);
            }
            Ok(())
        }
        PerceptionCommand::Run {
            data,
            frame,
            out,
            models,
        } => {
            let mut pipeline = models.load(&taxonomy)?;
            let reader = DatasetReader::open(data).map_err(anyhow::Error::from)?;
            let mapper = ClassMapper::new(&taxonomy).with_aliases(&ClassAliases::embedded());
            let mut skips = SkipReport::default();
            let lf = garvey_perception::dataset_frames::read_labelled_frame(
                &reader, *frame, &mapper, &mut skips,
            )
            .map_err(anyhow::Error::from)?;
            warn_skips(&skips);
            let dets = pipeline
                .detect(&FrameInput {
                    frame: &lf.frame,
                    truth: None,
                })
                .map_err(anyhow::Error::from)?;
            let img = garvey_perception::draw::draw_detections(&lf.frame, &dets);
            let k = lf.frame.intrinsics;
            garvey_dataset::RgbImage::from_raw(k.width, k.height, img)
                .context("image buffer")?
                .save(out)
                .with_context(|| format!("writing {}", out.display()))?;
            if cli.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&dets).map_err(anyhow::Error::from)?
                );
            } else {
                for d in &dets.detections {
                    let b = d.box_upright_depth;
                    println!(
                        "{:<14} score {:.2} centre ({:.2}, {:.2}, {:.2}) size ({:.2}, {:.2}, {:.2}) yaw {:.2}",
                        taxonomy.object_name(d.class),
                        d.score,
                        b.center.x,
                        b.center.y,
                        b.center.z,
                        b.size().x,
                        b.size().y,
                        b.size().z,
                        b.yaw
                    );
                }
                println!(
                    "{} proposals, {} boxes, warnings {:?}; wrote {}",
                    dets.proposals.len(),
                    dets.detections.len(),
                    dets.warnings,
                    out.display()
                );
            }
            Ok(())
        }
    }
}
