//! One search episode end to end: a mission built from a building kind, a seed, a target
//! and plugin choices, run headless until the planner ends it or the budget runs out, and
//! measured: success, time, path length, collisions, and the inputs of SPL.
//!
//! SPL follows Habitat's ObjectNav: for each episode S·l / max(p, l), with S success, p the
//! path driven, and l the shortest drivable path from the start to the nearest *target
//! viewpoint*, a drivable pose within reach of the target (same clearance as the planner).
//! Time-SPL is the same with times: the shortest time is l at the chair's top cruise
//! speed ([`crate::metrics`]).
//!
//! Like ObjectNav's episode sets, an episode is *valid* only when the target has a
//! viewpoint: some pose within reach of one of its instances that the chair's rectangle
//! can drive to from the start (the planner's own footprint routes on the floor map). A
//! generated world can put the keys on a table in a cramped corner no chair gets near;
//! no planner can succeed there, so such an episode is not run, and batches report it
//! apart instead of counting it against every planner alike.

use crate::metrics;
use garvey_core::App;
use garvey_core::ecs::{
    FOUND_RADIUS_M, FloorMap, MissionOutcome, NavProfile, SearchIntent, TargetOrigin,
};
use garvey_core::frames::Pose2;
use garvey_core::mission::{ActiveMission, BudgetSection, BuildingKind, CameraSection, Mission};
use garvey_core::plugin::PluginRegistry;
use garvey_core::safety::SafetyLimits;
use garvey_core::taxonomy::Taxonomy;
use garvey_maps::robot_map::RobotMapDefects;
use garvey_mission::runner::{MissionRun, run_measured};
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::route::{RoutePlanner, route_within_reach};
use garvey_sim::generate::{StartPlace, TargetPlacement};
use garvey_sim::map_source::MapSource;
use garvey_sim::world::SimWorld;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Apartment or office.
    pub building: BuildingKind,
    /// World seed.
    pub seed: u64,
    /// Target class name.
    pub target: String,
    /// Mission time budget, seconds.
    pub budget_s: f64,
    /// Planner plugin.
    pub planner: String,
    /// Perception plugin.
    pub perception: String,
    /// Viewpoint plugin.
    pub viewpoint: String,
    /// Scene plugin.
    pub scene: String,
    /// World plugin.
    pub world: String,
    /// The floor map the robot is handed: garvey's own rooms on a robot map (`robot`, the
    /// default) or the generator's plan (`truth`, an ablation).
    #[serde(default)]
    pub map: MapSource,
    /// The robot map's defects, when not the simulator's default.
    #[serde(default)]
    pub map_defects: Option<RobotMapDefects>,
    /// The camera, when not the mission default (`[robot.camera]`).
    pub camera: Option<CameraSection>,
    /// Where the generator puts the target (`lost`: never where it is most likely).
    #[serde(default)]
    pub placement: TargetPlacement,
    /// Where the chair starts (`random_room`, or the entrance).
    #[serde(default)]
    pub start: StartPlace,
}

impl EpisodeSpec {
    /// The mission file this episode runs, as TOML.
    pub fn mission_toml(&self) -> String {
        // Every field, by its own serialiser, so a field added later is not dropped.
        let camera = self.camera.map_or(String::new(), |c| {
            let fields = toml::to_string(&c).expect("a camera section serialises");
            format!("\n[robot.camera]\n{fields}")
        });
        let b = match self.building {
            BuildingKind::Apartment => "apartment",
            BuildingKind::Office => "office",
        };
        format!(
            "[mission]\nname = \"batch-{b}-{target}\"\nseed = {seed}\n\n[world]\nbuilding = \"{b}\"\n\n\
             [target]\nclass = \"{target}\"\n\n[plugins]\nworld = {{ use = \"{world}\", map = \"{map}\"{defects}{generator}{render} }}\nperception = \"{perception}\"\n\
             scene = \"{scene}\"\nplanner = \"{planner}\"\nviewpoint = \"{viewpoint}\"\n\n[budget]\ntime_s = {budget:?}\n{camera}",
            target = self.target,
            seed = self.seed,
            world = self.world,
            map = self.map.name(),
            defects = self.map_defects.as_ref().map_or(String::new(), |d| format!(
                ", map_defects = {{ noise_cells = {:?}, missing = {:?}, missing_blob_radius_m = {:?}, \
                 door_closed_probability = {:?}, door_thickness_m = {:?} }}",
                d.noise_cells, d.missing, d.missing_blob_radius_m, d.door_closed_probability, d.door_thickness_m
            )),
            // Only when asked for: other world plugins than the simulator have no generator.
            generator = [
                (self.placement != TargetPlacement::default())
                    .then(|| format!(", placement = \"{}\"", self.placement.name())),
                (self.start != StartPlace::default())
                    .then(|| format!(", start = \"{}\"", self.start.name())),
            ]
            .into_iter()
            .flatten()
            .collect::<String>(),
            // Oracle perception reads depth and masks only, and a batch records nothing:
            // the simulator skips shading, four fifths of a frame (same episodes).
            render = if self.world == "sim" && self.perception == "oracle" {
                ", render = { colour = false }"
            } else {
                ""
            },
            perception = self.perception,
            scene = self.scene,
            planner = self.planner,
            viewpoint = self.viewpoint,
            budget = self.budget_s,
        )
    }
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// World seed.
    pub seed: u64,
    /// Found within the budget.
    pub success: bool,
    /// How it ended, in words ("found", or the reason).
    pub outcome: String,
    /// Mission time at the end, seconds.
    pub time_s: f64,
    /// Path driven, metres.
    pub path_m: f64,
    /// Collisions counted by the simulator.
    pub collisions: u32,
    /// Shortest path from the start to the nearest target viewpoint, metres.
    pub shortest_path_m: Option<f64>,
    /// This episode's SPL term.
    pub spl: f64,
    /// The target has a viewpoint the chair can drive to (see the module doc); an invalid
    /// episode is not run and counts in no batch figure.
    #[serde(default = "valid_by_default")]
    pub valid: bool,
    /// Wall-clock seconds the episode took.
    pub wall_s: f64,
    /// Set when the episode crashed or could not start.
    pub error: Option<String>,
    /// What reported the target ("target detector (...)", "simulator truth (...)").
    #[serde(default)]
    pub target_source: Option<TargetOrigin>,
    /// The shortest time to the nearest target viewpoint: `shortest_path_m` at the
    /// chair's top cruise speed (the follower's `cruise_mps`, capped by the governor's
    /// `max_linear_mps`), seconds.
    #[serde(default)]
    pub shortest_time_s: Option<f64>,
    /// This episode's time-SPL term: S · t* / max(t, t*) ([`crate::metrics`]).
    #[serde(default)]
    pub time_spl: f64,
}

impl EpisodeResult {
    /// A failed episode (crash or bad setup), with its seed and why.
    pub fn failed(seed: u64, error: String, wall_s: f64) -> Self {
        Self {
            seed,
            success: false,
            outcome: "error".into(),
            time_s: 0.0,
            path_m: 0.0,
            collisions: 0,
            shortest_path_m: None,
            spl: 0.0,
            valid: true,
            wall_s,
            error: Some(error),
            target_source: None,
            shortest_time_s: None,
            time_spl: 0.0,
        }
    }

    /// An episode whose target has no drivable viewpoint: not run.
    pub fn invalid(seed: u64, reason: String, wall_s: f64) -> Self {
        Self {
            outcome: format!("invalid: {reason}"),
            valid: false,
            error: None,
            ..Self::failed(seed, String::new(), wall_s)
        }
    }
}

fn valid_by_default() -> bool {
    true
}

/// SPL of one episode: S·l / max(p, l).
pub fn spl_term(success: bool, shortest_m: f64, path_m: f64) -> f64 {
    if !success || shortest_m <= 0.0 {
        return if success { 1.0 } else { 0.0 };
    }
    shortest_m / path_m.max(shortest_m)
}

/// The simulated world of the app's mission as generated, for plugins that need the
/// building itself: the simulator's own when it runs one (generating a building again is
/// a fifth of a short episode), else generated here; errors name `plugin`.
pub fn world_for_plugin(
    app: &App,
    plugin: &str,
) -> Result<std::sync::Arc<SimWorld>, garvey_core::CoreError> {
    if let Some(sim) = app.world.get_resource::<garvey_sim::plugin::SimState>() {
        return Ok(sim.generated.clone());
    }
    let err = |message: String| garvey_core::CoreError::Plugin {
        plugin: plugin.into(),
        message,
    };
    let mission = app
        .world
        .get_resource::<ActiveMission>()
        .ok_or_else(|| err("needs a mission (ActiveMission) to know the world".into()))?;
    generate_world(mission, app.world.resource::<Taxonomy>())
        .map(std::sync::Arc::new)
        .map_err(err)
}

/// Generates the mission's world exactly as the simulator does.
pub fn generate_world(mission: &ActiveMission, taxonomy: &Taxonomy) -> Result<SimWorld, String> {
    garvey_sim::plugin::world_for_mission(mission, taxonomy).map_err(|e| e.to_string())
}

/// Shortest drivable path from `start` to any drivable cell within `reach_m` of `target`.
pub fn shortest_path_to_target(
    nav: &NavGrid,
    start: Vec2,
    target: Vec2,
    reach_m: f32,
) -> Option<f64> {
    let field = nav.distance_field(start, 0.8).ok()?;
    let r = (reach_m / nav.resolution_m).ceil() as i64;
    let tc = nav.cell_of(target)?;
    let mut best: Option<f32> = None;
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (tc.0 as i64 + dx, tc.1 as i64 + dy);
            if x < 0 || y < 0 {
                continue;
            }
            let c = (x as usize, y as usize);
            if nav.center_of(c).distance(target) > reach_m {
                continue;
            }
            if let Some(d) = field.to_cell(c) {
                best = Some(best.map_or(d, |b: f32| b.min(d)));
            }
        }
    }
    best.map(f64::from)
}

/// Length of the shortest route the chair's rectangle can drive (the planner's own
/// [`RoutePlanner`], on the floor map) from `start` to a pose within `config.reach_m` of
/// any of `targets` with no wall between them (`wall_between(pose, target)`: a target
/// on a cabinet against a wall is not within reach from the room behind it), metres;
/// `None` when there is none: the targets have no viewpoint.
pub fn target_viewpoint_route_m(
    map: &FloorMap,
    start: Pose2,
    targets: &[Vec2],
    config: &garvey_search::SearchConfig,
    profile: &NavProfile,
    wall_between: &dyn Fn(Vec2, Vec2) -> bool,
) -> Option<f64> {
    let nav = NavGrid::new(&map.grid, profile.clearance_m, false);
    let mut routes = RoutePlanner::new(&nav, profile.footprint_m, config.route);
    targets
        .iter()
        .filter_map(|&t| {
            let reaches = |q: Vec2| !wall_between(q, t);
            route_within_reach(&mut routes, &nav, start, t, config.reach_m, &reaches)
                .map(|r| f64::from(r.length_m()))
        })
        .min_by(f64::total_cmp)
}

fn nearest_m(targets: &[Vec2], p: Vec2) -> f32 {
    targets
        .iter()
        .map(|t| t.distance(p))
        .fold(f32::INFINITY, f32::min)
}

/// Runs one episode with the plugins of `registry`. Errors are setup problems (bad
/// target class, unknown plugin, unreachable start); a crash inside is the caller's to
/// catch.
pub fn run_episode(
    spec: &EpisodeSpec,
    registry: &PluginRegistry,
    taxonomy: &Taxonomy,
) -> Result<EpisodeResult, String> {
    let t0 = Instant::now();
    let text = spec.mission_toml();
    let origin = format!("episode seed {}", spec.seed);
    let mission = Mission::from_toml_str(&text, &origin).map_err(|e| e.to_string())?;
    mission
        .validate(taxonomy, registry)
        .map_err(|e| e.to_string())?;
    let mut app = mission
        .build_app(taxonomy.clone(), registry, spec.seed)
        .map_err(|e| e.to_string())?;
    let world = world_for_plugin(&app, "episode").map_err(|e| e.to_string())?;
    let target_class = taxonomy
        .object_id(&spec.target)
        .map_err(|e| e.to_string())?;
    let targets: Vec<Vec2> = world
        .objects
        .iter()
        .filter(|o| o.class == target_class)
        .map(|o| Vec2::new(o.bbox.center.x, o.bbox.center.y))
        .collect();
    if targets.is_empty() {
        return Err(format!(
            "the world of seed {} holds no `{}`",
            spec.seed, spec.target
        ));
    }
    let cfg = garvey_search::SearchConfig::default();
    // The chair as the mission's navigation layer keeps it.
    let profile = app
        .world
        .get_resource::<NavProfile>()
        .copied()
        .unwrap_or_default();
    let start = Pose2::new(world.start.x, world.start.y, world.start.yaw);
    // Validity and the shortest path are judged on the true plan, whatever map the
    // robot was handed (a robot map may be missing cells the chair can in fact drive).
    // A map built from depth (`map = "depth"`) arrives with the first frames.
    if app.world.get_resource::<FloorMap>().is_none() && spec.map != MapSource::Depth {
        return Err(format!(
            "episode seed {}: the world plugin made no floor map",
            spec.seed
        ));
    }
    let map = world.floor_map(garvey_sim::plugin::MAP_RESOLUTION_M);
    // Only the instances the chair can get within reach of: l is the path to the nearest
    // viewpoint.
    let reachable: Vec<Vec2> = targets
        .iter()
        .copied()
        .filter(|&t| {
            let walls = |a, b| world.wall_between(a, b);
            target_viewpoint_route_m(&map, start, &[t], &cfg, &profile, &walls).is_some()
        })
        .collect();
    if reachable.is_empty() {
        return Ok(EpisodeResult::invalid(
            spec.seed,
            format!(
                "no pose within {} m of any `{}` ({} in the world), with no wall between, is drivable from the start",
                cfg.reach_m,
                spec.target,
                targets.len()
            ),
            t0.elapsed().as_secs_f64(),
        ));
    }
    let limits = app
        .world
        .get_resource::<SafetyLimits>()
        .copied()
        .unwrap_or_default();
    let result = run_app(&mut app, spec.budget_s)?;
    let shortest = {
        let nav = NavGrid::new(&map.grid, profile.clearance_m, false);
        reachable
            .iter()
            .filter_map(|&t| {
                shortest_path_to_target(&nav, Vec2::new(start.x, start.y), t, cfg.reach_m)
            })
            .min_by(f64::total_cmp)
    };
    // Found means found the true target: a detector's false target the chair stopped at
    // is a failure.
    let found_off_m = app
        .world
        .get_resource::<SearchIntent>()
        .and_then(|i| i.found)
        .map(|f| nearest_m(&targets, f.position.truncate()));
    let true_find = found_off_m.is_none_or(|d| d <= FOUND_RADIUS_M);
    let success = matches!(result.outcome, MissionOutcome::Found { .. }) && true_find;
    let outcome = match &result.outcome {
        MissionOutcome::Found { .. } if !true_find => format!(
            "found a false target {:.2} m from the nearest `{}`",
            found_off_m.unwrap_or(f32::INFINITY),
            spec.target
        ),
        MissionOutcome::Found { .. } => "found".to_string(),
        MissionOutcome::NotFound { reason } => format!("not found: {reason}"),
        MissionOutcome::Aborted { reason } => format!("aborted: {reason}"),
    };
    let error = match &result.outcome {
        MissionOutcome::Aborted { reason } => Some(reason.clone()),
        _ => None,
    };
    let shortest_time_s = shortest.map(|l| {
        metrics::shortest_time_s(
            l,
            f64::from(profile.cruise_mps),
            f64::from(limits.max_linear_mps),
        )
    });
    Ok(EpisodeResult {
        seed: spec.seed,
        success,
        outcome,
        time_s: result.time_s,
        path_m: result.path_m,
        collisions: result.collisions,
        shortest_path_m: shortest,
        spl: spl_term(success, shortest.unwrap_or(0.0), result.path_m),
        valid: true,
        wall_s: t0.elapsed().as_secs_f64(),
        error,
        target_source: app.world.get_resource::<TargetOrigin>().cloned(),
        shortest_time_s,
        time_spl: metrics::time_spl_term(success, shortest_time_s.unwrap_or(0.0), result.time_s),
    })
}

/// What ticking an app to its end measured: the mission runner's measures.
pub type AppRun = MissionRun;

/// Ticks `app` until the planner sets an outcome or `budget_s` of mission time is over,
/// with the mission runner's loop ([`run_measured`]), which measures the path from the
/// robot's pose.
pub fn run_app(app: &mut App, budget_s: f64) -> Result<AppRun, String> {
    let budget = BudgetSection {
        time_s: budget_s,
        distance_m: None,
    };
    Ok(run_measured(app, &budget, |_| true))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spl_follows_habitat() {
        assert_eq!(spl_term(false, 5.0, 5.0), 0.0);
        assert_eq!(spl_term(true, 5.0, 10.0), 0.5);
        assert_eq!(spl_term(true, 5.0, 4.0), 1.0);
    }

    /// An 8 m × 6 m room, walled by the grid's edge, with a 4 m × 3 m table in the middle.
    fn room_with_a_big_table() -> FloorMap {
        use garvey_core::ecs::{CellState, OccupancyGrid, RoomGraph};
        let mut grid = OccupancyGrid::filled(Vec2::ZERO, 0.1, 80, 60, CellState::Free);
        for y in 0..60 {
            for x in 0..80 {
                let edge = x == 0 || y == 0 || x == 79 || y == 59;
                let table = (20..60).contains(&x) && (15..45).contains(&y);
                if edge || table {
                    grid.set(x, y, CellState::Occupied);
                }
            }
        }
        FloorMap {
            grid,
            rooms: RoomGraph::default(),
        }
    }

    #[test]
    fn a_target_no_drivable_pose_reaches_has_no_viewpoint() {
        let map = room_with_a_big_table();
        let cfg = garvey_search::SearchConfig::default();
        let start = Pose2::new(1.0, 1.0, 0.0);
        // The table's centre is 1.5 m from its long edges: out of reach from the floor.
        let centre = Vec2::new(4.0, 3.0);
        assert_eq!(
            target_viewpoint_route_m(
                &map,
                start,
                &[centre],
                &cfg,
                &NavProfile::default(),
                &|_, _| false
            ),
            None
        );
        // Near its edge it is in reach; the route is at least the straight-line distance
        // to the reach circle.
        let edge = Vec2::new(4.0, 1.8);
        let l = target_viewpoint_route_m(
            &map,
            start,
            &[edge],
            &cfg,
            &NavProfile::default(),
            &|_, _| false,
        )
        .expect("a viewpoint");
        let direct = f64::from(Vec2::new(1.0, 1.0).distance(edge) - cfg.reach_m);
        assert!(l >= direct - 0.05 && l < 6.0, "{l} vs {direct}");
        // Of several instances, the reachable one counts.
        assert_eq!(
            target_viewpoint_route_m(
                &map,
                start,
                &[centre, edge],
                &cfg,
                &NavProfile::default(),
                &|_, _| false
            ),
            Some(l)
        );
    }

    #[test]
    fn mission_text_parses() {
        let spec = EpisodeSpec {
            building: BuildingKind::Apartment,
            seed: 3,
            target: "keys".into(),
            budget_s: 300.0,
            planner: "indirect".into(),
            perception: "oracle".into(),
            viewpoint: "nbv".into(),
            scene: "oracle".into(),
            world: "sim".into(),
            map: Default::default(),
            map_defects: None,
            camera: None,
            placement: Default::default(),
            start: Default::default(),
        };
        let m = Mission::from_toml_str(&spec.mission_toml(), "t").unwrap();
        assert!(
            !spec.mission_toml().contains("placement"),
            "the defaults are left out"
        );
        assert_eq!(m.file.mission.seed, 3);
        assert_eq!(m.plugin_settings("planner", "x").name, "indirect");
        assert_eq!(m.file.robot.camera, CameraSection::default());
        let camera = CameraSection {
            width: 640,
            height: 480,
            ..CameraSection::default()
        };
        let spec = EpisodeSpec {
            camera: Some(camera),
            ..spec
        };
        let m = Mission::from_toml_str(&spec.mission_toml(), "t").unwrap();
        assert_eq!(m.file.robot.camera, camera);
        // A lost target and a random start reach the simulator's settings.
        let spec = EpisodeSpec {
            placement: TargetPlacement::Lost,
            start: StartPlace::RandomRoom,
            ..spec
        };
        let sim_of = |spec: &EpisodeSpec| {
            let m = Mission::from_toml_str(&spec.mission_toml(), "t").unwrap();
            let active = ActiveMission {
                file: m.file,
                seed: 3,
                origin: "t".into(),
            };
            garvey_sim::plugin::SimPluginConfig::of_mission(&active).unwrap()
        };
        let sim = sim_of(&spec);
        assert_eq!(sim.placement, TargetPlacement::Lost);
        assert_eq!(sim.start, StartPlace::RandomRoom);
        // Oracle perception reads no colour, so the simulator shades none; the models do.
        assert!(!sim.render.colour);
        let onnx = EpisodeSpec {
            perception: "onnx".into(),
            ..spec
        };
        assert!(sim_of(&onnx).render.colour);
    }
}
