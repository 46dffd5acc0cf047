//! `garvey batch --suite FILE`: runs a suite of seeded episodes in parallel and prints
//! success rate, SPL and time-SPL, mean path length, mean and percentile time to find and
//! collisions, optionally against baseline planners (`--compare exhaustive,frontier`). A batch
//! can be split (`--shard I/N`) and merged back (`--merge A.json B.json ...`), and
//! `--report DIR` writes its JSON and the share found over time as a plot. The figures,
//! the JSON and the merge are garvey-eval's (`metrics`, `batch_report`, `shard`); this
//! file parses, runs and prints.

use crate::exit::CliError;
use crate::{Cli, registry};
use garvey_eval::batch_report::{BatchIdentity, BatchRun, merge};
use garvey_eval::metrics::{found_share_steps, ratio};
use garvey_eval::shard::Shard;
use garvey_eval::suite::{BatchSummary, PluginChoices, Suite, run_suite};
use garvey_mission::found_share::{ShareLine, draw_found_share};
use garvey_mission::run_folder::{replace_atomically, write_atomically};
use garvey_sim::map_source::MapSource;
use std::path::{Path, PathBuf};

/// Arguments of `garvey batch`.
#[derive(clap::Args, Debug)]
pub struct BatchArgs {
    /// The suite file (`[suite]` with building, target, budget_s and seeds or seed_range;
    /// optionally planner, perception, viewpoint, scene, world, and a `[suite.camera]`
    /// table with a mission's `[robot.camera]` fields). Not with --merge.
    #[arg(long, required_unless_present = "merge")]
    pub suite: Option<PathBuf>,
    /// Planner: indirect, exhaustive, frontier or random (default: the suite's, else
    /// indirect).
    #[arg(long)]
    pub planner: Option<String>,
    /// Perception: oracle or onnx (default: the suite's, else oracle).
    #[arg(long)]
    pub perception: Option<String>,
    /// Viewpoint selection: nbv or fixed (default: the suite's, else nbv).
    #[arg(long)]
    pub viewpoint: Option<String>,
    /// Scene recognition: soor, oracle (true room classes: the upper bound), or the
    /// baselines cooccurrence (which objects, not where) and bag_of_objects (default: soor
    /// when built in, else oracle).
    #[arg(long)]
    pub scene: Option<String>,
    /// The floor map the robot is handed: robot (a robot's map, rooms segmented by
    /// garvey) or truth (the generator's plan, an ablation; summaries say "simulator
    /// truth"). Default: the suite's, else robot.
    #[arg(long, value_enum)]
    pub map: Option<MapChoice>,
    /// Parallel episodes (default: the number of CPUs).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Also run these planners on the same seeds and print ratios against each (mean and
    /// p50/p90 time, path, SPL and time-SPL; differences of success rate, SPL and
    /// time-SPL): `--compare exhaustive,frontier`. The JSON has them all under
    /// `baselines` (and the first under `compare`).
    #[arg(long, value_name = "PLANNER", value_delimiter = ',')]
    pub compare: Vec<String>,
    /// Only the first N seeds of the suite (applied before --shard).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Run only shard I of N (1 <= I <= N): the seeds at positions I-1, I-1+N, I-1+2N, ...
    /// of the suite's seed list, after --limit. Each shard's --json output is merged with
    /// --merge into the figures of one run; a shard past the last seed runs nothing.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Merge the --json outputs of shards (`garvey batch ... --shard I/N --json > FILE`)
    /// and print the figures one run of the whole suite prints (wall time: the longest
    /// shard's). Refuses files of different suites, planners or settings, seeds in two
    /// files and missing shards, naming the file. Runs nothing itself.
    #[arg(
        long,
        value_name = "FILE",
        num_args = 1..,
        conflicts_with_all = ["suite", "planner", "perception", "viewpoint", "scene", "map", "jobs", "compare", "limit", "shard"]
    )]
    pub merge: Vec<PathBuf>,
    /// Also write DIR/summary.json (what --json prints) and DIR/found_share.png (the
    /// cumulative share of valid episodes found against mission time, one line per
    /// planner: this one and each of --compare's). Works with --merge too.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// `--map`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapChoice {
    /// The map a robot would have; garvey segments its own rooms.
    Robot,
    /// The generator's plan (an ablation).
    Truth,
    /// No map: garvey builds one from depth as the chair drives.
    Depth,
}

impl MapChoice {
    fn source(self) -> MapSource {
        match self {
            MapChoice::Robot => MapSource::Robot,
            MapChoice::Truth => MapSource::Truth,
            MapChoice::Depth => MapSource::Depth,
        }
    }
}

fn run_one(
    suite: &Suite,
    choices: &PluginChoices,
    jobs: usize,
    quiet: bool,
    label: &str,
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
    bar.set_prefix(label.to_string());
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

/// Runs `choices` on the suite's seeds, or on none when the shard is empty (the figures
/// of no episode, which a merge adds nothing from).
fn run_or_empty(
    suite: &Suite,
    identity: &BatchIdentity,
    choices: &PluginChoices,
    jobs: usize,
    quiet: bool,
) -> Result<BatchSummary, CliError> {
    let planner = choices
        .planner
        .clone()
        .unwrap_or_else(|| suite.section.planner.clone());
    if suite.seeds.is_empty() {
        let spec = garvey_eval::episode::EpisodeSpec {
            planner,
            ..identity.episode.clone()
        };
        return Ok(BatchSummary::from_results(&suite.name, &spec, vec![], 0.0));
    }
    run_one(suite, choices, jobs, quiet, &planner)
}

/// Runs the suite (or its shard) with the planner and, with --compare, the baseline.
fn run_suite_args(args: &BatchArgs, suite_path: &Path, quiet: bool) -> Result<BatchRun, CliError> {
    let mut suite = Suite::load(suite_path)?;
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
    let identity = BatchIdentity {
        suite: suite.name.clone(),
        seeds: suite.seeds.clone(),
        episode: suite.episode(suite.seeds[0], &choices, &registry::plugins()),
        compare: args.compare.clone(),
    };
    if let Some(shard) = args.shard {
        suite.seeds = shard.seeds(&suite.seeds);
    }
    let main = run_or_empty(&suite, &identity, &choices, jobs, quiet)?;
    let compare = args
        .compare
        .iter()
        .map(|p| {
            let base = PluginChoices {
                planner: Some(p.clone()),
                ..choices.clone()
            };
            run_or_empty(&suite, &identity, &base, jobs, quiet)
        })
        .collect::<Result<_, _>>()?;
    Ok(BatchRun {
        identity,
        shard: args.shard,
        main,
        compare,
    })
}

/// The batch JSON in a shard's file: the first JSON value with a `run` (a shard whose
/// episodes crashed prints its error as a second value after it).
fn read_batch_json(path: &Path) -> Result<serde_json::Value, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(anyhow::anyhow!("{}: {e}", path.display())))?;
    let mut first = None;
    for value in serde_json::Deserializer::from_str(&text).into_iter::<serde_json::Value>() {
        let value = value.map_err(|e| {
            CliError::BadInput(anyhow::anyhow!("{}: not JSON: {e}", path.display()))
        })?;
        if value.get("run").is_some() {
            return Ok(value);
        }
        first.get_or_insert(value);
    }
    first.ok_or_else(|| CliError::BadInput(anyhow::anyhow!("{}: empty", path.display())))
}

fn merge_files(paths: &[PathBuf]) -> Result<BatchRun, CliError> {
    let files = paths
        .iter()
        .map(|p| Ok((p.display().to_string(), read_batch_json(p)?)))
        .collect::<Result<Vec<_>, CliError>>()?;
    merge(&files).map_err(|e| CliError::BadInput(e.into()))
}

/// Writes `summary.json` and `found_share.png` into `dir`.
fn write_report(dir: &Path, run: &BatchRun) -> Result<(), CliError> {
    let fail =
        |what: &Path, e: String| CliError::BadInput(anyhow::anyhow!("{}: {e}", what.display()));
    std::fs::create_dir_all(dir).map_err(|e| fail(dir, e.to_string()))?;
    let json_path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&run.to_json())
        .map_err(|e| fail(&json_path, e.to_string()))?;
    // Written to a temporary name and renamed, so a crash never leaves half a report.
    write_atomically(&json_path, (text + "\n").as_bytes())
        .map_err(|e| fail(&json_path, e.to_string()))?;
    let end_s = run.identity.episode.budget_s;
    let line = |s: &BatchSummary| ShareLine {
        label: format!(
            "{} ({:.0} % of {} found)",
            s.planner,
            100.0 * s.success_rate,
            s.episodes
        ),
        points: found_share_steps(&s.results, end_s),
    };
    let lines: Vec<ShareLine> = std::iter::once(&run.main)
        .chain(&run.compare)
        .map(line)
        .collect();
    let title = format!(
        "{}: share of episodes found ({}, {} perception)",
        run.main.suite, run.identity.episode.target, run.main.perception
    );
    replace_atomically(&dir.join("found_share.png"), |tmp| {
        draw_found_share(&title, &lines, end_s, tmp).map_err(anyhow::Error::from)
    })
    .map_err(CliError::BadInput)
}

fn print_summary(s: &BatchSummary, shard: Option<Shard>) {
    let part = shard.map_or(String::new(), |sh| format!(" (shard {sh})"));
    println!(
        "{}{part} — planner {}, viewpoint {}, perception {}, map: {}, target: {}: {} valid episodes in {:.1} s",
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
    println!(
        "  time-SPL       {:>8.3}   (shortest path at the top cruise speed / time taken)",
        s.time_spl
    );
    println!("  mean path      {:>8.1} m", s.mean_path_m);
    println!(
        "  mean time      {:>8.1} s (to find, successful episodes)",
        s.mean_time_s
    );
    println!(
        "  p50 / p90 time {:>8.1} / {:.1} s (of the successful episodes)",
        s.p50_time_s, s.p90_time_s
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

fn print_against(main: &BatchSummary, b: &BatchSummary) {
    println!("{} / {}:", main.planner, b.planner);
    let rows = [
        ("success rate", main.success_rate, b.success_rate),
        ("SPL", main.spl, b.spl),
        ("time-SPL", main.time_spl, b.time_spl),
        ("mean path", main.mean_path_m, b.mean_path_m),
        ("mean time", main.mean_time_s, b.mean_time_s),
        ("p50 time", main.p50_time_s, b.p50_time_s),
        ("p90 time", main.p90_time_s, b.p90_time_s),
    ];
    for (name, a, base) in rows {
        println!("  {name:<14} {:>8.2}x", ratio(a, base));
    }
    println!(
        "  SPL difference {:>+8.3}   (time-SPL {:+.3}, success rate {:+.1} points)",
        main.spl - b.spl,
        main.time_spl - b.time_spl,
        100.0 * (main.success_rate - b.success_rate)
    );
}

fn print_text(run: &BatchRun) {
    print_summary(&run.main, run.shard);
    for b in &run.compare {
        print_summary(b, run.shard);
    }
    for b in &run.compare {
        print_against(&run.main, b);
    }
    if let Some(sh) = run.shard {
        println!(
            "shard {sh}: {} of the batch's {} seeds; merge the shards' --json output with `garvey batch --merge`",
            run.main.results.len(),
            run.identity.seeds.len()
        );
    }
}

/// Runs the batch (or merges shards); exit 1 when any episode crashed.
pub fn run(args: &BatchArgs, cli: &Cli) -> Result<(), CliError> {
    let run = match &args.suite {
        Some(suite) if args.merge.is_empty() => run_suite_args(args, suite, cli.json)?,
        _ => merge_files(&args.merge)?,
    };
    if cli.json {
        println!("{}", run.to_json());
    } else {
        print_text(&run);
    }
    if let Some(dir) = &args.report {
        write_report(dir, &run)?;
        if !cli.json {
            println!("report: {}", dir.display());
        }
    }
    let crashed = run.main.failed.len() + run.compare.iter().map(|b| b.failed.len()).sum::<usize>();
    if crashed > 0 {
        return Err(CliError::GoalFailed(format!(
            "{crashed} episodes crashed or could not start"
        )));
    }
    Ok(())
}
