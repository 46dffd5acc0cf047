//! `garvey batch --suite FILE`: runs a suite of seeded episodes in parallel and prints
//! success rate, SPL, mean path length, mean time to find and collisions, optionally
//! against a baseline planner (`--compare exhaustive`).

use crate::exit::CliError;
use crate::{Cli, registry};
use garvey_eval::suite::{BatchSummary, PluginChoices, Suite, run_suite};
use garvey_sim::map_source::MapSource;
use std::path::PathBuf;

/// Arguments of `garvey batch`.
#[derive(clap::Args, Debug)]
pub struct BatchArgs {
    /// The suite file (`[suite]` with building, target, budget_s and seeds or seed_range;
    /// optionally planner, perception, viewpoint, scene, world, and a `[suite.camera]`
    /// table with a mission's `[robot.camera]` fields).
    #[arg(long)]
    pub suite: PathBuf,
    /// Planner: indirect, exhaustive or random (default: the suite's, else indirect).
    #[arg(long)]
    pub planner: Option<String>,
    /// Perception: oracle or onnx (default: the suite's, else oracle).
    #[arg(long)]
    pub perception: Option<String>,
    /// Viewpoint selection: nbv or fixed (default: the suite's, else nbv).
    #[arg(long)]
    pub viewpoint: Option<String>,
    /// Scene recognition: soor or oracle (default: soor when built in, else oracle).
    #[arg(long)]
    pub scene: Option<String>,
    /// The floor map the robot is handed: robot (a robot's map, rooms segmented by
    /// garvey) or truth (the generator's plan; summaries say "simulator truth"). Default:
    /// the suite's, else truth.
    #[arg(long, value_enum)]
    pub map: Option<MapChoice>,
    /// Parallel episodes (default: the number of CPUs).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Also run this planner on the same seeds and print ratios against it.
    #[arg(long, value_name = "PLANNER")]
    pub compare: Option<String>,
    /// Only the first N seeds of the suite.
    #[arg(long)]
    pub limit: Option<usize>,
}

/// `--map`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapChoice {
    /// The map a robot would have; garvey segments its own rooms.
    Robot,
    /// The generator's plan (an ablation).
    Truth,
}

impl MapChoice {
    fn source(self) -> MapSource {
        match self {
            MapChoice::Robot => MapSource::Robot,
            MapChoice::Truth => MapSource::Truth,
        }
    }
}

fn run_one(
    suite: &Suite,
    choices: &PluginChoices,
    jobs: usize,
    quiet: bool,
) -> Result<BatchSummary, CliError> {
    let registry = registry::plugins();
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(suite.seeds.len() as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>10} [{bar:30}] {pos}/{len} episodes, {elapsed} elapsed, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(
        choices
            .planner
            .clone()
            .unwrap_or_else(|| suite.section.planner.clone()),
    );
    let found = std::sync::atomic::AtomicUsize::new(0);
    let progress = |n: usize, r: &garvey_eval::episode::EpisodeResult| {
        if r.success {
            found.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        if !r.valid {
            bar.println(format!("seed {} not run: {}", r.seed, r.outcome));
        }
        if let Some(e) = &r.error {
            bar.println(format!("seed {} failed: {e}", r.seed));
        }
        bar.set_position(n as u64);
        bar.set_message(format!(
            "{} found",
            found.load(std::sync::atomic::Ordering::SeqCst)
        ));
    };
    let summary = run_suite(suite, choices, &registry, jobs, &progress)
        .map_err(|e| CliError::BadInput(anyhow::anyhow!("{}: {e}", suite.name)))?;
    bar.finish_and_clear();
    Ok(summary)
}

fn print_summary(s: &BatchSummary) {
    println!(
        "{} — planner {}, viewpoint {}, perception {}, map: {}, target: {}: {} valid episodes in {:.1} s",
        s.suite,
        s.planner,
        s.viewpoint,
        s.perception,
        s.map.describe(),
        s.target,
        s.episodes,
        s.wall_s
    );
    println!("  success rate   {:>8.1} %", 100.0 * s.success_rate);
    println!("  SPL            {:>8.3}", s.spl);
    println!("  mean path      {:>8.1} m", s.mean_path_m);
    println!(
        "  mean time      {:>8.1} s (to find, successful episodes)",
        s.mean_time_s
    );
    println!("  collisions     {:>8}", s.collisions);
    if !s.invalid.is_empty() {
        let seeds: Vec<String> = s.invalid.iter().map(|(seed, _)| seed.to_string()).collect();
        println!(
            "  not run        {:>8} episodes whose target no drivable pose is within reach of (seeds {})",
            s.invalid.len(),
            seeds.join(", ")
        );
    }
    for (seed, e) in &s.failed {
        println!("  seed {seed} failed: {e}");
    }
}

fn ratio(a: f64, b: f64) -> f64 {
    if b.abs() > 1e-12 { a / b } else { f64::NAN }
}

/// Runs the batch; exit 1 when any episode crashed.
pub fn run(args: &BatchArgs, cli: &Cli) -> Result<(), CliError> {
    let mut suite = Suite::load(&args.suite)?;
    if let Some(n) = args.limit {
        suite.seeds.truncate(n.max(1));
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let choices = PluginChoices {
        planner: args.planner.clone(),
        perception: args.perception.clone(),
        viewpoint: args.viewpoint.clone(),
        scene: args.scene.clone(),
        map: args.map.map(MapChoice::source),
    };
    let main = run_one(&suite, &choices, jobs, cli.json)?;
    let baseline = match &args.compare {
        Some(p) => Some(run_one(
            &suite,
            &PluginChoices {
                planner: Some(p.clone()),
                ..choices.clone()
            },
            jobs,
            cli.json,
        )?),
        None => None,
    };
    if cli.json {
        let mut v = serde_json::json!({
            "suite": main.suite,
            "planner": main.planner,
            "viewpoint": main.viewpoint,
            "perception": main.perception,
            "map": main.map.describe(),
            "target": main.target,
            "episodes": main.episodes,
            "success_rate": main.success_rate,
            "spl": main.spl,
            "mean_path_m": main.mean_path_m,
            "mean_time_s": main.mean_time_s,
            "collisions": main.collisions,
            "invalid": main.invalid,
            "wall_s": main.wall_s,
            "failed": main.failed,
            "results": main.results,
        });
        if let Some(b) = &baseline {
            v["compare"] = serde_json::json!({
                "planner": b.planner,
                "success_rate": b.success_rate,
                "spl": b.spl,
                "mean_path_m": b.mean_path_m,
                "mean_time_s": b.mean_time_s,
                "collisions": b.collisions,
                "wall_s": b.wall_s,
                "failed": b.failed,
                "ratios": {
                    "success_rate": ratio(main.success_rate, b.success_rate),
                    "spl": ratio(main.spl, b.spl),
                    "mean_path_m": ratio(main.mean_path_m, b.mean_path_m),
                    "mean_time_s": ratio(main.mean_time_s, b.mean_time_s),
                },
                "results": b.results,
            });
        }
        println!("{v}");
    } else {
        print_summary(&main);
        if let Some(b) = &baseline {
            print_summary(b);
            println!("{} / {}:", main.planner, b.planner);
            println!(
                "  success rate   {:>8.2}x",
                ratio(main.success_rate, b.success_rate)
            );
            println!("  SPL            {:>8.2}x", ratio(main.spl, b.spl));
            println!(
                "  mean path      {:>8.2}x",
                ratio(main.mean_path_m, b.mean_path_m)
            );
            println!(
                "  mean time      {:>8.2}x",
                ratio(main.mean_time_s, b.mean_time_s)
            );
        }
    }
    let crashed = main.failed.len() + baseline.as_ref().map_or(0, |b| b.failed.len());
    if crashed > 0 {
        return Err(CliError::GoalFailed(format!(
            "{crashed} episodes crashed or could not start"
        )));
    }
    Ok(())
}
