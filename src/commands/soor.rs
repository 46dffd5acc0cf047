//! `garvey soor`: evaluate scene classifiers on labelled scenes, or classify one
//! `label_dimension` file. A thin shell over `garvey_soor`.

use crate::Cli;
use crate::exit::CliError;
use anyhow::Context;
use garvey_core::taxonomy::Taxonomy;
use garvey_dataset::{ClassAliases, ClassMapper, SkipReport, Split};
use garvey_soor::classifier::SceneClassifier;
use garvey_soor::eval::{BoxNoise, evaluate, write_confusion_png};
use garvey_soor::plugin::resolve_model_path;
use garvey_soor::scene::{DatasetQuery, read_dataset, read_label_file_lenient};
use std::path::{Path, PathBuf};

/// Arguments of `garvey soor`.
#[derive(clap::Args, Debug)]
pub struct SoorArgs {
    #[command(subcommand)]
    command: SoorCommand,
}

#[derive(clap::Subcommand, Debug)]
enum SoorCommand {
    /// Top-1/2/3 accuracy overall, per class and on the layout-ambiguous groups, and a
    /// confusion-matrix PNG.
    #[command(after_help = "Examples:\n  \
        garvey soor eval --data data/soor-sim-25200\n  \
        garvey soor eval --data data/soor-sim-25200 --model assets/models/soor_cooccurrence.onnx --json\n  \
        garvey soor eval --data data/soor-sim-25200 --boxes noisy:miss=0.3,jitter=0.1\n\n\
        Groups: meeting = conference_room, classroom, dining_area, discussion_area, lecture_theatre;\n\
        desk_work = office, home_office, computer_room, study_space, library.")]
    Eval(EvalArgs),
    /// Classify one label_dimension file: the full distribution over scene classes.
    Classify(ClassifyArgs),
}

/// Dataset layouts `garvey soor eval` reads.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum DataFormat {
    /// The real SUN RGB-D as the Frustum PointNets toolbox exports it.
    Sunrgbd,
    /// garvey's simulator export (the same layout, plus meta/ with buildings).
    Sim,
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    /// A SUN RGB-D-layout folder (label_dimension/ or label/, calib/, scene/, split lists).
    #[arg(long)]
    data: PathBuf,
    /// Layout of --data (both are read by the same reader; `sim` also checks buildings).
    #[arg(long, value_enum, default_value = "sim")]
    format: DataFormat,
    /// Which split to evaluate (`all` = every frame).
    #[arg(long, default_value = "test")]
    split: String,
    /// The model (`.onnx` with its `.toml` sidecar).
    #[arg(long, default_value = "assets/models/soor_gru_pairs.onnx")]
    model: PathBuf,
    /// Ground-truth boxes, or disturbed ones: `noisy:miss=0.3,jitter=0.1`.
    #[arg(long, default_value = "gt")]
    boxes: String,
    /// Seed of the box noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Evaluate at most this many frames (0 = all).
    #[arg(long, default_value_t = 0)]
    limit: usize,
    /// Kept for old scripts: objects of class names the taxonomy lacks (after the class
    /// aliases) are always skipped and counted now.
    #[arg(long, hide = true)]
    #[allow(dead_code)] // accepted so that old command lines still parse
    skip_unknown: bool,
    /// A class alias table replacing the embedded assets/class_aliases.toml (raw SUN
    /// RGB-D names -> taxonomy classes).
    #[arg(long, value_name = "FILE")]
    class_aliases: Option<PathBuf>,
    /// Where to write the confusion matrix (rows true, columns predicted, taxonomy order).
    #[arg(long, default_value = "soor_confusion.png")]
    confusion_png: PathBuf,
}

#[derive(clap::Args, Debug)]
struct ClassifyArgs {
    /// One label_dimension file (13- or 17-token lines), upright depth coordinates.
    file: PathBuf,
    /// The model.
    #[arg(long, default_value = "assets/models/soor_gru_pairs.onnx")]
    model: PathBuf,
    /// Kept for old scripts: objects of unknown classes and malformed lines are always
    /// skipped and counted now.
    #[arg(long, hide = true)]
    #[allow(dead_code)] // accepted so that old command lines still parse
    skip_unknown: bool,
    /// A class alias table replacing the embedded assets/class_aliases.toml.
    #[arg(long, value_name = "FILE")]
    class_aliases: Option<PathBuf>,
}

/// The alias table: the user's file, else the embedded one.
fn class_aliases(path: Option<&Path>) -> anyhow::Result<ClassAliases> {
    match path {
        Some(p) => Ok(ClassAliases::load(p)?),
        None => Ok(ClassAliases::embedded()),
    }
}

/// Says once, at the end, what the lenient reads left out.
fn warn_skips(skips: &SkipReport) {
    for line in skips.summary_lines() {
        tracing::warn!("{line}");
    }
}

/// Runs `garvey soor ...`.
pub fn run(args: &SoorArgs, cli: &Cli) -> Result<(), CliError> {
    let taxonomy = Taxonomy::embedded();
    match &args.command {
        SoorCommand::Eval(a) => eval(a, cli, &taxonomy),
        SoorCommand::Classify(a) => classify(a, cli, &taxonomy),
    }
}

fn eval(a: &EvalArgs, cli: &Cli, taxonomy: &Taxonomy) -> Result<(), CliError> {
    let noise = BoxNoise::parse(&a.boxes).map_err(|e| anyhow::anyhow!("--boxes {e}"))?;
    let split = match a.split.as_str() {
        "all" => None,
        "train" => Some(Split::Train),
        "val" => Some(Split::Val),
        "test" => Some(Split::Test),
        other => {
            return Err(
                anyhow::anyhow!("--split `{other}`: expected train, val, test or all").into(),
            );
        }
    };
    let mut classifier = SceneClassifier::load(&resolve_model_path(&a.model), taxonomy)
        .context("loading the model")?;
    let aliases = class_aliases(a.class_aliases.as_deref())?;
    let mapper = ClassMapper::new(taxonomy).with_aliases(&aliases);
    let (scenes, skips) = read_dataset(
        &a.data,
        DatasetQuery {
            split,
            limit: a.limit,
        },
        &mapper,
        taxonomy,
    )
    .with_context(|| format!("reading {}", a.data.display()))?;
    if a.format == DataFormat::Sim && scenes.iter().any(|s| s.building.is_none()) {
        tracing::warn!(
            "--format sim: some frames have no meta/ building; is this a simulator export?"
        );
    }
    warn_skips(&skips);
    let report =
        evaluate(&mut classifier, &scenes, taxonomy, noise, a.seed).context("evaluating")?;
    write_confusion_png(&report.confusion, &a.confusion_png)
        .context("writing the confusion matrix")?;
    if cli.json {
        let mut v = serde_json::to_value(&report).map_err(anyhow::Error::from)?;
        v["confusion_png"] = serde_json::json!(a.confusion_png);
        v["skipped"] = serde_json::to_value(&skips).map_err(anyhow::Error::from)?;
        println!("{v}");
        return Ok(());
    }
    println!("model  {}", report.model);
    println!(
        "data   {} ({} scenes, {} without objects), boxes {}",
        a.data.display(),
        report.n,
        report.empty,
        a.boxes
    );
    println!(
        "top-1 {:.1}%  top-2 {:.1}%  top-3 {:.1}%",
        100.0 * report.top1,
        100.0 * report.top2,
        100.0 * report.top3
    );
    for (g, s) in &report.groups {
        println!(
            "group {g:<10} n {:<5} top-1 {:.1}%  top-3 {:.1}%  ({})",
            s.n,
            100.0 * s.top1,
            100.0 * s.top3,
            s.classes.join(", ")
        );
    }
    println!("per class (top-1):");
    for (c, s) in &report.per_class {
        println!("  {c:<18} n {:<5} {:.1}%", s.n, 100.0 * s.top1);
    }
    println!("confusion matrix: {}", a.confusion_png.display());
    Ok(())
}

fn classify(a: &ClassifyArgs, cli: &Cli, taxonomy: &Taxonomy) -> Result<(), CliError> {
    let mut classifier = SceneClassifier::load(&resolve_model_path(&a.model), taxonomy)
        .context("loading the model")?;
    let aliases = class_aliases(a.class_aliases.as_deref())?;
    let mapper = ClassMapper::new(taxonomy).with_aliases(&aliases);
    let mut skips = SkipReport::default();
    let read =
        read_label_file_lenient(&a.file, &mapper, &mut skips).map_err(anyhow::Error::from)?;
    warn_skips(&skips);
    let objects = if classifier.wants_image_boxes() {
        return Err(anyhow::anyhow!(
            "{} reads image boxes; `classify` needs the image size: use `soor eval` on a dataset folder",
            a.model.display()
        )
        .into());
    } else {
        read.objects
    };
    let probs = classifier.classify(&objects).context("classifying")?;
    let Some(probs) = probs else {
        return Err(
            anyhow::anyhow!("{}: no objects, nothing to classify", a.file.display()).into(),
        );
    };
    let mut ranked: Vec<(usize, f32)> = probs.iter().copied().enumerate().collect();
    ranked.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    if cli.json {
        let dist: serde_json::Map<String, serde_json::Value> = taxonomy
            .scenes()
            .iter()
            .zip(&probs)
            .map(|(n, p)| (n.clone(), serde_json::json!(p)))
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "file": a.file, "model": classifier.model_path(), "objects": objects.len(),
                "skipped": read.skipped, "malformed_lines": skips.malformed_labels.count,
                "top": taxonomy.scenes()[ranked[0].0], "probabilities": dist
            })
        );
        return Ok(());
    }
    println!("{} ({} objects)", a.file.display(), objects.len());
    for (i, p) in ranked {
        println!("  {:<18} {:.4}", taxonomy.scenes()[i], p);
    }
    Ok(())
}
