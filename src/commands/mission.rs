//! `garvey mission FILE`: run one mission end to end and report what happened.

use crate::exit::CliError;
use crate::{Cli, registry};
use anyhow::Context;
use garvey_core::ecs::{MissionOutcome, Room, SceneBelief, TargetBelief};
use garvey_core::mission::Mission;
use garvey_core::taxonomy::Taxonomy;
use garvey_mission::plots;
use garvey_mission::report::{GroundTruth, MissionReport, WallClock};
use garvey_mission::run_folder::replace_atomically;
use garvey_mission::runner::run_to_outcome;
use garvey_mission::trace::TracePlugin;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `garvey mission`.
#[derive(clap::Args, Debug)]
pub struct MissionArgs {
    /// The mission file, e.g. scenarios/apartment_keys.toml.
    pub file: PathBuf,
    /// Seed for the world and all noise (default: the file's `mission.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Perception plugin, overriding the file (onnx, oracle, ...).
    #[arg(long)]
    pub perception: Option<String>,
    /// Planner plugin, overriding the file (indirect, exhaustive, frontier, random).
    #[arg(long)]
    pub planner: Option<String>,
    /// Viewpoint plugin, overriding the file (nbv, fixed).
    #[arg(long)]
    pub viewpoint: Option<String>,
    /// Record the run to this MCAP file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Report folder (default: runs/<scenario>-<seed>/, the scenario name with anything
    /// outside [A-Za-z0-9._-] made `_`).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write report.json only, without the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Camera image size WIDTHxHEIGHT, overriding `[robot.camera]` (e.g. 320x240 for a
    /// quick oracle run; the target detector wants the native 640x480 or more).
    #[arg(long, value_parser = parse_camera_size, value_name = "WxH")]
    pub camera: Option<(u32, u32)>,
}

fn parse_camera_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{s}`: expected WIDTHxHEIGHT, e.g. 640x480");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(format!("`{s}`: each side must be 16..=4096 pixels"));
    }
    Ok((w, h))
}

/// Runs the mission; exit 0 when every pass criterion holds (found, unless the file
/// expects otherwise), 1 when not, 2 on bad input.
pub fn run(args: &MissionArgs, cli: &Cli) -> Result<(), CliError> {
    let mut mission = Mission::load(&args.file)?;
    for (role, choice) in [
        ("perception", &args.perception),
        ("planner", &args.planner),
        ("viewpoint", &args.viewpoint),
    ] {
        if let Some(name) = choice {
            mission.set_plugin(role, name);
        }
    }
    if let Some((w, h)) = args.camera {
        mission.file.robot.camera.width = w;
        mission.file.robot.camera.height = h;
    }
    if let Some(path) = &args.record {
        mission.set_plugin("record", "mcap");
        let choice = mission.file.plugins.get_mut("record").expect("just set");
        choice.get_mut().settings.insert(
            "path".into(),
            toml::Value::String(path.display().to_string()),
        );
    }
    let taxonomy = match &mission.file.world.taxonomy {
        Some(path) => Taxonomy::load(path)?,
        None => Taxonomy::embedded(),
    };
    let registry = registry::plugins();
    mission.validate(&taxonomy, &registry)?;
    let seed = args.seed.unwrap_or(mission.file.mission.seed);
    let name = mission.file.mission.name.clone();
    let report_dir = args
        .report
        .clone()
        .unwrap_or_else(|| garvey_mission::run_folder::default_run_folder(&name, seed));
    std::fs::create_dir_all(&report_dir)
        .with_context(|| format!("cannot create the report folder {}", report_dir.display()))?;
    let probe = report_dir.join(".write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("the report folder {} is not writable", report_dir.display()))?;
    let _ = std::fs::remove_file(probe);

    let mut app = mission.build_app(taxonomy.clone(), &registry, seed)?;
    app.add_plugin(TracePlugin)?;
    let mut truth = GroundTruth::from_world(&app.world);
    truth.target_reachable = target_reachable(&app.world);
    tracing::info!(scenario = %name, seed, plugins = ?app.plugin_names(), "mission starting");

    let bar = progress_bar(cli.json);
    let started = Instant::now();
    let mut next_line_s = 0.0;
    let outcome = run_to_outcome(&mut app, &mission.file.budget, |app| {
        let t = app.time_s();
        if t >= next_line_s {
            next_line_s = t + 1.0;
            let line = progress_line(app);
            match &bar {
                Some(b) => b.set_message(line),
                None if (t as u64).is_multiple_of(30) => tracing::info!("{line}"),
                None => {}
            }
        }
        true
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let wall = WallClock {
        wall_time_s,
        realtime_factor: app.time_s() / wall_time_s.max(1e-9),
    };
    let target = mission.file.target.class.get_ref().clone();
    let report = MissionReport::collect(
        &mut app.world,
        &name,
        seed,
        &target,
        &truth,
        &mission.file.pass,
        wall,
    );
    report
        .write_json(&report_dir)
        .with_context(|| format!("writing {}/report.json", report_dir.display()))?;
    if !args.no_plots {
        // Each plot is drawn under a temporary name and renamed, like report.json.
        replace_atomically(&report_dir.join("beliefs.png"), |tmp| {
            plots::draw_beliefs(&report, &taxonomy, tmp).map_err(anyhow::Error::from)
        })?;
        replace_atomically(&report_dir.join("target.png"), |tmp| {
            plots::draw_target(&report, tmp).map_err(anyhow::Error::from)
        })?;
        replace_atomically(&report_dir.join("map.png"), |tmp| {
            garvey_mission::map_drawing::draw_mission_map(&app.world, &report, &taxonomy, tmp)
                .map_err(anyhow::Error::from)
        })?;
        // The map garvey built or was handed, where it was not the generator's plan.
        let robot_map = report_dir.join("robot_map.png");
        let wanted = report.map.as_ref().is_some_and(|m| !m.simulator_truth);
        if wanted {
            replace_atomically(&robot_map, |tmp| {
                garvey_mission::map_drawing::draw_robot_map(&app.world, &report, tmp)
                    .map(|_| ())
                    .map_err(anyhow::Error::from)
            })?;
        } else {
            // Not this run's: one left by an earlier run in the same folder would mislead.
            let _ = std::fs::remove_file(&robot_map);
        }
    }
    if cli.json {
        let mut v = serde_json::to_value(&report).map_err(anyhow::Error::from)?;
        v.as_object_mut().map(|o| o.remove("trace"));
        v["report_dir"] = serde_json::json!(report_dir);
        println!("{v}");
    } else {
        println!("{}", report.summary());
        println!("  report: {}", report_dir.display());
    }
    if let MissionOutcome::Aborted { reason } = &outcome {
        return Err(CliError::GoalFailed(format!("mission aborted: {reason}")));
    }
    if !report.passed {
        let failed: Vec<String> = report
            .pass
            .iter()
            .filter(|c| !c.ok)
            .map(|c| format!("{} ({})", c.criterion, c.detail))
            .collect();
        return Err(CliError::GoalFailed(format!(
            "{name} did not pass: {}",
            failed.join("; ")
        )));
    }
    Ok(())
}

/// In simulation: whether a pose within the planner's reach of some instance of the
/// target is drivable from the start, by the planner's own route check; a search that
/// cannot end in "found" is then named as such in the summary.
fn target_reachable(world: &garvey_core::prelude::World) -> Option<bool> {
    let truth = world.get_resource::<garvey_core::ecs::WorldTruth>()?;
    let goal = world.get_resource::<garvey_core::ecs::SearchGoal>()?;
    let map = world.get_resource::<garvey_core::ecs::FloorMap>()?;
    let targets: Vec<glam::Vec2> = truth
        .building
        .objects
        .iter()
        .filter(|o| o.class == goal.target)
        .map(|o| glam::Vec2::new(o.bbox.center.x, o.bbox.center.y))
        .collect();
    // The mission's own planner settings (its reach) where a search planner runs, and its
    // navigation layer's clearance and footprint, else the defaults.
    let config = world
        .get_resource::<garvey_search::SearchRuntime>()
        .map(|rt| rt.config.clone())
        .unwrap_or_default();
    let profile = world
        .get_resource::<garvey_core::ecs::NavProfile>()
        .copied()
        .unwrap_or_default();
    let walls = |a, b| truth.building.wall_between(a, b);
    let route = garvey_eval::episode::target_viewpoint_route_m(
        map,
        truth.building.start,
        &targets,
        &config,
        &profile,
        &walls,
    );
    Some(route.is_some())
}

fn progress_bar(json: bool) -> Option<ProgressBar> {
    if json || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("valid template"));
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    Some(bar)
}

/// "t 12.0 s | room 2: kitchen 0.71 | 8.3 m | target: room 2 (0.64)".
fn progress_line(app: &garvey_core::App) -> String {
    let taxonomy = app.world.resource::<Taxonomy>();
    let t = app.time_s();
    let status = app.world.resource::<garvey_core::ecs::MissionStatus>();
    let pose = app
        .world
        .iter_entities()
        .find_map(|e| e.get::<garvey_core::ecs::RobotPose>().copied())
        .map(|p| p.0)
        .unwrap_or_default();
    let here = app
        .world
        .get_resource::<garvey_core::ecs::FloorMap>()
        .and_then(|m| m.rooms.room_at(glam::Vec2::new(pose.x, pose.y)));
    let room = here
        .and_then(|id| {
            app.world.iter_entities().find_map(|e| {
                let (r, b) = (e.get::<Room>()?, e.get::<SceneBelief>()?);
                (r.id == id).then(|| {
                    if b.frames == 0 {
                        format!("room {}: ?", id.0)
                    } else {
                        let (c, p) = b.class();
                        format!("room {}: {} {:.2}", id.0, taxonomy.scene_name(c), p)
                    }
                })
            })
        })
        .unwrap_or_else(|| "between rooms".into());
    let guess = app
        .world
        .get_resource::<TargetBelief>()
        .and_then(|b| b.best_room())
        .map(|(r, p)| format!("room {} ({p:.2})", r.0))
        .unwrap_or_else(|| "?".into());
    format!(
        "t {t:6.1} s | {room} | {:.1} m | target: {guess}",
        status.distance_m
    )
}
