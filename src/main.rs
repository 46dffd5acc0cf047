//! The `garvey` command line. Only argument parsing, logging set-up and dispatch live
//! here; every command is a thin shell over a library crate.
//!
//! Exit codes: 0 success, 1 a mission or evaluation failed its goal, 2 bad input.
//!
//! Features: `sim` (the simulator's commands and plugins) and `ros2` (the bridge), both on
//! by default; the robot's binary is `--no-default-features --features ros2`.

mod commands;
mod exit;
mod registry;

use clap::{Parser, Subcommand};

use std::process::ExitCode;

/// Indirect object search for a wheelchair robot: recognise rooms from the 3D layout of
/// the objects in them, and use that to decide where to look for lost things.
#[derive(Parser, Debug)]
#[command(name = "garvey", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Log level or filter (error, warn, info, debug, trace, or a tracing filter such as
    /// `garvey_sim=debug`). Logs go to stderr.
    #[arg(long, global = true, default_value = "info", env = "GARVEY_LOG")]
    pub log_level: String,
    /// Print machine-readable JSON results on stdout (logs stay on stderr).
    #[arg(long, global = true)]
    pub json: bool,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate a mission file without running it: syntax, keys, classes, plugin names.
    Check(commands::check::CheckArgs),
    #[cfg(feature = "sim")]
    /// Run one mission end to end (e.g. scenarios/apartment_keys.toml): drive, perceive,
    /// recognise rooms, search; print a summary and write a report folder.
    Mission(commands::mission::MissionArgs),
    #[cfg(feature = "sim")]
    /// Run a suite of seeded search episodes in parallel and print success rate, SPL,
    /// time-SPL, path length, time to find (mean, p50, p90) and collisions (optionally
    /// against a baseline planner); split it into shards (--shard I/N) and merge their
    /// JSON (--merge); --report DIR writes the JSON and the share found over time. As in
    /// ObjectNav, an episode whose target no drivable pose is within reach of is not run:
    /// it is listed apart and counts in no figure.
    Batch(commands::batch::BatchArgs),
    #[cfg(feature = "sim")]
    /// The simulator: render a camera frame, draw a floor plan, export a dataset.
    Sim(commands::sim::SimArgs),
    #[cfg(feature = "ros2")]
    /// Run a mission on the real robot over ROS 2 (the bridge is the Sense/Act provider).
    Ros2(commands::ros2::Ros2Args),
    /// Maps: segment a Nav2 map into rooms and doorways (and, with the simulator, score
    /// the segmentation of simulated robot maps).
    Map(commands::map::MapArgs),
    /// Run perception and scene understanding on a ROS 2 bag (MCAP).
    Replay(commands::replay::ReplayArgs),
    /// SOOR scene recognition: evaluate classifiers, classify a label file.
    Soor(commands::soor::SoorArgs),
    /// Evaluate or run the 2D + 3D perception pipeline (ONNX) on a SUN RGB-D-layout dataset.
    Perception(commands::perception::PerceptionArgs),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    if let Err(e) = init_logging(&cli.log_level) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match &cli.command {
        Command::Check(args) => commands::check::run(args, &cli),
        #[cfg(feature = "sim")]
        Command::Mission(args) => commands::mission::run(args, &cli),
        #[cfg(feature = "sim")]
        Command::Batch(args) => commands::batch::run(args, &cli),
        #[cfg(feature = "sim")]
        Command::Sim(args) => commands::sim::run(args, &cli),
        #[cfg(feature = "ros2")]
        Command::Ros2(args) => commands::ros2::run(args, &cli),
        Command::Map(args) => commands::map::run(args, &cli),
        Command::Replay(args) => commands::replay::run(args, &cli),
        Command::Soor(args) => commands::soor::run(args, &cli),
        Command::Perception(args) => commands::perception::run(args, &cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => e.report(cli.json),
    }
}

/// `garvey map segment MAP | head` ends quietly, as Unix tools do, instead of panicking
/// in `println!`: Rust ignores SIGPIPE by default, so writing to a closed pipe fails.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: restores the default action of one signal before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn init_logging(filter: &str) -> anyhow::Result<()> {
    let filter = tracing_subscriber::EnvFilter::try_new(filter)
        .map_err(|e| anyhow::anyhow!("--log-level `{filter}`: {e}"))?;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    Ok(())
}
