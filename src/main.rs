//! The `garvey` command line. Only argument parsing, logging set-up and dispatch live
//! here; every command is a thin shell over a library crate.
//!
//! Exit codes: 0 success, 1 a mission or evaluation failed its goal, 2 bad input.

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
    /// Run a mission on the real robot over ROS 2 (the bridge is the Sense/Act provider).
    Ros2(commands::ros2::Ros2Args),
    /// Run perception and scene understanding on a ROS 2 bag (MCAP).
    Replay(commands::replay::ReplayArgs),
    /// SOOR scene recognition: evaluate classifiers, classify a label file.
    Soor(commands::soor::SoorArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = init_logging(&cli.log_level) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match &cli.command {
        Command::Check(args) => commands::check::run(args, &cli),
        Command::Ros2(args) => commands::ros2::run(args, &cli),
        Command::Replay(args) => commands::replay::run(args, &cli),
        Command::Soor(args) => commands::soor::run(args, &cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => e.report(cli.json),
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
