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
    /// Log level or filter. A level (error, warn, info, debug, trace, off) applies to
    /// garvey's own crates, while dependencies (DDS, ONNX Runtime, ...) stay at warn (or
    /// quieter, if the level is); a tracing filter such as `info,rustdds=debug` is taken
    /// as it is. Logs go to stderr.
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

/// The tracing filter for `--log-level`: a bare level is garvey's (every garvey crate's
/// target starts with `garvey`), with every other target at `warn`, or at the level where
/// that is quieter, so a dependency's INFO flood (RustDDS's "HeartbeatFrag handling not
/// implemented") stays out unless asked for. Anything else is a filter of its own and is
/// returned unchanged.
fn log_filter(arg: &str) -> String {
    const LEVELS: [&str; 6] = ["off", "error", "warn", "info", "debug", "trace"];
    let level = arg.trim().to_ascii_lowercase();
    let Some(rank) = LEVELS.iter().position(|l| *l == level) else {
        return arg.to_string();
    };
    let others = LEVELS[rank.min(2)];
    format!("{others},garvey={level}")
}

fn init_logging(arg: &str) -> anyhow::Result<()> {
    let filter = log_filter(arg);
    let filter = tracing_subscriber::EnvFilter::try_new(&filter)
        .map_err(|e| anyhow::anyhow!("--log-level `{arg}`: {e}"))?;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracing::Level;

    /// Whether an event at `level` from `target` passes the filter `--log-level arg` builds.
    fn passes(arg: &str, target: &str, level: Level) -> bool {
        use tracing_subscriber::layer::SubscriberExt;
        let filter = tracing_subscriber::EnvFilter::try_new(log_filter(arg)).unwrap();
        let subscriber = tracing_subscriber::registry().with(filter);
        tracing::subscriber::with_default(subscriber, || probe(target, level))
    }

    /// `tracing::enabled!` needs a literal target, so each one the tests ask about is here.
    fn probe(target: &str, level: Level) -> bool {
        macro_rules! at {
            ($t:literal) => {
                match level {
                    Level::ERROR => tracing::enabled!(target: $t, Level::ERROR),
                    Level::WARN => tracing::enabled!(target: $t, Level::WARN),
                    Level::INFO => tracing::enabled!(target: $t, Level::INFO),
                    Level::DEBUG => tracing::enabled!(target: $t, Level::DEBUG),
                    Level::TRACE => tracing::enabled!(target: $t, Level::TRACE),
                }
            };
        }
        match target {
            "garvey" => at!("garvey"),
            "garvey_ros2::bridge" => at!("garvey_ros2::bridge"),
            "rustdds::rtps::reader" => at!("rustdds::rtps::reader"),
            "ort" => at!("ort"),
            other => panic!("no probe for {other}"),
        }
    }

    #[test]
    fn a_level_is_garveys_and_dependencies_stay_at_warn() {
        assert_eq!(log_filter("info"), "warn,garvey=info");
        assert_eq!(log_filter("DEBUG"), "warn,garvey=debug");
        assert_eq!(log_filter("error"), "error,garvey=error");
        assert_eq!(log_filter("off"), "off,garvey=off");
        assert!(passes("info", "garvey", Level::INFO));
        assert!(passes("info", "garvey_ros2::bridge", Level::INFO));
        assert!(!passes("info", "garvey_ros2::bridge", Level::DEBUG));
        assert!(!passes("info", "rustdds::rtps::reader", Level::INFO));
        assert!(passes("info", "rustdds::rtps::reader", Level::WARN));
        assert!(!passes("trace", "ort", Level::INFO));
        assert!(passes("debug", "garvey_ros2::bridge", Level::DEBUG));
        assert!(!passes("error", "rustdds::rtps::reader", Level::WARN));
    }

    #[test]
    fn a_filter_is_taken_as_it_is() {
        assert_eq!(log_filter("info,rustdds=debug"), "info,rustdds=debug");
        assert_eq!(log_filter("garvey_sim=debug"), "garvey_sim=debug");
        assert!(passes(
            "info,rustdds=debug",
            "rustdds::rtps::reader",
            Level::DEBUG
        ));
        assert!(passes("info,rustdds=debug", "ort", Level::INFO));
    }
}
