//! [`SearchPlugin`]: the search runner behind the planner slot. It runs whichever
//! [`SearchPolicy`] the slot names (`planner = "indirect" | "exhaustive" | "frontier" |
//! "random"`, or one registered by another crate with `PluginRegistry::register_policy`).
//!
//! - `Stage::Understand`: folds detected support surfaces, the new frame's negative
//!   evidence and the rooms' scene beliefs into the target belief (core's
//!   [`TargetBelief`] resource, plus the detail in [`SearchRuntime`]).
//! - `PlannerSet`: picks the next action, plans a route the chair's footprint can drive
//!   ([`garvey_nav::route`], the global planner) and asks the navigation layer to drive it,
//!   to turn in place or to stand still (core's [`NavRequest`]).
//! - `NavFeedbackSet`: reads what the navigation layer did this tick ([`NavFeedback`]):
//!   arrived (dwell to look around or inspect), blocked, off the route or stalled (replan
//!   from where the chair is), and ends the mission: found (stopped within reach, facing
//!   the target) or not found with a reason.
//!
//! The runner never writes a `DriveRequest`: the navigation plugin does, in `NavSet`, and
//! the safety governor in `Act` checks it.
//! What the viewpoint selector and reports read is published in core's contracts:
//! [`SearchIntent`] (the action under way, the target once found) and [`SearchView`]
//! (coverage, surfaces, the detection model).

use crate::belief::{BeliefSnapshot, TargetBeliefModel};
use crate::frontier::{self, Frontier, FrontierConfig};
use crate::planner::{self, ActionKind, Candidate, CandidateInputs, PlannerConfig};
use crate::priors::{PriorsOverride, ScenePriors};
use bevy_ecs::prelude::*;
use garvey_core::CoreError;
use garvey_core::coverage::CoverageGrid;
use garvey_core::detection_model::{CameraView, DetectionModel};
use garvey_core::ecs::{
    CameraControl, DetectedObject, FloorMap, FollowRoute, FoundTarget, IntendedAction, LatestFrame,
    LiveObstacles, MissionClock, MissionEnded, MissionOutcome, MissionStatus, NavCommand,
    NavFeedback, NavProfile, NavRequest, NavStatus, NavigationGoal, ObjectId, PanTiltState, Robot,
    RobotPose, Room, RoomId, SceneBelief, SearchGoal, SearchIntent, SearchPhase, SearchView,
    SurfaceBelief, TargetBelief, TargetFound, TargetOrigin,
};
use garvey_core::ecs::{CellState, Leg, MapOrigin, OccupancyGrid, Route};
use garvey_core::frames::Pose2;
use garvey_core::frames::wrap_angle;
use garvey_core::mission::ActiveMission;
use garvey_core::plugin::{Plugin, PluginRegistry, PluginSettings};
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, NavFeedbackSet, PlannerSet, PolicyView, SearchPolicy, Stage};
use garvey_nav::nav_grid::{DistanceField, NavError, NavGrid};
use garvey_nav::route::{RouteConfig, RouteGoal, RoutePlanner, blocked_ahead};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Settings of the planner slot (`[plugins.planner]` in a mission file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchConfig {
    /// A priors file other than the embedded `assets/priors.toml`.
    pub priors_file: Option<PathBuf>,
    /// Overrides of single priors for the mission's target (must still sum to one).
    pub priors: Option<PriorsOverride>,
    /// Actions looked ahead by the indirect planner (shorthand for `planning.horizon`).
    pub horizon: Option<usize>,
    /// Re-evaluate the current action this often while travelling, seconds.
    pub replan_every_s: f64,
    /// Switch to a new action only when its gain per second beats the current one's by
    /// this factor.
    pub switch_factor: f32,
    /// The target is within reach when base_link is this close to it, metres.
    pub reach_m: f32,
    /// Give up on an action after being blocked this long, seconds.
    pub blocked_timeout_s: f64,
    /// Seed of the random planner (mixed with the mission seed).
    pub seed: u64,
    /// Candidate scoring and dwell times.
    pub planning: PlannerConfig,
    /// Footprint-aware route planning.
    pub route: RouteConfig,
    /// The detection-probability model.
    pub detection: DetectionModel,
    /// Where the perception reports its target detector's measured recall of the target
    /// class (`TargetOrigin::measured_recall`), the detection model's `base_rate` becomes
    /// that recall (within `MIN_CALIBRATED_BASE_RATE..=detection.base_rate`), so a look
    /// that saw nothing counts for what the detector achieves, not for the simulator
    /// truth's rate; `false` keeps `detection.base_rate` as configured.
    pub calibrate_detection: bool,
    /// The runner's own tuning: replanning, switching, passes, trail, fallbacks.
    pub tuning: SearchTuning,
    /// Frontier exploration, where the map is being built as the chair drives.
    pub frontier: FrontierConfig,
    /// A search policy's own settings (`[plugins.planner.policy]`), read by the policy
    /// (`PluginSettings::section("policy")`); the built-in ones need none.
    pub policy: Option<toml::Table>,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            priors_file: None,
            priors: None,
            horizon: None,
            replan_every_s: 2.0,
            switch_factor: 1.3,
            reach_m: 1.2,
            blocked_timeout_s: 4.0,
            seed: 0,
            planning: PlannerConfig::default(),
            route: RouteConfig::default(),
            detection: DetectionModel::default(),
            calibrate_detection: true,
            tuning: SearchTuning::default(),
            frontier: FrontierConfig::default(),
            policy: None,
        }
    }
}

/// The search runner's tuning (`[plugins.planner.tuning]`), the same for every policy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchTuning {
    /// An action left for another while travelling is not switched back to for this long,
    /// mission seconds (two surfaces either side of a doorway had the chair shuttle).
    pub switch_back_after_s: f64,
    /// No look-around from here is offered within this distance of a pose the chair
    /// looked around from before, metres.
    pub look_here_spacing_m: f32,
    /// Routes re-planned for one action before it is given up.
    pub max_replans: u32,
    /// A tight route keeps this much more than the footprint guard's margin, metres.
    pub tight_route_extra_m: f32,
    /// Search passes after the first, each doubting the negative evidence so far.
    pub max_passes: u32,
    /// What a new pass keeps of the detection probabilities already achieved.
    pub pass_keep: f32,
    /// How far beyond its footprint's half-diagonal a surface may be inspected from when
    /// its inspection pose is out of the chair's reach, metres.
    pub inspect_fallback_m: f32,
    /// Approaches to a found target planned before it counts as unreachable.
    pub max_approaches: u32,
    /// Confirmed targets no route reaches that are set aside, the search going on,
    /// before the next one ends the mission as unreachable. A detector's confirmation
    /// can be false (a phone-like thing on a shelf no pose reaches); on 10 office
    /// episodes on the models, 5 of 7 failures were a search ended by one.
    pub max_set_aside: u32,
    /// Trail points are kept this far apart, metres.
    pub trail_step_m: f32,
    /// Trail points kept (a point every 0.2 m or 20° of turning).
    pub trail_len: usize,
    /// How far back along its trail the chair may back out, metres.
    pub retrace_max_m: f32,
    /// How long the chair holds still to confirm a glimpsed target, seconds: the pan-tilt
    /// slews to it and a few frames at the camera rate see it (or not).
    pub verify_look_s: f64,
    /// A spot whose look confirmed nothing is not looked at again for this long, seconds.
    pub verify_again_after_s: f64,
    /// Within reach of a confirmed target the detector has not seen again since the frame
    /// that confirmed it, the chair holds still this long, the camera on it, for the
    /// detector to see it again before the mission counts it found, seconds; 0 ends at
    /// once. One not seen again while in view in at least half the frames is
    /// rejected as false, and the search goes on (a detector's confirmation from afar
    /// can be a look-alike, which it tells apart from near). Skipped where the target
    /// is the simulator's truth (`TargetOrigin::simulator_truth`), which has none.
    pub arrival_look_s: f64,
    /// Turn rate of a look-around without a pan-tilt unit (the base turns), rad/s.
    pub look_around_turn_rps: f32,
    /// An inspection begins once the chair faces the surface within this, radians.
    pub face_tolerance_rad: f32,
    /// A chair stalled this close to its goal (metres of route left) dwells from there.
    pub stall_dwell_within_m: f32,
    /// An action is given up after this many times its planned cost, plus
    /// `action_timeout_extra_s` (stuck in a corner).
    pub action_timeout_factor: f64,
    /// See `action_timeout_factor`, seconds.
    pub action_timeout_extra_s: f64,
}

impl Default for SearchTuning {
    fn default() -> Self {
        Self {
            switch_back_after_s: 30.0,
            look_here_spacing_m: 1.5,
            max_replans: 3,
            tight_route_extra_m: 0.015,
            max_passes: 2,
            pass_keep: 0.5,
            inspect_fallback_m: 1.3,
            max_approaches: 4,
            max_set_aside: 3,
            trail_step_m: 0.2,
            trail_len: 100,
            retrace_max_m: 2.5,
            verify_look_s: 2.5,
            verify_again_after_s: 60.0,
            arrival_look_s: 3.0,
            look_around_turn_rps: 0.6,
            face_tolerance_rad: 0.15,
            stall_dwell_within_m: 0.8,
            action_timeout_factor: 3.0,
            action_timeout_extra_s: 30.0,
        }
    }
}

impl SearchConfig {
    /// The planner slot's settings, checked.
    pub fn from_settings(settings: &PluginSettings) -> Result<Self, CoreError> {
        moved_to_navigation(settings)?;
        let mut config: SearchConfig = settings.parse()?;
        if let Some(h) = config.horizon {
            if !(1..=4).contains(&h) {
                return Err(CoreError::Invalid {
                    origin: format!("{} [plugins.planner]", settings.origin),
                    message: format!("horizon must be 1..=4, got {h}"),
                });
            }
            config.planning.horizon = h;
        }
        Ok(config)
    }
}

/// Settings that were the planner's and are the navigation slot's now: said so, with
/// where they go, rather than as unknown fields.
fn moved_to_navigation(settings: &PluginSettings) -> Result<(), CoreError> {
    let tuning_off_route = settings
        .table
        .get("tuning")
        .and_then(|t| t.as_table())
        .is_some_and(|t| t.contains_key("off_route_m"));
    let moved: Vec<&str> = ["clearance_m", "guard", "follower", "depth_obstacles"]
        .into_iter()
        .filter(|k| settings.table.contains_key(*k))
        .chain(tuning_off_route.then_some("tuning.off_route_m"))
        .collect();
    match moved.first() {
        None => Ok(()),
        Some(first) => Err(CoreError::Invalid {
            origin: format!("{} [plugins.planner]", settings.origin),
            message: format!(
                "`{first}` is a setting of the navigation layer now: put it under \
                 [plugins.navigation] (as `{}`)",
                first.trim_start_matches("tuning.")
            ),
        }),
    }
}

/// What the robot is doing for the current action.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Driving to the action's pose.
    Travel,
    /// Looking around or inspecting, since this time; `turned_rad` for base turns.
    Dwell {
        /// Start, mission seconds.
        since_s: f64,
        /// Accumulated base rotation, radians (look-around without pan-tilt).
        turned_rad: f32,
        /// Last yaw, for accumulating the turn.
        last_yaw: f32,
    },
}

/// The action being carried out.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveAction {
    /// The chosen candidate (its pose where the chair is really going: for a surface
    /// whose inspection pose it cannot reach, the nearest it can).
    pub candidate: Candidate,
    /// The pose the planner valued the action from: where it will promise the same
    /// view from next time.
    pub promised_pose: Pose2,
    /// Its route, and the id the navigation layer knows it by.
    pub route: Route,
    /// The id of `route` in [`NavRequest`]s.
    pub route_id: u64,
    /// Routes re-planned from where the chair was (off the route or stalled).
    pub replans: u32,
    /// Phase.
    pub phase: Phase,
    /// Since when the follower has been blocked, mission seconds.
    pub blocked_since_s: Option<f64>,
    /// When it was chosen.
    pub started_s: f64,
}

/// The search runner's state, public so reports and evaluation can read it (plugins read
/// the contracts, [`SearchIntent`] and [`SearchView`], instead).
#[derive(Resource)]
pub struct SearchRuntime {
    /// Which planner.
    pub policy: Box<dyn SearchPolicy>,
    /// Settings.
    pub config: SearchConfig,
    /// The target's priors.
    pub priors: ScenePriors,
    /// Drivable space (the global planner's grid, inflated as the navigation layer's).
    pub nav: NavGrid,
    /// What the navigation layer keeps to: footprint, guard margin, clearance.
    pub profile: NavProfile,
    /// The id the next route gets.
    pub next_route_id: u64,
    /// What this tick's request asked of the navigation layer, for the feedback step.
    awaiting: Awaiting,
    /// Metres left of the current route, as the navigation layer last said.
    pub remaining_m: f32,
    /// Surfaces and their evidence.
    pub belief: TargetBeliefModel,
    /// The current posterior.
    pub snapshot: BeliefSnapshot,
    /// Vantage pose per reachable room.
    pub vantages: BTreeMap<RoomId, Pose2>,
    /// Rooms no vantage pose could be reached in.
    pub unreachable_rooms: Vec<RoomId>,
    /// Fallback vantage poses per room (inside its doorways), tried from the back when
    /// no route reaches the current one.
    pub entries: BTreeMap<RoomId, Vec<Pose2>>,
    /// Look-arounds done per room.
    pub looks: BTreeMap<RoomId, u32>,
    /// Inspections done per surface.
    pub inspections: BTreeMap<ObjectId, u32>,
    /// How well each inspected surface was seen against what the detection model expected
    /// from the inspection pose (achieved / expected detection probability, at most 1):
    /// occlusion the model cannot know of. The planner scales that surface's expected
    /// detection probabilities by it, so a surface half hidden behind a chair is not driven
    /// back to for the view the model keeps promising (see
    /// `planner::seen_as_expected_after_inspection`).
    pub seen_as_expected: BTreeMap<ObjectId, f32>,
    /// Per surface, the directions from its centre of the poses whose inspection gave less
    /// than `planner::HIDDEN_SIDE_SHARE` of the expectation: hidden from that side. Kept
    /// across search passes (the furniture in the way stays).
    pub hidden_sides: BTreeMap<ObjectId, Vec<Vec2>>,
    /// The current action.
    pub current: Option<ActiveAction>,
    /// Approach to the found target, and its route id.
    pub approach: Option<(u64, Route)>,
    /// Approaches planned so far.
    pub approach_attempts: u32,
    /// Approach poses the chair stalled on the way to (no safe way on): not tried again.
    pub approach_blocked: Vec<Vec2>,
    /// Search passes begun after the first (see `SearchTuning::max_passes`).
    pub passes: u32,
    /// Routes the footprint can drive.
    pub routes: RoutePlanner,
    /// The target, once confirmed.
    pub found: Option<FoundTarget>,
    /// Confirmed targets no route reached, set aside: nothing within
    /// [`SET_ASIDE_RADIUS_M`] of one is confirmed or looked at again.
    pub set_aside: Vec<Vec3>,
    /// Per set-aside target, the known free cells within reach of it when it was set
    /// aside: once a map built as the chair drives holds more floor there, it is let go
    /// (see [`release_set_aside`]).
    pub set_aside_floor: Vec<usize>,
    /// Where set-aside targets were let go: one set aside there again does not count
    /// against `max_set_aside` again.
    pub released: Vec<Vec3>,
    /// Distinct spots set aside so far (what `max_set_aside` limits).
    pub set_aside_spots: u32,
    /// A target glimpsed in fewer frames than confirm it: where, and since when the chair
    /// has held still to look at it.
    pub verifying: Option<(Vec3, f64)>,
    /// Spots whose look timed out without a confirmation, and when: not looked at again
    /// for `SearchTuning::verify_again_after_s`.
    pub verified_false: Vec<(Vec3, f64)>,
    /// The close look from within reach of the found target, under way.
    pub arrival_look: Option<ArrivalLook>,
    /// Confirmed targets the close look did not see again, and when: not confirmed again
    /// for `SearchTuning::verify_again_after_s` (infinity: rejected twice there, never).
    pub rejected: Vec<(Vec3, f64)>,
    /// Whether the found target gets a close look (not where it is the simulator's truth).
    pub looks_on_arrival: bool,
    /// The found target was detected again after the frame that confirmed it (on the
    /// way to it, or in the close look): it needs no more looking at.
    pub found_seen_again: bool,
    /// Stamp of the last frame folded in.
    pub last_frame_s: Option<f64>,
    /// The [`LiveObstacles`] generation folded into `nav`.
    pub live_obstacles_generation: u64,
    /// Live obstacles changed since the current route was last checked against them.
    pub live_obstacles_changed: bool,
    /// The live obstacles last folded in (cell centres), put back when the map changes.
    pub live_obstacles: Option<Vec<Vec2>>,
    /// Floor map updates taken since the start.
    pub map_updates: u32,
    /// Whether the map is being built as the chair drives (`MapOrigin::grows`).
    pub map_grows: bool,
    /// The floor map's grid as last taken, unknown cells and all: where its frontiers are.
    pub known: OccupancyGrid,
    /// Frontier centres explored: not explored again (`FrontierConfig::explored_radius_m`).
    pub explored: Vec<Vec2>,
    /// Frontiers no route reached: tried again after the next map update (the chair
    /// stood where no route left, or the map lacked the floor), given up after
    /// `FRONTIER_ROUTE_FAILURES`.
    pub frontier_failures: Vec<FrontierFailure>,
    /// The approach under way drives to the frontier nearest a target that no route
    /// reaches yet, not to the target.
    pub approach_to_frontier: bool,
    /// Such approaches so far (at most `FRONTIER_APPROACHES`).
    pub frontier_approaches: u32,
    /// No approach to the target on the map as it was: the update count it waits past,
    /// and how many times it has waited.
    pub approach_waits_for_map: Option<(u32, u32)>,
    /// Last time the current action was re-evaluated.
    pub last_replan_s: f64,
    /// Actions chosen so far, with the time (for reports).
    pub decisions: Vec<(f64, String)>,
    /// Since when the chair has made no progress (moved 0.15 m or turned 0.3 rad) while
    /// it should be driving, mission seconds; the pose it is measured from.
    pub stalled_since_s: Option<f64>,
    /// The pose progress is measured from.
    progress_anchor: Option<Pose2>,
    /// Actions given up because the chair found no safe way on, and how often.
    pub stall_failures: BTreeMap<ActionKind, u32>,
    /// Where the chair looked around from (vantage poses and `LookHere`s, chosen or
    /// done): no `LookHere` is offered within `SearchTuning::look_here_spacing_m` of them.
    pub looked_from: Vec<Vec2>,
    /// The floor plan's rooms and doorways.
    pub rooms: garvey_core::ecs::RoomGraph,
    /// Actions left for another while travelling, and when: not switched back to for
    /// `SearchTuning::switch_back_after_s`.
    pub left_actions: Vec<(ActionKind, f64)>,
    /// Poses the chair has driven through, oldest first, about `SearchTuning::trail_step_m` apart:
    /// the way back out of a gap no new route leaves (see `retrace_then_plan`).
    pub trail: std::collections::VecDeque<Pose2>,
    /// Where a back-out under way ends: the trail records nothing until the chair is
    /// there, since what it drives through are the trail's own points in reverse (a
    /// trail that recorded them led a second back-out into the gap again).
    pub retrace_to: Option<Vec2>,
}

/// A frontier no route has reached so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontierFailure {
    /// Its centre when a route last failed, map metres.
    pub center: Vec2,
    /// Routes that failed.
    pub routes_failed: u32,
    /// The map update (`SearchRuntime::map_updates`) of the last failure.
    pub map_update: u32,
}

/// The search runner, with the policy it runs.
pub struct SearchPlugin {
    /// The policy, until `build` hands it to the world.
    policy: std::sync::Mutex<Option<Box<dyn SearchPolicy>>>,
    /// Its name.
    name: String,
    /// Settings.
    pub config: SearchConfig,
}

impl SearchPlugin {
    /// The role this plugin fills.
    pub const ROLE: &'static str = garvey_core::plugin::PLANNER_ROLE;

    /// The runner for `policy`, from the planner slot's settings.
    pub fn from_settings(
        policy: Box<dyn SearchPolicy>,
        settings: &PluginSettings,
    ) -> Result<Self, CoreError> {
        Ok(Self::new(policy, SearchConfig::from_settings(settings)?))
    }

    /// The runner for `policy` with these settings.
    pub fn new(policy: Box<dyn SearchPolicy>, config: SearchConfig) -> Self {
        Self {
            name: policy.name().to_string(),
            policy: std::sync::Mutex::new(Some(policy)),
            config,
        }
    }
}

/// Registers the search runner and the built-in policies (`indirect`, `exhaustive`,
/// `frontier`, `random`) under the role `planner`.
pub fn register(registry: &mut PluginRegistry) {
    registry.set_policy_runner(|policy, s| {
        Ok(Box::new(SearchPlugin::from_settings(policy, s)?) as Box<dyn Plugin>)
    });
    crate::policies::register(registry);
}

impl Plugin for SearchPlugin {
    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        // Check what can be checked now: the target and the priors.
        let taxonomy = app.world.resource::<Taxonomy>().clone();
        if let Some(goal) = app.world.get_resource::<SearchGoal>() {
            let name = taxonomy.object_name(goal.target).to_string();
            ScenePriors::load(
                &taxonomy,
                &name,
                self.config.priors_file.as_deref(),
                self.config.priors.as_ref(),
                "[plugins.planner] priors",
            )
            .map_err(|e| CoreError::Plugin {
                plugin: self.name.clone(),
                message: e.to_string(),
            })?;
        }
        let policy = self
            .policy
            .lock()
            .map_err(|_| CoreError::Plugin {
                plugin: self.name.clone(),
                message: "the policy's lock was poisoned".into(),
            })?
            .take()
            .ok_or_else(|| CoreError::Plugin {
                plugin: self.name.clone(),
                message: "built twice: a search runner runs its policy in one app".into(),
            })?;
        app.insert_resource(PendingSearch {
            policy: Some(policy),
            config: self.config.clone(),
        });
        app.init_resource::<TargetBelief>();
        app.init_resource::<CameraControl>();
        app.init_resource::<SearchIntent>();
        app.add_systems(Stage::Understand, update_target_belief);
        app.add_systems_in_set(PlannerSet, plan_and_request);
        app.add_systems_in_set(NavFeedbackSet, (follow_up, publish_intent).chain());
        Ok(())
    }
}

/// The lowest base rate calibration gives: a detector that measured (almost) nothing for
/// the target would make every inspection worthless to the planner, which would then
/// stop inspecting.
pub const MIN_CALIBRATED_BASE_RATE: f32 = 0.1;

/// The detection model's base rate calibrated to the detector that reports the target:
/// its measured recall of `target`, within `MIN_CALIBRATED_BASE_RATE..=` the configured
/// rate. `None` (the configured rate stays) when calibration is off, or the origin is
/// the simulator's truth or measured no recall of the target.
pub fn calibrated_base_rate(
    config: &SearchConfig,
    origin: Option<&TargetOrigin>,
    target: &str,
) -> Option<f32> {
    let origin = origin.filter(|o| config.calibrate_detection && !o.simulator_truth)?;
    let recall = *origin.measured_recall.get(target)?;
    let ceiling = config.detection.base_rate.max(MIN_CALIBRATED_BASE_RATE);
    Some(recall.clamp(MIN_CALIBRATED_BASE_RATE, ceiling))
}

/// The plugin's settings until the map and robot exist.
#[derive(Resource)]
struct PendingSearch {
    policy: Option<Box<dyn SearchPolicy>>,
    config: SearchConfig,
}

/// Builds the runtime and the view it publishes once the map, the goal and the robot are
/// there. Errors are the mission's clear "cannot start" reasons.
#[allow(clippy::too_many_arguments)]
pub fn init_runtime(
    mut policy: Box<dyn SearchPolicy>,
    config: SearchConfig,
    profile: NavProfile,
    taxonomy: &Taxonomy,
    goal: &SearchGoal,
    map: &FloorMap,
    start: Pose2,
    seed: u64,
) -> Result<(SearchRuntime, SearchView), String> {
    let target = taxonomy.object_name(goal.target).to_string();
    let priors = ScenePriors::load(
        taxonomy,
        &target,
        config.priors_file.as_deref(),
        config.priors.as_ref(),
        "[plugins.planner] priors",
    )
    .map_err(|e| e.to_string())?;
    let nav = NavGrid::new(&map.grid, profile.clearance_m, false);
    let RoomPoses {
        vantages,
        unreachable_rooms,
        entries,
    } = room_poses(&nav, map, start, &config, profile.clearance_m)?;
    let routes = RoutePlanner::new(&nav, profile.footprint_m, config.route);
    policy.start(seed);
    let view = SearchView {
        coverage: CoverageGrid::new(map, 0.2),
        surfaces: Vec::new(),
        elsewhere: BTreeMap::new(),
        detection: config.detection,
    };
    let runtime = SearchRuntime {
        routes,
        profile,
        next_route_id: 0,
        awaiting: Awaiting::Nothing,
        remaining_m: 0.0,
        policy,
        priors,
        nav,
        belief: TargetBeliefModel::default(),
        snapshot: BeliefSnapshot::default(),
        vantages,
        unreachable_rooms,
        entries,
        looks: BTreeMap::new(),
        inspections: BTreeMap::new(),
        seen_as_expected: BTreeMap::new(),
        hidden_sides: BTreeMap::new(),
        current: None,
        approach: None,
        approach_attempts: 0,
        approach_blocked: Vec::new(),
        passes: 0,
        found: None,
        set_aside: Vec::new(),
        set_aside_floor: Vec::new(),
        released: Vec::new(),
        set_aside_spots: 0,
        verifying: None,
        verified_false: Vec::new(),
        arrival_look: None,
        rejected: Vec::new(),
        looks_on_arrival: true,
        found_seen_again: false,
        last_frame_s: None,
        live_obstacles_generation: 0,
        live_obstacles_changed: false,
        live_obstacles: None,
        map_updates: 0,
        map_grows: false,
        known: map.grid.clone(),
        explored: Vec::new(),
        frontier_failures: Vec::new(),
        approach_to_frontier: false,
        frontier_approaches: 0,
        approach_waits_for_map: None,
        last_replan_s: f64::MIN,
        decisions: Vec::new(),
        stalled_since_s: None,
        progress_anchor: None,
        stall_failures: BTreeMap::new(),
        trail: std::collections::VecDeque::new(),
        retrace_to: None,
        looked_from: Vec::new(),
        rooms: map.rooms.clone(),
        left_actions: Vec::new(),
        config,
    };
    Ok((runtime, view))
}

/// How many map updates an approach that found no route waits for before it drives
/// towards the frontier nearest the target (a map built from depth: 2 s each).
const APPROACH_MAP_WAITS: u32 = 5;

/// Drives towards the frontier nearest a target no route reaches, before the target
/// counts as unreachable.
const FRONTIER_APPROACHES: u32 = 4;

/// A route to the frontier nearest the target `t`, ending facing it, where the map is
/// being built and that frontier is nearer the target than the chair by half a metre.
fn route_towards_frontier(rt: &mut SearchRuntime, pose: Pose2, t: Vec2) -> Option<Route> {
    if !rt.map_grows || rt.frontier_approaches >= FRONTIER_APPROACHES {
        return None;
    }
    let p = Vec2::new(pose.x, pose.y);
    let field = rt.nav.distance_field(p, 0.8).ok()?;
    let here = p.distance(t);
    let nearest = frontier::frontiers(
        &rt.known,
        &rt.nav,
        &field,
        &[],
        &rt.config.frontier,
        rt.config.planning.turn_clearance_m,
    )
    .into_iter()
    .filter(|f| f.goal.distance(t) < here - 0.5)
    .min_by(|a, b| a.center.distance(t).total_cmp(&b.center.distance(t)))?;
    let d = t - nearest.goal;
    let route = plan_route(rt, pose, nearest.goal, Some(d.y.atan2(d.x))).ok()?;
    rt.frontier_approaches += 1;
    rt.approach_to_frontier = true;
    Some(route)
}

/// Where each room of a map is looked around from, from the chair at `start`.
struct RoomPoses {
    vantages: BTreeMap<RoomId, Pose2>,
    unreachable_rooms: Vec<RoomId>,
    entries: BTreeMap<RoomId, Vec<Pose2>>,
}

/// Each room's vantage pose (or its being unreachable) and the poses just inside its
/// doorways; an error when the chair cannot reach any room from `start`.
fn room_poses(
    nav: &NavGrid,
    map: &FloorMap,
    start: Pose2,
    config: &SearchConfig,
    clearance_m: f32,
) -> Result<RoomPoses, String> {
    let start_xy = Vec2::new(start.x, start.y);
    let field = nav.distance_field(start_xy, 0.6).map_err(|e| match e {
        NavError::StartBlocked { .. } => format!("unreachable start pose: {e}"),
        other => other.to_string(),
    })?;
    let mut out = RoomPoses {
        vantages: BTreeMap::new(),
        unreachable_rooms: Vec::new(),
        entries: BTreeMap::new(),
    };
    for room in &map.rooms.rooms {
        let mut poses = planner::door_entry_poses(nav, room, &map.rooms.doorways);
        poses.reverse();
        out.entries.insert(room.id, poses);
        match planner::vantage_pose(nav, &field, room, config.planning.turn_clearance_m) {
            Some(p) => {
                out.vantages.insert(room.id, p);
            }
            None => out.unreachable_rooms.push(room.id),
        }
    }
    if out.vantages.is_empty() {
        return Err(format!(
            "unreachable start pose ({:.2}, {:.2}): no room can be reached from it with {} m clearance",
            start.x, start.y, clearance_m
        ));
    }
    Ok(out)
}

/// The floor map was replaced (a `/map` update, a map that grew): the grid, the route
/// planner and the rooms' poses are made again from it, the live obstacles put back and
/// the coverage carried over by map point; the evidence (surfaces, looks, inspections)
/// stays, room ids being kept stable by the map's source. The action under way gets a
/// new route, or is given up when none is left. A map the chair cannot reach any room of
/// from where it stands is not taken (the old one stays) and is reported.
fn adopt_map(rt: &mut SearchRuntime, view: &mut SearchView, map: &FloorMap, pose: Pose2, now: f64) {
    let mut nav = NavGrid::new(&map.grid, rt.profile.clearance_m, false);
    let poses = match room_poses(&nav, map, pose, &rt.config, rt.profile.clearance_m) {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("map update not taken: {e}");
            return;
        }
    };
    if let Some(live) = rt.live_obstacles.as_ref() {
        nav.set_live_obstacle_points(live);
    }
    rt.routes = RoutePlanner::new(&nav, rt.profile.footprint_m, rt.config.route);
    rt.nav = nav;
    rt.vantages = poses.vantages;
    rt.unreachable_rooms = poses.unreachable_rooms;
    rt.entries = poses.entries;
    rt.rooms = map.rooms.clone();
    rt.known = map.grid.clone();
    view.coverage = view.coverage.carried_over(map);
    rt.map_updates += 1;
    release_set_aside(rt, now);
    tracing::debug!(
        rooms = map.rooms.rooms.len(),
        unreachable = rt.unreachable_rooms.len(),
        "search on the updated floor map"
    );
    if rt.current.is_some() {
        reroute_current(rt, pose, now);
    }
}

/// Whether live obstacles that changed since the last check (a moved chair, a person)
/// now stand on what is left of the current route: then it needs a new one, around them.
fn live_obstacle_on_route(rt: &mut SearchRuntime, pose: Pose2) -> bool {
    if !std::mem::take(&mut rt.live_obstacles_changed) {
        return false;
    }
    let blocked = rt.current.as_ref().is_some_and(|a| {
        blocked_ahead(
            &rt.nav,
            &a.route,
            pose,
            rt.profile.footprint_m,
            rt.profile.guard_margin_m,
        )
    });
    if blocked {
        tracing::debug!("a live obstacle stands on the route: a new one around it");
    }
    blocked
}

/// The navigation layer's live obstacles, when they changed, replace those in the
/// planner's grid; the route cache is then stale, and the current route is checked again
/// in the travel step.
fn fold_in_live_obstacles(rt: &mut SearchRuntime, live: &LiveObstacles) {
    if live.generation == rt.live_obstacles_generation {
        return;
    }
    rt.live_obstacles_generation = live.generation;
    rt.live_obstacles = Some(live.points.clone());
    if rt.nav.set_live_obstacle_points(&live.points) {
        rt.routes.invalidate();
        rt.live_obstacles_changed = true;
    }
}

fn end_mission(
    status: &mut MissionStatus,
    ended: &mut MessageWriter<MissionEnded>,
    outcome: MissionOutcome,
) {
    if status.outcome.is_none() {
        tracing::info!(?outcome, "search ended");
        status.outcome = Some(outcome.clone());
        ended.write(MissionEnded { outcome });
    }
}

/// `Understand`: surfaces, negative evidence, posterior.
#[allow(clippy::too_many_arguments)]
fn update_target_belief(
    mut commands: Commands,
    pending: Option<ResMut<PendingSearch>>,
    (runtime, view, mut intent): (
        Option<ResMut<SearchRuntime>>,
        Option<ResMut<SearchView>>,
        ResMut<SearchIntent>,
    ),
    taxonomy: Res<Taxonomy>,
    goal: Option<Res<SearchGoal>>,
    map: Option<Res<FloorMap>>,
    mission: Option<Res<ActiveMission>>,
    (frame, live, origin): (
        Res<LatestFrame>,
        Option<Res<LiveObstacles>>,
        Option<Res<MapOrigin>>,
    ),
    clock: Res<MissionClock>,
    robots: Query<&RobotPose, With<Robot>>,
    objects: Query<&DetectedObject>,
    rooms: Query<(&Room, &SceneBelief)>,
    mut belief_out: ResMut<TargetBelief>,
    mut status: ResMut<MissionStatus>,
    mut ended: MessageWriter<MissionEnded>,
    (profile, target_origin): (Option<Res<NavProfile>>, Option<Res<TargetOrigin>>),
) {
    if status.is_over() {
        return;
    }
    let (Some(goal), Some(map)) = (goal, map) else {
        return;
    };
    let Some(pose) = robots.iter().next() else {
        return;
    };
    let (mut runtime, mut view) = match (runtime, view) {
        (Some(r), Some(v)) => (r, v),
        _ => {
            let Some(mut pending) = pending else { return };
            // A map still being built may not yet hold a room the chair can reach from
            // where it stands (the first frames): wait for one that does.
            let profile_now = profile.as_deref().copied().unwrap_or_default();
            if origin.as_ref().is_some_and(|o| o.grows)
                && let Err(e) = room_poses(
                    &NavGrid::new(&map.grid, profile_now.clearance_m, false),
                    &map,
                    pose.0,
                    &pending.config,
                    profile_now.clearance_m,
                )
            {
                tracing::debug!("waiting for the map to grow: {e}");
                return;
            }
            let Some(policy) = pending.policy.take() else {
                return;
            };
            let seed = mission.as_ref().map_or(0, |m| m.seed);
            let mut config = pending.config.clone();
            let target = taxonomy.object_name(goal.target);
            if let Some(rate) = calibrated_base_rate(&config, target_origin.as_deref(), target) {
                tracing::info!(
                    "detection model calibrated to the target detector: base rate {rate:.2} \
                     (its measured recall of {target}; configured {:.2})",
                    config.detection.base_rate
                );
                config.detection.base_rate = rate;
            }
            match init_runtime(
                policy,
                config,
                profile.as_deref().copied().unwrap_or_default(),
                &taxonomy,
                &goal,
                &map,
                pose.0,
                seed,
            ) {
                Ok((rt, view)) => {
                    commands.insert_resource(rt);
                    commands.insert_resource(view);
                }
                Err(reason) => {
                    end_mission(&mut status, &mut ended, MissionOutcome::Aborted { reason })
                }
            }
            return;
        }
    };
    let rt = &mut *runtime;
    let view = &mut *view;
    if map.is_changed() {
        adopt_map(rt, view, &map, pose.0, clock.time_s);
    }
    rt.map_grows = origin.is_some_and(|o| o.grows);
    rt.looks_on_arrival = !target_origin.is_some_and(|o| o.simulator_truth);
    if rt.profile.depth_obstacles
        && let Some(live) = live.as_deref()
    {
        fold_in_live_obstacles(rt, live);
    }
    // Surfaces and the target from the fused objects.
    for o in &objects {
        if o.class == goal.target {
            if let Some(found) = rt.found
                && o.bbox.center.distance(found.position) < SET_ASIDE_RADIUS_M
                && o.last_seen_s > found.seen_s
            {
                rt.found_seen_again = true;
                if let Some(look) = rt.arrival_look.as_mut() {
                    look.seen_again = true;
                }
            }
            if near_set_aside(&rt.set_aside, o.bbox.center)
                || rejected_recently(rt, o.bbox.center, clock.time_s)
            {
                continue;
            }
            if rt.found.is_none()
                && rt.verifying.is_none()
                && o.observations < goal.confirm_frames
                && clock.time_s - o.last_seen_s < 0.5
                && !rt.verified_false.iter().any(|(p, t)| {
                    p.distance(o.bbox.center) < 0.5
                        && clock.time_s - t < rt.config.tuning.verify_again_after_s
                })
            {
                rt.verifying = Some((o.bbox.center, clock.time_s));
            }
            if o.confidence >= goal.confirm_confidence
                && o.observations >= goal.confirm_frames
                && rt.found.is_none()
            {
                rt.verifying = None;
                rt.found_seen_again = false;
                tracing::info!(position = ?o.bbox.center, confidence = o.confidence, "target confirmed");
                rt.found = Some(FoundTarget {
                    position: o.bbox.center,
                    confidence: o.confidence,
                    seen_s: clock.time_s,
                });
            }
            continue;
        }
        if !taxonomy.object(o.class).support || o.confidence < 0.3 {
            continue;
        }
        let c = Vec2::new(o.bbox.center.x, o.bbox.center.y);
        let Some(room) = o.room.or_else(|| map.rooms.room_of_object(c)) else {
            continue;
        };
        let surface_max_m = taxonomy.object(o.class).surface_max_m;
        rt.belief
            .upsert_surface(o.id, room, o.class, o.bbox, surface_max_m);
    }
    // Negative evidence from the new frame.
    if let Some(f) = &frame.0
        && rt.last_frame_s != Some(f.stamp_s)
    {
        rt.last_frame_s = Some(f.stamp_s);
        let cam = CameraView {
            intrinsics: f.intrinsics,
            map_from_optical: f.frames.map_from_optical(),
        };
        let depth = (f.depth_m.len() == (f.intrinsics.width * f.intrinsics.height) as usize)
            .then_some(f.depth_m.as_slice());
        view.coverage.observe(&cam, depth, &rt.config.detection);
        if let (Some(look), Some(found)) = (rt.arrival_look.as_mut(), rt.found) {
            look.frames += 1;
            let in_image = cam
                .project(found.position)
                .is_some_and(|(uv, _)| cam.in_image(uv));
            let visible = depth.map_or(1.0, |d| {
                rt.config
                    .detection
                    .visible_fraction(&cam, d, &[found.position])
            });
            look.in_view += u32::from(in_image && visible > 0.0);
        }
        if rt.found.is_none() {
            rt.belief
                .observe_without_target(&cam, depth, &rt.config.detection);
        }
    }
    let scene: BTreeMap<RoomId, Vec<f32>> = rooms
        .iter()
        .filter(|(_, b)| b.frames > 0 || b.evidence > 0.0)
        .map(|(r, b)| (r.id, b.probabilities.clone()))
        .collect();
    let room_ids: Vec<RoomId> = map.rooms.rooms.iter().map(|r| r.id).collect();
    rt.snapshot = rt
        .belief
        .posterior(&rt.priors, &room_ids, &scene, &view.coverage);
    if let Some(found) = rt.found {
        // Positive evidence: the belief collapses onto the detection.
        let room = map
            .rooms
            .room_of_object(Vec2::new(found.position.x, found.position.y));
        belief_out.rooms = room_ids
            .iter()
            .map(|r| (*r, if Some(*r) == room { 1.0 } else { 0.0 }))
            .collect();
        belief_out.surfaces.clear();
    } else {
        belief_out.rooms = rt.snapshot.rooms.clone();
        belief_out.surfaces = rt
            .snapshot
            .surfaces
            .iter()
            .map(|(id, p)| SurfaceBelief {
                surface: *id,
                room: rt.belief.surfaces[id].room,
                probability: *p,
            })
            .collect();
    }
    // What the viewpoint selector reads in `Decide`.
    intent.found = rt.found;
    intent.verifying = rt.verifying.map(|(p, _)| p);
    intent.set_aside.clone_from(&rt.set_aside);
    publish_view(rt, view);
}

/// Copies the surfaces and the posterior into the view (the coverage lives there).
fn publish_view(rt: &SearchRuntime, view: &mut SearchView) {
    view.surfaces.clear();
    view.surfaces
        .extend(rt.belief.surfaces.iter().map(|(id, s)| {
            let p = rt.snapshot.surfaces.get(id).copied().unwrap_or(0.0);
            (*id, s.clone(), p)
        }));
    view.elsewhere.clone_from(&rt.snapshot.elsewhere);
}

/// End of `NavFeedbackSet`: the action left under way after this tick's decisions, for
/// the viewpoint selector of the next tick (which reads the belief from [`SearchView`],
/// published once a tick in `Understand`).
fn publish_intent(runtime: Option<Res<SearchRuntime>>, mut intent: ResMut<SearchIntent>) {
    let Some(rt) = runtime else {
        return;
    };
    intent.found = rt.found;
    intent.verifying = rt.verifying.map(|(p, _)| p);
    intent.set_aside.clone_from(&rt.set_aside);
    intent.action = rt.current.as_ref().map(|a| IntendedAction {
        candidate: a.candidate,
        phase: match a.phase {
            Phase::Travel => SearchPhase::Travel,
            Phase::Dwell { .. } => SearchPhase::Dwell,
        },
        started_s: a.started_s,
    });
}

/// The mission's time budget (600 s without a mission), which decides whether another
/// pass is worth starting.
fn time_budget_s(mission: Option<&ActiveMission>) -> f64 {
    mission.map_or(600.0, |m| m.file.budget.time_s)
}

/// `PlannerSet`: choose, travel, dwell, end; this tick's [`NavRequest`].
#[allow(clippy::too_many_arguments)]
fn plan_and_request(
    runtime: Option<ResMut<SearchRuntime>>,
    camera: Res<CameraControl>,
    goal: Option<Res<SearchGoal>>,
    mission: Option<Res<ActiveMission>>,
    frame: Res<LatestFrame>,
    clock: Res<MissionClock>,
    robots: Query<(&Robot, &RobotPose, Option<&PanTiltState>)>,
    mut status: ResMut<MissionStatus>,
    mut ended: MessageWriter<MissionEnded>,
    mut goals: MessageWriter<NavigationGoal>,
    mut request: ResMut<NavRequest>,
    (view, target_belief): (Option<ResMut<SearchView>>, Res<TargetBelief>),
) {
    let now = clock.time_s;
    let mut ask = |command: NavCommand| {
        *request = NavRequest {
            stamp_s: now,
            command,
        }
    };
    let (Some(mut runtime), Some(mut view), Some(_goal)) = (runtime, view, goal) else {
        ask(NavCommand::Stop);
        return;
    };
    let view = &mut *view;
    let rt = &mut *runtime;
    rt.awaiting = Awaiting::Nothing;
    if status.is_over() {
        ask(NavCommand::Stop);
        return;
    }
    let Some((robot, pose, _pan)) = robots.iter().next() else {
        ask(NavCommand::Stop);
        return;
    };
    let pose = pose.0;
    watch_progress(rt, pose, now);
    if rt.snapshot.rooms.is_empty() {
        // The belief is computed in `Understand` from the tick after start-up.
        ask(NavCommand::Stop);
        return;
    }
    // The budget is the mission runner's to enforce; the planner only plans with it.
    let time_budget = time_budget_s(mission.as_deref());

    // A glimpsed target: hold still while the camera looks at it (the viewpoint selector
    // aims it), until it is confirmed or the look times out.
    if let Some((point, since)) = rt.verifying {
        if now - since < rt.config.tuning.verify_look_s {
            ask(NavCommand::Stop);
            return;
        }
        rt.verifying = None;
        rt.verified_false.push((point, now));
    }

    // Found: approach, face, end (the end in `follow_up`, once the navigation layer says
    // how the approach went).
    if let Some(found) = rt.found {
        if rt.arrival_look.is_some() {
            // Within reach: hold still while the camera looks (judged in `follow_up`).
            rt.awaiting = Awaiting::ArrivalLook;
            ask(NavCommand::Stop);
            return;
        }
        let t = Vec2::new(found.position.x, found.position.y);
        // On a map still being built, wait for the next update before planning again.
        if rt.approach.is_none()
            && let Some((updates, _)) = rt.approach_waits_for_map
            && updates == rt.map_updates
        {
            ask(NavCommand::Stop);
            return;
        }
        if rt.approach.is_none() {
            rt.approach_attempts += 1;
            match approach_path(rt, pose, t) {
                Ok(route) => {
                    let end = route.end();
                    goals.write(NavigationGoal {
                        pose: Pose2::new(end.x, end.y, 0.0),
                        reason: "approach the target".into(),
                    });
                    let id = new_route_id(rt);
                    rt.approach = Some((id, route));
                }
                Err(reason) => {
                    // A map built as the chair drives (updates are coming) may not hold
                    // the floor by the target yet: the camera is on it, so wait for the
                    // next update or two before giving up.
                    let waits = rt.approach_waits_for_map.map_or(0, |(_, n)| n);
                    if rt.map_grows && waits < APPROACH_MAP_WAITS {
                        rt.approach_waits_for_map = Some((rt.map_updates, waits + 1));
                        ask(NavCommand::Stop);
                        return;
                    }
                    // Still no floor to it: drive to the frontier nearest it, from where
                    // the camera maps the rest of the way.
                    if let Some(route) = route_towards_frontier(rt, pose, t) {
                        let end = route.end();
                        rt.decisions.push((
                            now,
                            format!(
                                "no route to the target yet: towards the frontier at ({:.2}, {:.2})",
                                end.x, end.y
                            ),
                        ));
                        goals.write(NavigationGoal {
                            pose: end,
                            reason: "approach the target: map the way to it".into(),
                        });
                        let id = new_route_id(rt);
                        rt.approach = Some((id, route));
                    } else {
                        if !set_aside_found(rt, now, &reason) {
                            end_mission(
                                &mut status,
                                &mut ended,
                                MissionOutcome::NotFound { reason },
                            );
                        }
                        ask(NavCommand::Stop);
                        return;
                    }
                }
            }
        }
        let (id, route) = rt.approach.clone().expect("planned above");
        // No safe way on for long: give the approach up unless this tick arrives.
        let stalled_long = rt
            .stalled_since_s
            .is_some_and(|s| now - s > 2.0 * rt.config.blocked_timeout_s);
        rt.awaiting = Awaiting::Approach { route_id: id };
        ask(NavCommand::Follow(FollowRoute {
            id,
            route,
            guard_stops: false,
            give_up: stalled_long,
        }));
        return;
    }

    let inputs = DecisionInputs {
        pose,
        now,
        time_budget_s: time_budget,
        mount: robot.mount,
        focal_px: frame.0.as_ref().map_or(112.0, |f| f.intrinsics.fy),
        pan_tilt: camera.pan_tilt,
        belief: &target_belief,
    };
    if let Some(command) = decide_next(rt, view, &inputs, &mut status, &mut ended, &mut goals) {
        ask(command);
        return;
    }

    // The current action's step: travel is the navigation layer's (judged in
    // `follow_up`), a dwell is done here.
    let travel = rt.current.as_ref().and_then(|a| {
        matches!(a.phase, Phase::Travel).then(|| FollowRoute {
            id: a.route_id,
            route: a.route.clone(),
            guard_stops: true,
            give_up: false,
        })
    });
    let command = match travel {
        Some(follow) => NavCommand::Follow(follow),
        None => {
            let dwell = dwell_step(rt, pose, now, camera.pan_tilt);
            if let Some(kind) = dwell.finished {
                let focal = frame.0.as_ref().map_or(112.0, |f| f.intrinsics.fy);
                finish_action(rt, kind, pose, &robot.mount, focal);
            }
            dwell.command
        }
    };
    rt.awaiting = Awaiting::Action;
    ask(command);
}

/// What a decision point needs to know besides the runtime.
struct DecisionInputs<'a> {
    pose: Pose2,
    now: f64,
    time_budget_s: f64,
    mount: garvey_core::frames::CameraMount,
    focal_px: f32,
    pan_tilt: bool,
    belief: &'a TargetBelief,
}

/// A decision point (no action under way, or travelling and due to reconsider): the
/// policy chooses among the candidate actions and the chosen one gets its route, or a
/// fallback, or a new search pass; the mission ends when nothing is left. Some command
/// when the tick ends here.
fn decide_next(
    rt: &mut SearchRuntime,
    view: &mut SearchView,
    inputs: &DecisionInputs,
    status: &mut MissionStatus,
    ended: &mut MessageWriter<MissionEnded>,
    goals: &mut MessageWriter<NavigationGoal>,
) -> Option<NavCommand> {
    let (pose, now, time_budget) = (inputs.pose, inputs.now, inputs.time_budget_s);
    let p = Vec2::new(pose.x, pose.y);
    // Re-evaluate while travelling.
    let replan_due = now - rt.last_replan_s >= rt.config.replan_every_s;
    let travelling = matches!(rt.current.as_ref().map(|a| &a.phase), Some(Phase::Travel));
    let offer = rt.policy.offer();
    if rt.current.is_none() || (travelling && replan_due && offer.reconsider_while_travelling) {
        rt.last_replan_s = now;
        let (mount, focal) = (inputs.mount, inputs.focal_px);
        let Ok(field) = rt.nav.distance_field(p, 0.8) else {
            return Some(NavCommand::Hold);
        };
        // A look-around from here: every planner's first action (nothing is known of
        // the surroundings yet, and the start is where a thing is often dropped); for
        // `indirect` also at any later decision point away from where it looked before,
        // when the gain says so. With a fixed camera the base turns, so only where it has
        // room to.
        let first = rt.decisions.is_empty() && rt.looked_from.is_empty();
        let here = rt
            .rooms
            .room_at(p)
            .filter(|_| rt.current.is_none() && rt.config.planning.look_here)
            .filter(|_| {
                first
                    || (offer.look_here_again
                        && rt
                            .looked_from
                            .iter()
                            .all(|q| q.distance(p) >= rt.config.tuning.look_here_spacing_m))
            })
            .filter(|_| {
                inputs.pan_tilt
                    || rt.nav.cell_of(p).is_some_and(|c| {
                        rt.nav.obstacle_distance(c) >= rt.config.planning.turn_clearance_m
                    })
            })
            .map(|room| (room, pose));
        let mut cands = {
            let inp = CandidateInputs {
                nav: &rt.nav,
                field: &field,
                snapshot: &rt.snapshot,
                belief: &rt.belief,
                coverage: &view.coverage,
                rooms: &rt.rooms,
                vantages: &rt.vantages,
                looks: &rt.looks,
                inspections: &rt.inspections,
                seen_as_expected: &rt.seen_as_expected,
                hidden_sides: &rt.hidden_sides,
                model: &rt.config.detection,
                mount: &mount,
                focal_px: focal,
                pan_tilt: inputs.pan_tilt,
                here,
            };
            planner::candidates(&offer, &inp, &rt.config.planning)
        };
        if offer.explore_unseen_floor {
            cands.extend(unseen_floor_candidates(
                rt,
                &view.coverage,
                &field,
                inputs.pan_tilt,
            ));
        }
        let policy_view = PolicyView {
            now_s: now,
            robot: pose,
            candidates: &cands,
            belief: inputs.belief,
            travel_mps: rt.config.planning.travel_mps,
            overhead_s: rt.config.planning.overhead_s,
        };
        let choice = if first
            && let Some(i) = cands
                .iter()
                .position(|c| matches!(c.kind, ActionKind::LookHere { .. }))
        {
            Some(i)
        } else if cands.is_empty() {
            None
        } else {
            rt.policy.choose(&policy_view)
        };
        // Nothing to search on the map so far, and the map is being built: the nearest
        // frontier, before the known rooms are searched again.
        if choice.is_none() && rt.current.is_none() && rt.map_grows {
            let near = frontier::frontiers(
                &rt.known,
                &rt.nav,
                &field,
                &frontiers_left_out(rt),
                &rt.config.frontier,
                rt.config.planning.turn_clearance_m,
            );
            // The first few the route planner reaches (one per tick would leave the
            // chair standing while it works through those it cannot).
            for f in near.into_iter().take(3) {
                if begin_exploring(rt, f, pose, now, goals, inputs.pan_tilt) {
                    return None;
                }
            }
        }
        match (choice, rt.current.as_ref()) {
            (None, None) if rt.passes < rt.config.tuning.max_passes && now + 30.0 < time_budget => {
                // Nothing worth doing by the model's reckoning, but time is left: doubt the
                // negative evidence (misses happen that the model does not predict) and
                // search again, rooms and surfaces counted afresh.
                rt.passes += 1;
                rt.belief.forget(rt.config.tuning.pass_keep);
                view.coverage.forget(rt.config.tuning.pass_keep);
                rt.looks.retain(|_, n| *n == u32::MAX);
                rt.inspections.retain(|_, n| *n == u32::MAX);
                rt.seen_as_expected.clear();
                rt.stall_failures.clear();
                rt.decisions.push((
                    now,
                    format!("nothing left worth doing: search pass {} with the negative evidence halved", rt.passes + 1),
                ));
                return Some(NavCommand::Stop);
            }
            (None, None) => {
                let mut reason = "nothing left to search".to_string();
                if !rt.unreachable_rooms.is_empty() {
                    reason += &format!(" ({} rooms unreachable)", rt.unreachable_rooms.len());
                }
                reason += &garvey_core::ecs::set_aside_note(&rt.set_aside);
                end_mission(status, ended, MissionOutcome::NotFound { reason });
                return Some(NavCommand::Stop);
            }
            (Some(i), current) => {
                let new = cands[i];
                let left_lately = rt
                    .left_actions
                    .iter()
                    .any(|(k, t)| *k == new.kind && now - t < rt.config.tuning.switch_back_after_s);
                let switch = match current {
                    None => true,
                    // Not back to an action just left for another on the way: two surfaces
                    // either side of a doorway, whose rooms' scene beliefs swing as the
                    // chair passes it, had it shuttle for 500 s.
                    Some(_) if left_lately => false,
                    Some(cur) => {
                        let same = cur.candidate.kind == new.kind;
                        let cur_now = cands.iter().position(|c| c.kind == cur.candidate.kind);
                        let value = |j: usize| rt.policy.value_of_starting_with(&policy_view, j);
                        !same
                            && match cur_now {
                                Some(j) => value(i) > value(j) * rt.config.switch_factor,
                                None => true,
                            }
                    }
                };
                if switch {
                    if let Some(cur) = current {
                        let left = cur.candidate.kind;
                        rt.left_actions
                            .retain(|(_, t)| now - t < rt.config.tuning.switch_back_after_s);
                        rt.left_actions.push((left, now));
                    }
                    let goal = Vec2::new(new.pose.x, new.pose.y);
                    let promised_pose = new.pose;
                    let mut new = new;
                    if new.kind.is_look_around() {
                        rt.looked_from.push(goal);
                    }
                    let planned = if matches!(new.kind, ActionKind::LookHere { .. }) {
                        // Nowhere to drive: the dwell starts on the next step.
                        Ok(Route {
                            start: pose,
                            legs: Vec::new(),
                            cost_s: 0.0,
                        })
                    } else {
                        plan_route(rt, pose, goal, Some(new.pose.yaw))
                    };
                    let planned = planned.or_else(|e| {
                        // A surface whose inspection pose the chair cannot reach (between
                        // desks) is looked at from the nearest pose it can reach, facing it.
                        let ActionKind::Inspect { surface, .. } = new.kind else {
                            return Err(e);
                        };
                        let Some(s) = rt.belief.surfaces.get(&surface).cloned() else {
                            return Err(e);
                        };
                        let c = Vec2::new(s.bbox.center.x, s.bbox.center.y);
                        let reach = s.bbox.half_extents.truncate().length()
                            + rt.config.tuning.inspect_fallback_m;
                        let route = plan_route_within(rt, pose, c, None, &[reach])?;
                        let end = route.end();
                        if !planner::in_sight_of_surface(
                            &rt.nav,
                            &rt.rooms,
                            Vec2::new(end.x, end.y),
                            &s,
                        ) {
                            // The nearest reachable floor is behind a wall from it.
                            return Err(e);
                        }
                        let d = c - Vec2::new(end.x, end.y);
                        new.pose = Pose2::new(end.x, end.y, d.y.atan2(d.x));
                        Ok(route)
                    });
                    match planned {
                        Ok(route) => {
                            start_travel(rt, new, promised_pose, route, now, goals);
                        }
                        Err(e) => {
                            let fallback = match new.kind {
                                ActionKind::LookAround { room } => rt
                                    .entries
                                    .get_mut(&room)
                                    .and_then(Vec::pop)
                                    .map(|p| (room, p)),
                                ActionKind::Inspect { .. }
                                | ActionKind::LookHere { .. }
                                | ActionKind::Explore { .. } => None,
                            };
                            if let Some((room, entry)) = fallback {
                                // Look around from inside a doorway instead.
                                rt.decisions.push((
                                    now,
                                    format!(
                                        "cannot {}: {e}; trying from ({:.2}, {:.2}) inside a doorway",
                                        describe(&new),
                                        entry.x,
                                        entry.y
                                    ),
                                ));
                                rt.vantages.insert(room, entry);
                            } else {
                                rt.decisions
                                    .push((now, format!("cannot {}: {e}", describe(&new))));
                                mark_done(rt, &new.kind, u32::MAX);
                            }
                        }
                    }
                }
            }
            (None, Some(_)) => {}
        }
    }
    None
}

/// `NavFeedbackSet`: what the navigation layer did with this tick's request: the current
/// action's travel judged (arrived: dwell; blocked, off the route or stalled: a new route
/// or the action given up), or the approach to the found target judged (the mission
/// ends when the chair stands within reach of it).
#[allow(clippy::too_many_arguments)]
fn follow_up(
    runtime: Option<ResMut<SearchRuntime>>,
    feedback: Res<NavFeedback>,
    frame: Res<LatestFrame>,
    clock: Res<MissionClock>,
    robots: Query<(&Robot, &RobotPose)>,
    mut status: ResMut<MissionStatus>,
    mut ended: MessageWriter<MissionEnded>,
    mut found_out: MessageWriter<TargetFound>,
) {
    let Some(mut runtime) = runtime else { return };
    let rt = &mut *runtime;
    let awaiting = std::mem::replace(&mut rt.awaiting, Awaiting::Nothing);
    let Some((robot, pose)) = robots.iter().next() else {
        return;
    };
    let (pose, now) = (pose.0, clock.time_s);
    match awaiting {
        Awaiting::Nothing => {}
        Awaiting::Approach { route_id } => {
            if feedback.route_id != Some(route_id) {
                return;
            }
            if let Some(outcome) = judge_approach(rt, pose, now, feedback.status) {
                if let MissionOutcome::NotFound { reason } = &outcome
                    && set_aside_found(rt, now, reason)
                {
                    return;
                }
                if let MissionOutcome::Found { .. } = outcome
                    && begin_arrival_look(rt, now)
                {
                    return;
                }
                end_found_or_not(rt, now, outcome, &mut status, &mut ended, &mut found_out);
            }
        }
        Awaiting::ArrivalLook => {
            let Some(look) = rt.arrival_look else { return };
            match judge_arrival_look(&look, now, rt.config.tuning.arrival_look_s) {
                ArrivalVerdict::Wait => {}
                ArrivalVerdict::Rejected => reject_found(rt, now),
                verdict => {
                    let note = match verdict {
                        ArrivalVerdict::SeenAgain => "seen again from within reach: found",
                        _ => "not in view from within reach to be looked at again: counted found",
                    };
                    rt.decisions.push((now, note.to_string()));
                    let outcome = MissionOutcome::Found { time_s: now };
                    end_found_or_not(rt, now, outcome, &mut status, &mut ended, &mut found_out);
                }
            }
        }
        Awaiting::Action => {
            let (mut replan, mut reroute) = (false, false);
            let travelled = rt
                .current
                .as_ref()
                .is_some_and(|a| Some(a.route_id) == feedback.route_id);
            if travelled {
                rt.remaining_m = feedback.remaining_m;
                let step = travel_step(rt, pose, now, feedback.status);
                if let Some(kind) = step.finished {
                    let focal = frame.0.as_ref().map_or(112.0, |f| f.intrinsics.fy);
                    finish_action(rt, kind, pose, &robot.mount, focal);
                }
                if let Some(kind) = step.abandoned {
                    abandon(rt, kind);
                }
                replan = step.replan;
                reroute = step.reroute && rt.current.is_some();
            }
            replan |= after_stall(rt, pose, now);
            if replan {
                replan_current(rt, pose, now);
            } else if reroute {
                reroute_current(rt, pose, now);
            }
        }
    }
}

/// What this tick's request asked of the navigation layer, for [`follow_up`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
enum Awaiting {
    /// Nothing to judge (stopped, ended, waiting).
    #[default]
    Nothing,
    /// The current action's step: its travel, or a dwell already done.
    Action,
    /// The approach to the found target along this route.
    Approach {
        /// The approach route's id.
        route_id: u64,
    },
    /// The close look at the found target from within reach.
    ArrivalLook,
}

/// The close look at a confirmed target from within reach of it (see
/// `SearchTuning::arrival_look_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrivalLook {
    /// When the chair arrived, mission seconds.
    pub since_s: f64,
    /// Frames taken since.
    pub frames: u32,
    /// Of those, the frames whose image holds the target's spot, not occluded.
    pub in_view: u32,
    /// A detection of the target class was fused there since.
    pub seen_again: bool,
}

/// What the close look says so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ArrivalVerdict {
    /// Look on.
    Wait,
    /// Seen again: found.
    SeenAgain,
    /// In view but not seen again: a false target.
    Rejected,
    /// Too rarely in view to say: counted found, as without the look.
    NotInView,
}

/// The close look judged at `now`: seen again ends it at once; otherwise it lasts
/// `look_s`, and rejects the target if it was in view in at least half the frames.
fn judge_arrival_look(look: &ArrivalLook, now: f64, look_s: f64) -> ArrivalVerdict {
    if look.seen_again {
        ArrivalVerdict::SeenAgain
    } else if now - look.since_s < look_s {
        ArrivalVerdict::Wait
    } else if look.frames > 0 && 2 * look.in_view >= look.frames {
        ArrivalVerdict::Rejected
    } else {
        ArrivalVerdict::NotInView
    }
}

/// Starts the close look on arrival within reach; `false` where none is due (the
/// simulator's truth, a zero `arrival_look_s`, one already done, or a target the
/// detector saw again on the way).
fn begin_arrival_look(rt: &mut SearchRuntime, now: f64) -> bool {
    if !rt.looks_on_arrival
        || rt.config.tuning.arrival_look_s <= 0.0
        || rt.arrival_look.is_some()
        || rt.found_seen_again
    {
        return false;
    }
    rt.arrival_look = Some(ArrivalLook {
        since_s: now,
        frames: 0,
        in_view: 0,
        seen_again: false,
    });
    rt.decisions.push((
        now,
        "within reach of the target: a close look before it counts as found".to_string(),
    ));
    true
}

/// The approach to a target given up (set aside or rejected): the next one starts afresh.
fn forget_approach(rt: &mut SearchRuntime) {
    rt.approach = None;
    rt.approach_attempts = 0;
    rt.approach_blocked.clear();
    rt.approach_to_frontier = false;
    rt.frontier_approaches = 0;
    rt.approach_waits_for_map = None;
}

/// A found target the close look did not see again: rejected as false (not confirmed
/// again there for `verify_again_after_s`; rejected there twice, never again: a
/// look-alike on an office floor was confirmed from afar and rejected from near every
/// minute), and the search goes on.
fn reject_found(rt: &mut SearchRuntime, now: f64) {
    let Some(found) = rt.found.take() else {
        return;
    };
    let again = rt
        .rejected
        .iter()
        .any(|(r, _)| r.distance(found.position) < SET_ASIDE_RADIUS_M);
    // For good: rejected "at" the end of time, never `verify_again_after_s` ago.
    rt.rejected
        .push((found.position, if again { f64::INFINITY } else { now }));
    rt.arrival_look = None;
    forget_approach(rt);
    let p = found.position;
    rt.decisions.push((
        now,
        format!(
            "the target at ({:.2}, {:.2}) was not seen again from within reach: rejected as false, the search goes on",
            p.x, p.y
        ),
    ));
    tracing::info!(position = ?p, "confirmed target not seen again from within reach: rejected");
}

/// Whether `p` lies where the close look rejected a target within the last
/// `verify_again_after_s`.
fn rejected_recently(rt: &SearchRuntime, p: Vec3, now: f64) -> bool {
    rt.rejected.iter().any(|(r, t)| {
        r.distance(p) < SET_ASIDE_RADIUS_M && now - t < rt.config.tuning.verify_again_after_s
    })
}

/// Ends the mission with `outcome`, announcing the target when it is found.
fn end_found_or_not(
    rt: &SearchRuntime,
    now: f64,
    outcome: MissionOutcome,
    status: &mut MissionStatus,
    ended: &mut MessageWriter<MissionEnded>,
    found_out: &mut MessageWriter<TargetFound>,
) {
    if let MissionOutcome::Found { .. } = outcome
        && let Some(found) = rt.found
    {
        found_out.write(TargetFound {
            stamp_s: now,
            position: found.position,
            confidence: found.confidence,
        });
    }
    end_mission(status, ended, outcome);
}

/// A fresh route id.
fn new_route_id(rt: &mut SearchRuntime) -> u64 {
    rt.next_route_id += 1;
    rt.next_route_id
}

/// How near a set-aside target a fused one counts as the same, metres (the fused box's
/// centre moves a little as frames add to it).
const SET_ASIDE_RADIUS_M: f32 = 0.5;

/// Whether `p` lies where a target was set aside.
fn near_set_aside(set_aside: &[Vec3], p: Vec3) -> bool {
    set_aside.iter().any(|s| s.distance(p) < SET_ASIDE_RADIUS_M)
}

/// A confirmed target no route reaches (`reason` says why): set it aside and search on,
/// unless `SearchTuning::max_set_aside` have been already. `false` when the mission
/// should end as unreachable instead.
fn set_aside_found(rt: &mut SearchRuntime, now: f64, reason: &str) -> bool {
    let Some(found) = rt.found else {
        return false;
    };
    let again = near_set_aside(&rt.released, found.position);
    if !again && rt.set_aside_spots >= rt.config.tuning.max_set_aside {
        return false;
    }
    rt.set_aside_spots += u32::from(!again);
    rt.set_aside.push(found.position);
    rt.set_aside_floor.push(free_cells_within(
        &rt.known,
        found.position.truncate(),
        set_aside_floor_radius(rt),
    ));
    rt.found = None;
    forget_approach(rt);
    rt.decisions.push((
        now,
        format!(
            "{reason}: set aside (a confirmation can be false), the search goes on ({} of {})",
            rt.set_aside_spots, rt.config.tuning.max_set_aside
        ),
    ));
    tracing::info!(position = ?found.position, reason, "confirmed target set aside");
    true
}

/// How far around a set-aside target its floor is counted: the reach and the chair's
/// clearance, where a pose to see it from would stand.
fn set_aside_floor_radius(rt: &SearchRuntime) -> f32 {
    rt.config.reach_m + rt.profile.clearance_m
}

/// Known free cells of `grid` whose centres lie within `radius` of `p`.
fn free_cells_within(grid: &OccupancyGrid, p: Vec2, radius: f32) -> usize {
    let (lo, hi) = (p - Vec2::splat(radius), p + Vec2::splat(radius));
    let cell = |q: Vec2| ((q - grid.origin) / grid.resolution_m).floor();
    let (a, b) = (cell(lo).max(Vec2::ZERO), cell(hi));
    if b.x < 0.0 || b.y < 0.0 {
        return 0;
    }
    let (x1, y1) = (
        (b.x as usize).min(grid.width.saturating_sub(1)),
        (b.y as usize).min(grid.height.saturating_sub(1)),
    );
    let mut n = 0;
    for y in a.y as usize..=y1 {
        for x in a.x as usize..=x1 {
            n += usize::from(
                grid.get(x, y) == CellState::Free && grid.center_of(x, y).distance(p) <= radius,
            );
        }
    }
    n
}

/// A map built as the chair drives may not have held the floor to a target when it was
/// set aside as out of reach: one whose surroundings now hold a quarter more known floor
/// (and at least [`RELEASE_MIN_NEW_FLOOR_M2`]) is let go, to be confirmed and
/// approached again.
fn release_set_aside(rt: &mut SearchRuntime, now: f64) {
    let radius = set_aside_floor_radius(rt);
    let min_new = (RELEASE_MIN_NEW_FLOOR_M2 / rt.known.resolution_m.powi(2)).ceil() as usize;
    let mut i = 0;
    while i < rt.set_aside.len() {
        let p = rt.set_aside[i];
        let (then, free) = (
            rt.set_aside_floor[i],
            free_cells_within(&rt.known, p.truncate(), radius),
        );
        if free >= then + min_new.max(then / 4) {
            rt.set_aside.remove(i);
            rt.set_aside_floor.remove(i);
            rt.released.push(p);
            rt.decisions.push((
                now,
                format!(
                    "the map holds more floor by the target set aside at ({:.2}, {:.2}) ({then} -> {free} cells): let go, to be approached again",
                    p.x, p.y
                ),
            ));
        } else {
            i += 1;
        }
    }
}

/// New known floor by a set-aside target that lets it go, at the least, m².
const RELEASE_MIN_NEW_FLOOR_M2: f32 = 0.25;

/// The approach's step judged: the mission's end, if it ends here.
fn judge_approach(
    rt: &mut SearchRuntime,
    pose: Pose2,
    now: f64,
    nav: NavStatus,
) -> Option<MissionOutcome> {
    let found = rt.found?;
    if rt.approach_to_frontier {
        // At the frontier (or as near as the chair got): plan the approach again once the
        // map has taken what the camera sees from there.
        if matches!(
            nav,
            NavStatus::Arrived | NavStatus::GaveUp | NavStatus::OffRoute
        ) {
            rt.approach = None;
            rt.approach_to_frontier = false;
            rt.stalled_since_s = None;
            rt.approach_waits_for_map = Some((rt.map_updates, 0));
        }
        return None;
    }
    let t = Vec2::new(found.position.x, found.position.y);
    let p = Vec2::new(pose.x, pose.y);
    let arrived = match nav {
        NavStatus::Arrived => true,
        NavStatus::OffRoute => {
            // Pushed off the route: plan the approach again from here.
            rt.approach = None;
            false
        }
        NavStatus::GaveUp => {
            // No safe way on to the planned pose (or to turn there): accept where the
            // chair is when the target is within reach, else plan an approach to
            // another pose (the same one stalled the same way, for the whole budget).
            rt.stalled_since_s = None;
            if let Some((_, route)) = &rt.approach {
                let end = route.end();
                rt.approach_blocked.push(Vec2::new(end.x, end.y));
            }
            rt.approach = None;
            p.distance(t) <= rt.config.reach_m
        }
        NavStatus::Driving | NavStatus::Blocked | NavStatus::Idle => false,
    };
    let dist = p.distance(t);
    if arrived
        && dist > rt.config.reach_m + 0.1
        && rt.approach_attempts < rt.config.tuning.max_approaches
    {
        // Ended short of reach (a route's tolerance, a stall): try again from here.
        rt.approach = None;
        None
    } else if arrived {
        Some(if dist <= rt.config.reach_m + 0.1 {
            MissionOutcome::Found { time_s: now }
        } else {
            MissionOutcome::NotFound {
                reason: format!(
                    "target unreachable: seen at ({:.2}, {:.2}) but the nearest drivable pose is {dist:.2} m away",
                    t.x, t.y
                ),
            }
        })
    } else {
        None
    }
}

/// A trail point also where the chair turned this far since the last one, radians, so
/// that backing out turns back as it turned (dev lost keys 500015: a retrace without
/// the turns asked for a turn in place in a doorway, and the chair stayed there).
const TRAIL_TURN_RAD: f32 = 0.35;

/// Progress watch and trail: standing still on purpose (dwelling) does not count as a
/// stall; a trail point every `trail_step_m` or `TRAIL_TURN_RAD` of turning (none while
/// backing out along it), the last `trail_len` kept.
fn watch_progress(rt: &mut SearchRuntime, pose: Pose2, now: f64) {
    let dwelling = rt.found.is_none()
        && matches!(
            rt.current.as_ref().map(|a| &a.phase),
            Some(Phase::Dwell { .. }) | None
        );
    let moved = rt.progress_anchor.is_none_or(|a| {
        Vec2::new(a.x, a.y).distance(Vec2::new(pose.x, pose.y)) > 0.15
            || wrap_angle(a.yaw - pose.yaw).abs() > 0.3
    });
    if dwelling || moved || rt.stalled_since_s.is_none() {
        rt.progress_anchor = Some(pose);
        rt.stalled_since_s = Some(now);
    }
    if let Some(end) = rt.retrace_to {
        if end.distance(Vec2::new(pose.x, pose.y)) > 0.2 {
            return;
        }
        rt.retrace_to = None;
    }
    if rt.trail.back().is_none_or(|q| {
        Vec2::new(q.x, q.y).distance(Vec2::new(pose.x, pose.y)) >= rt.config.tuning.trail_step_m
            || wrap_angle(q.yaw - pose.yaw).abs() >= TRAIL_TURN_RAD
    }) {
        if rt.trail.len() == rt.config.tuning.trail_len {
            rt.trail.pop_front();
        }
        rt.trail.push_back(pose);
    }
}

/// What a tick of travel came to: whether the action finished, was abandoned or needs a
/// new route.
#[derive(Debug, Default)]
struct ActionStep {
    finished: Option<ActionKind>,
    abandoned: Option<ActionKind>,
    replan: bool,
    /// A live obstacle stands on the route: a new one around it, which is no failure of
    /// the route and so does not count towards `max_replans`.
    reroute: bool,
}

/// The current action's travel, as the navigation layer reported it this tick: arrived
/// (the dwell begins), blocked for too long (given up), off the route (a new one).
fn travel_step(rt: &mut SearchRuntime, pose: Pose2, now: f64, nav: NavStatus) -> ActionStep {
    let (cfg, tuning) = (rt.config.planning, rt.config.tuning);
    let blocked_timeout = rt.config.blocked_timeout_s;
    let mut step = ActionStep {
        reroute: live_obstacle_on_route(rt, pose),
        ..ActionStep::default()
    };
    let Some(action) = rt.current.as_mut() else {
        return step;
    };
    match nav {
        NavStatus::OffRoute => step.replan = true,
        NavStatus::Driving => action.blocked_since_s = None,
        NavStatus::Blocked => {
            let since = *action.blocked_since_s.get_or_insert(now);
            if now - since > blocked_timeout {
                step.abandoned = Some(action.candidate.kind);
            }
        }
        NavStatus::Arrived => {
            action.phase = Phase::Dwell {
                since_s: now,
                turned_rad: 0.0,
                last_yaw: pose.yaw,
            };
        }
        NavStatus::GaveUp | NavStatus::Idle => {}
    }
    if taking_too_long(action, &cfg, &tuning, now) {
        step.finished = Some(action.candidate.kind);
    }
    step
}

/// Actions that take far longer than planned (stuck in a corner) are given up.
fn taking_too_long(
    action: &ActiveAction,
    cfg: &PlannerConfig,
    tuning: &SearchTuning,
    now: f64,
) -> bool {
    let planned = planner::cost_s(&action.candidate, cfg) as f64;
    now - action.started_s > tuning.action_timeout_factor * planned + tuning.action_timeout_extra_s
}

/// What a tick of dwelling asks of the navigation layer, and whether it finished.
#[derive(Debug)]
struct DwellStep {
    command: NavCommand,
    finished: Option<ActionKind>,
}

/// One tick of the current action's dwell (or of no action: hold): look around with the
/// pan-tilt or by turning the base, or face and inspect a surface.
fn dwell_step(rt: &mut SearchRuntime, pose: Pose2, now: f64, pan_tilt: bool) -> DwellStep {
    let (cfg, tuning) = (rt.config.planning, rt.config.tuning);
    let mut step = DwellStep {
        command: NavCommand::Hold,
        finished: None,
    };
    let Some(action) = rt.current.as_mut() else {
        return step;
    };
    if let Phase::Dwell {
        since_s,
        turned_rad,
        last_yaw,
    } = action.phase
    {
        match action.candidate.kind {
            ActionKind::LookAround { .. }
            | ActionKind::LookHere { .. }
            | ActionKind::Explore { .. }
                if !pan_tilt =>
            {
                let turned = turned_rad + wrap_angle(pose.yaw - last_yaw).abs();
                action.phase = Phase::Dwell {
                    since_s,
                    turned_rad: turned,
                    last_yaw: pose.yaw,
                };
                if turned >= std::f32::consts::TAU - 0.2 {
                    step.finished = Some(action.candidate.kind);
                } else {
                    step.command = NavCommand::Turn {
                        angular_rps: tuning.look_around_turn_rps,
                    };
                }
            }
            ActionKind::LookAround { .. }
            | ActionKind::LookHere { .. }
            | ActionKind::Explore { .. } => {
                if now - since_s >= cfg.look_around_s as f64 {
                    step.finished = Some(action.candidate.kind);
                }
            }
            ActionKind::Inspect { .. } => {
                let yaw = action.candidate.pose.yaw;
                if wrap_angle(yaw - pose.yaw).abs() > tuning.face_tolerance_rad {
                    step.command = NavCommand::Face { yaw };
                } else if now - since_s >= cfg.inspect_s as f64 {
                    step.finished = Some(action.candidate.kind);
                }
            }
        }
    }
    if step.finished.is_none() && taking_too_long(action, &cfg, &tuning, now) {
        step.finished = Some(action.candidate.kind);
    }
    step
}

/// A finished action: an inspection is judged against what the detection model expected
/// of it, and the action counts as done.
fn finish_action(
    rt: &mut SearchRuntime,
    kind: ActionKind,
    pose: Pose2,
    mount: &garvey_core::frames::CameraMount,
    focal: f32,
) {
    // Judged from where the chair stands, or from the pose the action was valued from
    // where it stopped short (`planner::seen_as_expected_after_inspection`).
    let promised_pose = rt.current.as_ref().map_or(pose, |a| a.promised_pose);
    if let ActionKind::Inspect { surface, .. } = kind
        && let Some(s) = rt.belief.surfaces.get(&surface)
    {
        let expected_at =
            |p: Pose2| planner::expected_pd_from(p, mount, s, &rt.config.detection, focal);
        if let Some(f) = planner::seen_as_expected_after_inspection(
            s.best_pd,
            expected_at(pose),
            expected_at(promised_pose),
        ) {
            rt.seen_as_expected.insert(surface, f);
            let c = Vec2::new(s.bbox.center.x, s.bbox.center.y);
            let side = (Vec2::new(pose.x, pose.y) - c).normalize_or_zero();
            if f < planner::HIDDEN_SIDE_SHARE && side != Vec2::ZERO {
                rt.hidden_sides.entry(surface).or_default().push(side);
            }
        }
    }
    mark_done(rt, &kind, 1);
    rt.current = None;
}

/// The guard found no safe way on for a while: near the goal, dwell from here; else the
/// current action wants a new route (true).
fn after_stall(rt: &mut SearchRuntime, pose: Pose2, now: f64) -> bool {
    if rt
        .stalled_since_s
        .is_some_and(|s| now - s > rt.config.blocked_timeout_s)
    {
        rt.stalled_since_s = Some(now);
        if let Some(action) = rt.current.as_mut() {
            let near_goal = rt.remaining_m < rt.config.tuning.stall_dwell_within_m;
            if matches!(action.phase, Phase::Travel) && near_goal {
                action.phase = Phase::Dwell {
                    since_s: now,
                    turned_rad: 0.0,
                    last_yaw: pose.yaw,
                };
            } else {
                return true;
            }
        }
    }
    false
}

/// Off the route or stalled on it: a new route from where the chair is, a few times,
/// then the action is given up.
fn replan_current(rt: &mut SearchRuntime, pose: Pose2, now: f64) {
    let fresh = rt.current.as_ref().and_then(|a| {
        (a.replans < rt.config.tuning.max_replans).then_some((a.candidate, a.replans))
    });
    match fresh.map(|(c, n)| {
        (
            c,
            n,
            plan_route(rt, pose, Vec2::new(c.pose.x, c.pose.y), Some(c.pose.yaw)),
        )
    }) {
        Some((_, n, Ok(route))) => {
            let route_id = new_route_id(rt);
            let a = rt.current.as_mut().unwrap();
            a.route = route;
            a.route_id = route_id;
            a.replans = n + 1;
            a.blocked_since_s = None;
            rt.stalled_since_s = Some(now);
        }
        Some((c, _, Err(_))) => abandon(rt, c.kind),
        None => {
            if let Some(kind) = rt.current.as_ref().map(|a| a.candidate.kind) {
                abandon(rt, kind);
            }
        }
    }
}

/// A live obstacle on the current route: a new route around it from where the chair is
/// (not counted as a replan); when none leads there any more, the action is given up.
fn reroute_current(rt: &mut SearchRuntime, pose: Pose2, now: f64) {
    let Some(c) = rt.current.as_ref().map(|a| a.candidate) else {
        return;
    };
    match plan_route(rt, pose, Vec2::new(c.pose.x, c.pose.y), Some(c.pose.yaw)) {
        Ok(route) => {
            let route_id = new_route_id(rt);
            let a = rt.current.as_mut().unwrap();
            a.route = route;
            a.route_id = route_id;
            a.blocked_since_s = None;
            rt.stalled_since_s = Some(now);
        }
        Err(e) => {
            tracing::debug!(action = ?c.kind, "no route around the live obstacles: {e}");
            abandon(rt, c.kind)
        }
    }
}

/// A route to `goal` (within 0.15 m, then 0.5 m; facing `yaw` if the footprint can turn
/// there, else any heading).
fn plan_route(
    rt: &mut SearchRuntime,
    pose: Pose2,
    goal: Vec2,
    yaw: Option<f32>,
) -> Result<Route, NavError> {
    plan_route_within(rt, pose, goal, yaw, &[0.15, 0.5])
}

/// [`plan_route`] with the goal tolerances to try, in order (each first facing `yaw`,
/// then, after the last, facing anywhere).
fn plan_route_within(
    rt: &mut SearchRuntime,
    pose: Pose2,
    goal: Vec2,
    yaw: Option<f32>,
    tolerances_m: &[f32],
) -> Result<Route, NavError> {
    let mut tries: Vec<(f32, Option<f32>)> = tolerances_m.iter().map(|&t| (t, yaw)).collect();
    if yaw.is_some()
        && let Some(&t) = tolerances_m.last()
    {
        tries.push((t, None));
    }
    // The full margin first; then a tight one, still above the guard's, for doorways
    // and gaps the chair only just fits through.
    let full = rt.config.route.margin_m;
    let tight = full.min(rt.profile.guard_margin_m + rt.config.tuning.tight_route_extra_m);
    let margins = [full, tight];
    let last = match plan_with(rt, pose, goal, &tries, &margins) {
        Ok(r) => {
            // A route leaves from here: any back-out is over, and the trail goes on.
            rt.retrace_to = None;
            return Ok(r);
        }
        Err(e) => e,
    };
    if let Some(f) = retrace_then_plan(rt, pose, goal, &tries, &margins) {
        return Ok(f);
    }
    Err(last)
}

/// The first route from `start` to `goal` over `margins` (outer) and the (tolerance, yaw)
/// `tries` (inner), or the last failure. Leaves the planner at the first margin.
fn plan_with(
    rt: &mut SearchRuntime,
    start: Pose2,
    goal: Vec2,
    tries: &[(f32, Option<f32>)],
    margins: &[f32; 2],
) -> Result<Route, NavError> {
    let mut last = None;
    let mut result = None;
    'margins: for (k, &margin) in margins.iter().enumerate() {
        if k > 0 && margin >= margins[0] {
            break;
        }
        rt.routes.config.margin_m = margin;
        for &(tolerance_m, yaw) in tries {
            let g = RouteGoal {
                position: goal,
                tolerance_m,
                yaw,
            };
            match rt.routes.plan(&rt.nav, start, g) {
                Ok(r) => {
                    result = Some(r);
                    break 'margins;
                }
                Err(e) => last = Some(e),
            }
        }
    }
    rt.routes.config.margin_m = margins[0];
    result.ok_or_else(|| last.expect("tried at least once"))
}

/// The chair is trapped when no route leaves where it stands: it followed a route (or
/// was pushed by the guard) into a gap narrower than the planner's margins. The poses it
/// drove through were clear, so back out along them, in reverse, to the first one from
/// which a route reaches `goal`, and go on from there.
fn retrace_then_plan(
    rt: &mut SearchRuntime,
    pose: Pose2,
    goal: Vec2,
    tries: &[(f32, Option<f32>)],
    margins: &[f32; 2],
) -> Option<Route> {
    // Trapped only if even the trail point a metre back cannot be reached by a route;
    // otherwise the goal is out of reach from there too, and backing out would not help.
    let points = retrace_steps(
        pose,
        rt.trail.iter().rev().copied(),
        rt.config.tuning.retrace_max_m,
    );
    let probe = points.iter().find(|p| p.back_m >= 1.0)?.pose;
    let tight = margins[1];
    rt.routes.config.margin_m = tight;
    let probe_goal = RouteGoal {
        position: Vec2::new(probe.x, probe.y),
        tolerance_m: 0.3,
        yaw: None,
    };
    let trapped = rt.routes.plan(&rt.nav, pose, probe_goal).is_err();
    rt.routes.config.margin_m = margins[0];
    let found = if trapped {
        points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.back_m >= 0.4)
            .find_map(|(i, p)| {
                plan_with(rt, p.pose, goal, tries, margins)
                    .ok()
                    .map(|r| (i, p.back_m, r))
            })
    } else {
        None
    };
    let (last, back, onward) = found?;
    // The points backed through leave the trail; it goes on from where the back-out ends.
    let end = &points[last];
    rt.trail.truncate(rt.trail.len() + 1 - end.trail_taken);
    rt.retrace_to = Some(Vec2::new(end.pose.x, end.pose.y));
    let mut legs: Vec<Leg> = points[..=last]
        .iter()
        .flat_map(|p| p.legs.iter().copied())
        .collect();
    legs.extend(onward.legs);
    let route = Route {
        start: pose,
        legs,
        cost_s: back / rt.config.route.reverse_mps + onward.cost_s,
    };
    rt.decisions.push((
        rt.last_replan_s,
        format!(
            "trapped at ({:.2}, {:.2}): backing out {back:.1} m along the way in",
            pose.x, pose.y
        ),
    ));
    Some(route)
}

/// One step back along the trail: the pose the chair had at a trail point, how far back
/// it lies, and the legs that undo the motion since.
#[derive(Debug, Clone, PartialEq)]
struct RetraceStep {
    pose: Pose2,
    back_m: f32,
    legs: Vec<Leg>,
    /// Trail points taken back to this one, itself included.
    trail_taken: usize,
}

/// The way back along `trail` (newest point first) from `pose`, at most `max_m` of
/// driving: each step drives straight back to the point (reversing where it lies behind
/// the heading, forward where the chair had reversed from it) and turns to the heading
/// the chair had there. The chair went through each of those footprints, so it fits
/// them again; turning somewhere else is what can wedge it.
fn retrace_steps(pose: Pose2, trail: impl Iterator<Item = Pose2>, max_m: f32) -> Vec<RetraceStep> {
    let mut out = Vec::new();
    let (mut cur, mut back_m) = (pose, 0.0);
    for (i, q) in trail.enumerate() {
        let d = Vec2::new(q.x - cur.x, q.y - cur.y);
        let dist = d.length();
        if dist < 0.05 && wrap_angle(q.yaw - cur.yaw).abs() < 0.1 {
            continue;
        }
        back_m += dist;
        if back_m > max_m {
            break;
        }
        let mut legs = Vec::new();
        let mut yaw = cur.yaw;
        if dist >= 0.05 {
            let reverse = d.dot(Vec2::from_angle(cur.yaw)) < 0.0;
            legs.push(Leg::Drive {
                to: Vec2::new(q.x, q.y),
                reverse,
            });
            yaw = if reverse {
                (-d).to_angle()
            } else {
                d.to_angle()
            };
        }
        if wrap_angle(q.yaw - yaw).abs() > 0.1 {
            legs.push(Leg::Turn { yaw: q.yaw });
        }
        out.push(RetraceStep {
            pose: q,
            back_m,
            legs,
            trail_taken: i + 1,
        });
        cur = q;
    }
    out
}

fn describe(c: &Candidate) -> String {
    match c.kind {
        ActionKind::LookAround { room } => format!("look around room {}", room.0),
        ActionKind::LookHere { room } => format!(
            "look around room {} from here ({:.2}, {:.2})",
            room.0, c.pose.x, c.pose.y
        ),
        ActionKind::Inspect { surface, room } => {
            format!("inspect surface {} in room {}", surface.0, room.0)
        }
        ActionKind::Explore {
            frontier_cm: [x, y],
        } => format!(
            "explore the frontier at ({:.2}, {:.2})",
            x as f32 / 100.0,
            y as f32 / 100.0
        ),
    }
}

/// `candidate` becomes the current action, travelling along `route`: the decision is
/// recorded and announced as a navigation goal.
fn start_travel(
    rt: &mut SearchRuntime,
    candidate: Candidate,
    promised_pose: Pose2,
    route: Route,
    now: f64,
    goals: &mut MessageWriter<NavigationGoal>,
) {
    let why = describe(&candidate);
    rt.decisions.push((now, why.clone()));
    goals.write(NavigationGoal {
        pose: candidate.pose,
        reason: why,
    });
    let route_id = new_route_id(rt);
    rt.current = Some(ActiveAction {
        candidate,
        promised_pose,
        route,
        route_id,
        replans: 0,
        phase: Phase::Travel,
        blocked_since_s: None,
        started_s: now,
    });
}

/// Routes to one frontier that fail this many times give it up.
const FRONTIER_ROUTE_FAILURES: u32 = 3;

/// Frontiers not to offer now: explored ones, and those no route reached on this map
/// update or too often.
fn frontiers_left_out(rt: &SearchRuntime) -> Vec<Vec2> {
    let failed = rt
        .frontier_failures
        .iter()
        .filter(|f| f.routes_failed >= FRONTIER_ROUTE_FAILURES || f.map_update == rt.map_updates)
        .map(|f| f.center);
    rt.explored.iter().copied().chain(failed).collect()
}

/// Counts a route to the frontier at `center` that failed (the same frontier: within
/// `explored_radius_m`, its centre moves a little as the map grows).
fn note_frontier_failure(rt: &mut SearchRuntime, center: Vec2) {
    let radius = rt.config.frontier.explored_radius_m;
    let map_update = rt.map_updates;
    match rt
        .frontier_failures
        .iter_mut()
        .find(|f| f.center.distance(center) < radius)
    {
        Some(f) => {
            *f = FrontierFailure {
                center,
                routes_failed: f.routes_failed + 1,
                map_update,
            }
        }
        None => rt.frontier_failures.push(FrontierFailure {
            center,
            routes_failed: 1,
            map_update,
        }),
    }
}

/// [`ActionOffer::explore_unseen_floor`]: an `Explore` action per frontier of the floor
/// the camera has not had in view, nearest first, left out where explored before or no
/// route reached.
fn unseen_floor_candidates(
    rt: &SearchRuntime,
    coverage: &CoverageGrid,
    field: &DistanceField,
    pan_tilt: bool,
) -> Vec<Candidate> {
    let dwell_s = rt.config.planning.look_around_dwell_s(pan_tilt);
    frontier::frontiers(
        &frontier::unseen_floor(&rt.known, coverage),
        &rt.nav,
        field,
        &frontiers_left_out(rt),
        &rt.config.frontier,
        rt.config.planning.turn_clearance_m,
    )
    .into_iter()
    .map(|f| explore_candidate(&f, dwell_s))
    .collect()
}

/// The `Explore` action that looks around from `f`'s pose.
fn explore_candidate(f: &Frontier, dwell_s: f32) -> Candidate {
    Candidate {
        kind: ActionKind::Explore {
            frontier_cm: [
                (f.center.x * 100.0).round() as i32,
                (f.center.y * 100.0).round() as i32,
            ],
        },
        pose: Pose2::new(f.goal.x, f.goal.y, f.yaw),
        // As every action offered without expected gains (`ActionOffer::expected_gains`).
        gain: 1.0,
        travel_m: f.travel_m,
        dwell_s,
    }
}

/// Starts driving to a frontier's pose to look around there. The frontier counts as
/// explored once looked at from there (a look that revealed nothing new does not bring
/// the chair back); left for a room the map revealed on the way, it stays a frontier.
/// False when no route reaches it (`note_frontier_failure`).
fn begin_exploring(
    rt: &mut SearchRuntime,
    f: Frontier,
    pose: Pose2,
    now: f64,
    goals: &mut MessageWriter<NavigationGoal>,
    pan_tilt: bool,
) -> bool {
    let dwell_s = rt.config.planning.look_around_dwell_s(pan_tilt);
    let candidate = explore_candidate(&f, dwell_s);
    let at = candidate.pose;
    match plan_route(rt, pose, f.goal, Some(f.yaw)) {
        Ok(route) => {
            rt.looked_from.push(f.goal);
            start_travel(rt, candidate, at, route, now, goals);
            true
        }
        Err(e) => {
            rt.decisions
                .push((now, format!("cannot {}: {e}", describe(&candidate))));
            note_frontier_failure(rt, f.center);
            false
        }
    }
}

/// Gives up the current action because the way on is blocked: not done, but it counts as
/// done on the second time.
fn abandon(rt: &mut SearchRuntime, kind: ActionKind) {
    tracing::debug!(action = ?kind, "action given up");
    let n = rt.stall_failures.entry(kind).or_default();
    *n += 1;
    if *n >= 2 {
        mark_done(rt, &kind, 1);
    }
    rt.current = None;
    rt.stalled_since_s = None;
}

/// Counts an action as done (`by` = 1) or as impossible (`u32::MAX`).
fn mark_done(rt: &mut SearchRuntime, kind: &ActionKind, by: u32) {
    match kind {
        ActionKind::LookAround { room } => {
            let e = rt.looks.entry(*room).or_default();
            *e = e.saturating_add(by);
        }
        ActionKind::Inspect { surface, .. } => {
            let e = rt.inspections.entry(*surface).or_default();
            *e = e.saturating_add(by);
        }
        ActionKind::Explore {
            frontier_cm: [x, y],
        } => {
            rt.explored
                .push(Vec2::new(*x as f32 / 100.0, *y as f32 / 100.0));
        }
        // Counted in `looked_from` when chosen.
        ActionKind::LookHere { .. } => {}
    }
}

/// A route to a drivable pose within reach of the target, ending facing it: the cheapest
/// of the poses around it the footprint can get to.
fn approach_path(rt: &mut SearchRuntime, pose: Pose2, t: Vec2) -> Result<Route, String> {
    let p = Vec2::new(pose.x, pose.y);
    let face = |from: Vec2| (t - from).y.atan2((t - from).x);
    if p.distance(t) <= rt.config.reach_m {
        return Ok(Route {
            start: pose,
            legs: vec![Leg::Turn { yaw: face(p) }],
            cost_s: 0.0,
        });
    }
    let field = rt.nav.distance_field(p, 0.8).map_err(|e| e.to_string())?;
    let turn = rt.config.planning.turn_clearance_m;
    let mut options: Vec<(f32, Vec2)> = Vec::new();
    // Rings inside reach, less the route's tolerance and some tracking error.
    let reach = (rt.config.reach_m - 0.12).max(0.5);
    for r in [0.6f32, 0.8, 0.9, 1.0, 1.1, reach] {
        for i in 0..24 {
            let a = i as f32 / 24.0 * std::f32::consts::TAU;
            let q = t + Vec2::new(a.cos(), a.sin()) * r.min(reach);
            let Some(c) = rt.nav.cell_of(q) else { continue };
            if !rt.nav.is_drivable(c) {
                continue;
            }
            // The chair turns to face the target there: prefer room to turn.
            let cramped = if rt.nav.obstacle_distance(c) < turn {
                4.0
            } else {
                0.0
            };
            if let Some(d) = field.to_cell(c) {
                options.push((d + cramped, q));
            }
        }
    }
    options.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Only poses the chair's rectangle fits at in some heading (a disc fits in more).
    let [len, wid] = rt.profile.footprint_m;
    // The tight margin: routes may end there with it too (see `plan_route_within`).
    let margin = rt
        .config
        .route
        .margin_m
        .min(rt.profile.guard_margin_m + rt.config.tuning.tight_route_extra_m);
    let fits = |q: Vec2| {
        (0..16).any(|k| {
            let yaw = k as f32 * std::f32::consts::TAU / 16.0;
            garvey_nav::footprint_guard::footprint_clearance_m(
                &rt.nav,
                Pose2::new(q.x, q.y, yaw),
                len,
                wid,
            ) >= margin
        })
    };
    let blocked = |q: Vec2| rt.approach_blocked.iter().any(|b| b.distance(q) < 0.3);
    let options: Vec<(f32, Vec2)> = options
        .into_iter()
        .filter(|(_, q)| fits(*q) && !blocked(*q))
        .collect();
    let mut last = None;
    for &(_, q) in options.iter().take(6) {
        // Tight tolerance: the poses are at most `reach_m` from the target already.
        match plan_route_within(rt, pose, q, Some(face(q)), &[0.08]) {
            Ok(f) => return Ok(f),
            Err(e) => last = Some(e),
        }
    }
    // None of those poses: any pose within reach, in any heading, that the route planner
    // finds itself (what makes an episode valid, `episode::target_viewpoint_route_m`).
    // Ends a hair inside reach so the follower's tolerance still counts as arrived.
    if last.is_some() || options.is_empty() {
        let within = (rt.config.reach_m - 0.05).max(0.3);
        match plan_route_within(rt, pose, t, None, &[within]) {
            Ok(route) => {
                let end = route.end();
                let end = Vec2::new(end.x, end.y);
                if !rt.approach_blocked.iter().any(|b| b.distance(end) < 0.3) {
                    return Ok(route);
                }
            }
            Err(e) => last = Some(e),
        }
    }
    Err(match last {
        Some(e) => format!("target unreachable: {e}"),
        None if !rt.approach_blocked.is_empty() => format!(
            "target unreachable: seen at ({:.2}, {:.2}), but the chair stalled on the way to \
             each of the {} poses within {} m of it it could plan to",
            t.x,
            t.y,
            rt.approach_blocked.len(),
            rt.config.reach_m
        ),
        None => format!(
            "target unreachable: seen at ({:.2}, {:.2}) but no drivable pose lies within {} m of it",
            t.x, t.y, rt.config.reach_m
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_base_rate_is_the_detectors_measured_recall_within_bounds() {
        let config = SearchConfig::default();
        let origin = |truth: bool, recall: &[(&str, f32)]| TargetOrigin {
            description: "target detector (test)".into(),
            simulator_truth: truth,
            measured_recall: recall.iter().map(|(c, r)| (c.to_string(), *r)).collect(),
        };
        let models = origin(false, &[("keys", 0.31), ("phone", 0.95), ("mug", 0.0)]);
        assert_eq!(
            calibrated_base_rate(&config, Some(&models), "keys"),
            Some(0.31)
        );
        // Never more than the configured rate, never less than the floor.
        assert_eq!(
            calibrated_base_rate(&config, Some(&models), "phone"),
            Some(0.9)
        );
        assert_eq!(
            calibrated_base_rate(&config, Some(&models), "mug"),
            Some(MIN_CALIBRATED_BASE_RATE)
        );
        // No figure for the class, the simulator's truth, no origin, or calibration off:
        // the configured rate stays.
        assert_eq!(calibrated_base_rate(&config, Some(&models), "wallet"), None);
        let truth = origin(true, &[("keys", 0.31)]);
        assert_eq!(calibrated_base_rate(&config, Some(&truth), "keys"), None);
        assert_eq!(calibrated_base_rate(&config, None, "keys"), None);
        let off = SearchConfig {
            calibrate_detection: false,
            ..SearchConfig::default()
        };
        assert_eq!(calibrated_base_rate(&off, Some(&models), "keys"), None);
    }

    /// A runtime on the two-room test map, searching for keys from the first room.
    fn two_room_runtime() -> SearchRuntime {
        let taxonomy = Taxonomy::embedded();
        let goal = SearchGoal {
            target: taxonomy.object_id("keys").unwrap(),
            confirm_confidence: 0.5,
            confirm_frames: 2,
        };
        let (rt, _view) = init_runtime(
            Box::new(crate::policies::exhaustive::ExhaustivePolicy),
            SearchConfig::default(),
            NavProfile::default(),
            &taxonomy,
            &goal,
            &garvey_core::testing::two_room_map(),
            Pose2::new(1.0, 1.0, 0.0),
            1,
        )
        .unwrap();
        rt
    }

    /// Backing out undoes the motion in reverse order: what the chair reversed into it
    /// leaves forward, the turns it made in place it turns back, and what it drove
    /// forward into it leaves reversing, so it never turns where it did not.
    #[test]
    fn backing_out_replays_the_drives_and_the_turns_in_reverse() {
        let rt = two_room_runtime();
        assert!(rt.trail.is_empty());
        use std::f32::consts::FRAC_PI_2;
        // East 1 m, a quarter turn left in place, then 0.5 m reversing south.
        let mut trail: Vec<Pose2> = (0..=5)
            .map(|i| Pose2::new(0.2 * i as f32, 0.0, 0.0))
            .collect();
        trail.extend([0.4, 0.8, 1.2, FRAC_PI_2].map(|yaw| Pose2::new(1.0, 0.0, yaw)));
        trail.extend([-0.2, -0.4].map(|y| Pose2::new(1.0, y, FRAC_PI_2)));
        let here = Pose2::new(1.0, -0.5, FRAC_PI_2);
        let steps = retrace_steps(here, trail.iter().rev().copied(), 2.5);
        let legs: Vec<Leg> = steps.iter().flat_map(|s| s.legs.clone()).collect();
        let drive = |x: f32, y: f32, reverse| Leg::Drive {
            to: Vec2::new(x, y),
            reverse,
        };
        let mut want = vec![
            drive(1.0, -0.4, false),
            drive(1.0, -0.2, false),
            drive(1.0, 0.0, false),
        ];
        want.extend([1.2, 0.8, 0.4, 0.0].map(|yaw| Leg::Turn { yaw }));
        want.extend((0..5).rev().map(|i| drive(0.2 * i as f32, 0.0, true)));
        assert_eq!(legs.len(), want.len(), "{legs:?}");
        for (got, want) in legs.iter().zip(&want) {
            match (got, want) {
                (Leg::Turn { yaw: a }, Leg::Turn { yaw: b }) => {
                    assert!((a - b).abs() < 1e-5, "{legs:?}")
                }
                (Leg::Drive { to: a, reverse: r }, Leg::Drive { to: b, reverse: q }) => {
                    assert!(a.distance(*b) < 1e-5 && r == q, "{legs:?}")
                }
                _ => panic!("{got:?} where {want:?} was due: {legs:?}"),
            }
        }
        let last = steps.last().unwrap();
        assert!((last.back_m - 1.5).abs() < 1e-4 && last.pose == trail[0]);
        assert_eq!(last.trail_taken, trail.len());
        // At most max_m of driving back.
        let short = retrace_steps(here, trail.iter().rev().copied(), 0.7);
        assert!(short.last().unwrap().back_m <= 0.7 && short.len() < steps.len());
    }

    /// While the chair backs out along its trail, the trail records nothing (it would
    /// record the way back in); it goes on once the chair is where the back-out ends.
    #[test]
    fn the_trail_records_nothing_while_backing_out_along_it() {
        let mut rt = two_room_runtime();
        watch_progress(&mut rt, Pose2::new(1.0, 1.0, 0.0), 0.0);
        assert_eq!(rt.trail.len(), 1);
        rt.retrace_to = Some(Vec2::new(2.0, 1.0));
        watch_progress(&mut rt, Pose2::new(1.5, 1.0, 0.0), 1.0);
        watch_progress(&mut rt, Pose2::new(1.5, 1.0, 1.0), 2.0);
        assert_eq!(rt.trail.len(), 1);
        watch_progress(&mut rt, Pose2::new(1.95, 1.0, 0.0), 3.0);
        assert_eq!(rt.retrace_to, None);
        assert_eq!(rt.trail.len(), 2);
        watch_progress(&mut rt, Pose2::new(1.95, 1.0, 0.5), 4.0);
        assert_eq!(rt.trail.len(), 3, "a turn in place is a trail point");
        // A back-out given up before its end: the next route that leaves ends it too.
        rt.retrace_to = Some(Vec2::new(5.0, 5.0));
        let here = Pose2::new(1.0, 1.0, 0.0);
        assert!(plan_route(&mut rt, here, Vec2::new(1.6, 1.0), None).is_ok());
        assert_eq!(rt.retrace_to, None);
    }

    fn found_at(x: f32, y: f32) -> FoundTarget {
        FoundTarget {
            position: Vec3::new(x, y, 0.7),
            confidence: 0.9,
            seen_s: 3.0,
        }
    }

    /// A confirmed target no route reaches is set aside (the search goes on, and nothing
    /// near it is confirmed again) up to `max_set_aside` times; the next one ends the
    /// mission as unreachable.
    #[test]
    fn unreachable_confirmed_targets_are_set_aside_up_to_the_limit() {
        let mut rt = two_room_runtime();
        let limit = rt.config.tuning.max_set_aside;
        assert!(limit >= 1);
        for i in 0..limit {
            rt.found = Some(found_at(2.0 + i as f32, 3.0));
            rt.approach_attempts = 3;
            assert!(set_aside_found(&mut rt, 10.0, "target unreachable: test"));
            assert_eq!(rt.found, None);
            assert_eq!(rt.approach_attempts, 0);
            assert_eq!(rt.set_aside.len(), i as usize + 1);
        }
        assert!(near_set_aside(&rt.set_aside, Vec3::new(2.2, 3.1, 0.7)));
        assert!(!near_set_aside(&rt.set_aside, Vec3::new(2.0, 1.0, 0.7)));
        assert!(rt.decisions.iter().any(|(_, d)| d.contains("set aside")));
        rt.found = Some(found_at(7.0, 1.0));
        assert!(!set_aside_found(&mut rt, 11.0, "target unreachable: test"));
        assert!(
            rt.found.is_some(),
            "the last one stays found, to end the mission"
        );
        assert_eq!(
            garvey_core::ecs::set_aside_note(&rt.set_aside),
            format!(" ({limit} targets seen out of reach, set aside)")
        );
    }

    /// Nothing to set aside without a confirmed target, and `max_set_aside = 0` keeps
    /// the old rule: the first unreachable target ends the mission.
    #[test]
    fn no_target_or_no_allowance_sets_nothing_aside() {
        let mut rt = two_room_runtime();
        assert!(!set_aside_found(&mut rt, 1.0, "target unreachable: test"));
        rt.config.tuning.max_set_aside = 0;
        rt.found = Some(found_at(2.0, 3.0));
        assert!(!set_aside_found(&mut rt, 1.0, "target unreachable: test"));
        assert!(rt.set_aside.is_empty());
        assert_eq!(garvey_core::ecs::set_aside_note(&[]), "");
    }

    /// On a map that grows, a target set aside as out of reach is let go once the map
    /// holds more floor by it, and setting it aside again there does not count against
    /// `max_set_aside` again.
    #[test]
    fn a_set_aside_target_is_let_go_when_the_map_grows_by_it() {
        let mut rt = two_room_runtime();
        let (w, h) = (rt.known.width, rt.known.height);
        rt.known = OccupancyGrid::filled(
            rt.known.origin,
            rt.known.resolution_m,
            w,
            h,
            CellState::Unknown,
        );
        rt.found = Some(found_at(2.0, 3.0));
        assert!(set_aside_found(&mut rt, 10.0, "target unreachable: test"));
        assert_eq!((rt.set_aside_floor[0], rt.set_aside_spots), (0, 1));
        release_set_aside(&mut rt, 11.0);
        assert_eq!(rt.set_aside.len(), 1, "nothing new known: still set aside");
        let p = Vec2::new(2.0, 3.0);
        for y in 0..h {
            for x in 0..w {
                if rt.known.center_of(x, y).distance(p) < 1.0 {
                    rt.known.set(x, y, CellState::Free);
                }
            }
        }
        let free = free_cells_within(&rt.known, p, set_aside_floor_radius(&rt));
        assert!(free > 0 && free == free_cells_within(&rt.known, p, 1.0));
        release_set_aside(&mut rt, 12.0);
        assert!(rt.set_aside.is_empty() && rt.set_aside_floor.is_empty());
        assert!(near_set_aside(&rt.released, Vec3::new(2.1, 3.0, 0.7)));
        rt.found = Some(found_at(2.1, 3.0));
        assert!(set_aside_found(&mut rt, 20.0, "target unreachable: test"));
        assert_eq!(rt.set_aside_spots, 1, "the same spot again");
        assert_eq!(
            free_cells_within(&rt.known, Vec2::new(-50.0, -50.0), 1.0),
            0
        );
    }

    /// The close look from within reach: seen again ends it at once; not seen for the
    /// whole look while in view in at least half the frames rejects the target; too rarely
    /// in view to say counts it found, as without the look.
    #[test]
    fn the_close_look_on_arrival_finds_rejects_or_cannot_say() {
        let look = |frames, in_view, seen_again| ArrivalLook {
            since_s: 10.0,
            frames,
            in_view,
            seen_again,
        };
        // (frames, in view, seen again, now): the verdict.
        let cases = [
            ((2, 2, true, 10.5), ArrivalVerdict::SeenAgain),
            ((20, 20, false, 12.9), ArrivalVerdict::Wait),
            ((45, 23, false, 13.0), ArrivalVerdict::Rejected),
            ((45, 22, false, 13.0), ArrivalVerdict::NotInView),
            ((0, 0, false, 13.0), ArrivalVerdict::NotInView),
        ];
        for ((frames, in_view, seen, now), verdict) in cases {
            let got = judge_arrival_look(&look(frames, in_view, seen), now, 3.0);
            assert_eq!(
                got, verdict,
                "{frames} frames, {in_view} in view, seen {seen}"
            );
        }
    }

    /// A rejected target frees the search (no target, no approach) and is not confirmed
    /// again there until `verify_again_after_s` has passed (rejected twice, never); the simulator's truth, a
    /// target seen again on the way and a zero look time get no look.
    #[test]
    fn a_target_the_close_look_rejects_is_not_confirmed_again_for_a_while() {
        let mut rt = two_room_runtime();
        rt.found = Some(found_at(2.0, 3.0));
        assert!(begin_arrival_look(&mut rt, 20.0));
        assert!(!begin_arrival_look(&mut rt, 20.1), "one look at a time");
        reject_found(&mut rt, 23.0);
        assert!(rt.found.is_none() && rt.arrival_look.is_none() && rt.approach.is_none());
        let near = Vec3::new(2.2, 3.1, 0.7);
        assert!(rejected_recently(&rt, near, 23.0 + 59.0));
        assert!(!rejected_recently(&rt, near, 23.0 + 61.0));
        assert!(!rejected_recently(&rt, Vec3::new(3.0, 3.0, 0.7), 24.0));
        rt.found = Some(found_at(2.1, 3.0));
        reject_found(&mut rt, 90.0);
        assert!(
            rejected_recently(&rt, near, 1e6),
            "rejected twice: for good"
        );
        rt.found = Some(found_at(2.0, 3.0));
        rt.looks_on_arrival = false;
        assert!(!begin_arrival_look(&mut rt, 30.0));
        rt.looks_on_arrival = true;
        rt.found_seen_again = true;
        assert!(!begin_arrival_look(&mut rt, 30.0), "seen again on the way");
        rt.found_seen_again = false;
        rt.config.tuning.arrival_look_s = 0.0;
        assert!(!begin_arrival_look(&mut rt, 30.0));
    }

    fn settings(text: &str) -> PluginSettings {
        let mut s = PluginSettings::empty("planner", "indirect");
        s.table = text.parse().unwrap();
        s
    }

    #[test]
    fn navigation_settings_left_under_the_planner_are_sent_where_they_went() {
        for (text, key) in [
            ("clearance_m = 0.35", "clearance_m"),
            ("guard = { margin_m = 0.05 }", "guard"),
            ("follower = { cruise_mps = 0.5 }", "follower"),
            ("depth_obstacles = true", "depth_obstacles"),
            ("tuning = { off_route_m = 0.4 }", "off_route_m"),
        ] {
            let e = SearchConfig::from_settings(&settings(text))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(key) && e.contains("[plugins.navigation]"),
                "{text}: {e}"
            );
        }
        assert!(SearchConfig::from_settings(&settings("tuning = { max_replans = 2 }")).is_ok());
    }
}
