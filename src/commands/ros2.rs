//! `garvey ros2 --config robot.toml`: run a mission on the real robot, with the ROS 2
//! bridge as the `world` (Sense/Act) plugin and every other slot as in simulation.

use crate::exit::CliError;
use crate::{Cli, registry};
use anyhow::Context;
use garvey_core::ecs::{MissionOutcome, Room, SceneBelief};
use garvey_core::mission::{BudgetSection, Mission};
use garvey_core::taxonomy::Taxonomy;
use garvey_mission::runner::Runner;
use garvey_record::{RecordPlugin, install_ctrl_c_handler, stop_requested};
use garvey_ros2::Ros2Plugin;
use garvey_ros2::plugin::BridgeLink;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `garvey ros2`.
#[derive(clap::Args, Debug)]
pub struct Ros2Args {
    /// The robot's mission file (e.g. scenarios/robot.toml). Its `[plugins.world]` must be
    /// `ros2` or absent (then `ros2` with default settings is used).
    #[arg(long)]
    pub config: PathBuf,
    /// Record the run to this MCAP file (ROS 2 profile; Foxglove opens it).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Stop after this many seconds (default: the mission's time budget).
    #[arg(long)]
    pub duration_s: Option<f64>,
}

/// Runs until the mission ends, the time is up or a signal (SIGINT, SIGTERM, SIGHUP: each
/// publishes zero and finalises the recording). Exit 0 when found, 1 when not, 3 when the
/// bridge's I/O thread died.
pub fn run(args: &Ros2Args, cli: &Cli) -> Result<(), CliError> {
    let mut mission = Mission::load(&args.config)?;
    match mission
        .file
        .plugins
        .get("world")
        .map(|c| c.get_ref().name.clone())
    {
        None => mission.set_plugin("world", Ros2Plugin::NAME),
        Some(n) if n == Ros2Plugin::NAME => {}
        Some(other) => {
            return Err(CliError::BadInput(anyhow::anyhow!(
                "{}: [plugins] world = \"{other}\"; `garvey ros2` needs world = \"ros2\" (use `garvey mission` for simulation)",
                args.config.display()
            )));
        }
    }
    let taxonomy = match &mission.file.world.taxonomy {
        Some(path) => Taxonomy::load(path)?,
        None => Taxonomy::embedded(),
    };
    let registry = registry::plugins();
    mission.validate(&taxonomy, &registry)?;
    install_ctrl_c_handler();
    let mut app = mission.build_app(taxonomy.clone(), &registry, mission.file.mission.seed)?;
    if let Some(path) = &args.record {
        app.add_plugin(RecordPlugin::to_file(path))
            .with_context(|| format!("recording to {}", path.display()))?;
    }
    let period = Duration::from_secs_f64(1.0 / mission.file.robot.camera.rate_hz.max(0.1) as f64);
    // The one runner measures the path and applies the budget (mission time here is the
    // bridge's wall clock); `--duration-s` replaces the budget's time.
    let budget = BudgetSection {
        time_s: args.duration_s.unwrap_or(mission.file.budget.time_s),
        ..mission.file.budget
    };
    let mut runner = Runner::new(&budget);
    tracing::info!(plugins = ?app.plugin_names(), "garvey is a ROS 2 node; Ctrl-C (or SIGTERM, SIGHUP) stops");
    let run = loop {
        // At the camera's pace: a tick per frame, or per period when frames do not come
        // (the governor and the bridge's timer keep the base stopped meanwhile).
        app.world.resource::<BridgeLink>().wait_for_frame(period);
        if let Some(run) = runner.tick(&mut app) {
            break run;
        }
        if stop_requested() {
            break runner.abort(
                &mut app,
                "interrupted (a signal: SIGINT, SIGTERM or SIGHUP)",
            );
        }
    };
    let outcome = run.outcome.clone();
    let io_dead = app.world.resource::<BridgeLink>().shared.io_dead();
    let bridge_config = app.world.resource::<BridgeLink>().config().clone();
    let counters = app
        .world
        .resource::<BridgeLink>()
        .shared
        .inbox
        .lock()
        .map(|i| i.counters.clone())
        .unwrap_or_default();
    let mut rooms = app.world.query::<(&Room, &SceneBelief)>();
    let beliefs: Vec<serde_json::Value> = rooms
        .iter(&app.world)
        .map(|(r, b)| {
            let (c, p) = b.class();
            serde_json::json!({ "room": r.id.0, "scene": taxonomy.scene_name(c), "p": p, "frames": b.frames })
        })
        .collect();
    drop(app); // stops the bridge (a last zero cmd_vel) and finalises the recording
    if io_dead {
        // The bridge's own publisher died with its thread: a new node says zero, giving
        // the base a second to match it.
        if let Err(e) = garvey_ros2::bridge::publish_zero_from_a_fresh_node(
            &bridge_config,
            Duration::from_secs(1),
        ) {
            tracing::error!("could not publish zero from a fresh node: {e}");
        }
        return Err(CliError::Fault(garvey_ros2::plugin::IO_THREAD_DIED.into()));
    }
    let found = matches!(outcome, MissionOutcome::Found { .. });
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": found, "outcome": format!("{outcome:?}"), "time_s": run.time_s, "path_m": run.path_m, "bridge": counters, "rooms": beliefs })
        );
    } else {
        println!(
            "outcome: {outcome:?} after {:.1} s, {:.1} m driven",
            run.time_s, run.path_m
        );
        println!(
            "frames {} (dropped {}), cmd_vel sent {}, forced stops {}, bad input {:?}",
            counters.frames,
            counters.frames_dropped_queue,
            counters.cmd_vel_published,
            counters.forced_stops,
            counters.bad_input
        );
        for b in &beliefs {
            println!(
                "room {}: {} {:.2} ({} frames)",
                b["room"], b["scene"], b["p"], b["frames"]
            );
        }
    }
    if found {
        Ok(())
    } else {
        Err(CliError::GoalFailed(format!("{outcome:?}")))
    }
}
