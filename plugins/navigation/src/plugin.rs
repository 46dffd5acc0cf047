//! [`NavigationPlugin`]: the `navigation` slot's `follower`. Each tick, in `NavSet`, it
//! drives the planner's [`NavRequest`] with garvey-nav's route follower and footprint
//! guard on its own clearance-inflated grid (the local costmap, in Nav2's words; the
//! planner plans on a grid of its own built the same way), writes the `DriveRequest` and
//! the [`NavFeedback`].

use crate::drive::{GuardInputs, execute};
use crate::nav2_goals::follow_externally;
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    ExternalGoalState, ExternalNavGoal, ExternalNavProgress, ExternalVelocity, FloorMap,
    LatestFrame, LiveObstacles, MissionClock, NavCommand, NavFeedback, NavProfile, NavRequest,
    Robot, RobotPose,
};
use garvey_core::plugin::{Plugin, PluginRegistry, PluginSettings};
use garvey_core::safety::{DriveRequest, SafeDriveCommand, SafetyLimits};
use garvey_core::{App, CoreError, NavSet};
use garvey_nav::follower::{FollowerConfig, RouteFollower, Twist, obstacle_ahead_m};
use garvey_nav::footprint_guard::{GuardConfig, RolloutLimits};
use garvey_nav::nav_grid::NavGrid;
use garvey_nav::obstacle_layer::{ObstacleLayer, ObstacleLayerConfig};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Who drives a route.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Navigator {
    /// garvey's route follower and footprint guard.
    #[default]
    Garvey,
    /// Nav2, through the ROS 2 bridge's `NavigateToPose` client (`[plugins.ros2]
    /// navigate_to_pose = true`): each route becomes a goal at its end, and Nav2's
    /// velocity (`cmd_vel_nav`) the drive request, which the safety governor limits.
    /// Stops and turns in place stay garvey's, and cancel the goal.
    Nav2,
}

/// Settings of the navigation slot (`[plugins.navigation]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavigationConfig {
    /// Radius the map is inflated by (the chair as a disc), metres; planners read it from
    /// core's `NavProfile` and inflate their grid by the same.
    pub clearance_m: f32,
    /// A route is stopped and reported off when the chair is this far from it, metres.
    pub off_route_m: f32,
    /// Keep obstacles seen in the depth image that the map lacks (0.12-1.35 m high, within
    /// 3 m: a moved chair, a person) in a live layer that the footprint guard and the
    /// planner's routes both respect (`obstacle_layer` sets how). Off by default in
    /// simulation, where the map is the generator's; on in `scenarios/robot.toml`.
    pub depth_obstacles: bool,
    /// The live layer: decay time, range, heights (see `garvey_nav::obstacle_layer`).
    pub obstacle_layer: ObstacleLayerConfig,
    /// Who drives routes: `garvey` (the default) or `nav2`.
    pub navigator: Navigator,
    /// With `navigator = "nav2"`: a velocity from Nav2 older than this is zero, seconds.
    pub nav2_velocity_timeout_s: f64,
    /// Path following.
    pub follower: FollowerConfig,
    /// The footprint guard: every command is rolled out with the chair's rectangle
    /// before it is sent (see `garvey_nav::footprint_guard`).
    pub guard: GuardConfig,
}

impl Default for NavigationConfig {
    fn default() -> Self {
        Self {
            clearance_m: NavProfile::default().clearance_m,
            off_route_m: 0.3,
            depth_obstacles: false,
            obstacle_layer: ObstacleLayerConfig::default(),
            navigator: Navigator::Garvey,
            nav2_velocity_timeout_s: 0.5,
            follower: FollowerConfig::default(),
            guard: GuardConfig::default(),
        }
    }
}

impl NavigationConfig {
    /// The slot's settings, checked: a value that would panic or mislead mid-mission is
    /// refused with its field.
    pub fn from_settings(settings: &PluginSettings) -> Result<Self, CoreError> {
        let config: NavigationConfig = settings.parse()?;
        let bad = |field: &str, why: String| CoreError::Invalid {
            origin: format!("{} [plugins.navigation]", settings.origin),
            message: format!("{field}: {why}"),
        };
        if !(config.clearance_m > 0.0 && config.clearance_m < 1.0) {
            return Err(bad(
                "clearance_m",
                format!("must be within 0..1 m, got {}", config.clearance_m),
            ));
        }
        if !(config.off_route_m > 0.0 && config.off_route_m.is_finite()) {
            return Err(bad(
                "off_route_m",
                format!("must be positive, got {}", config.off_route_m),
            ));
        }
        let f = &config.follower;
        for (field, v) in [
            ("follower.max_turn_rps", f.max_turn_rps),
            ("follower.cruise_mps", f.cruise_mps),
            ("follower.lookahead_m", f.lookahead_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(field, format!("must be positive, got {v}")));
            }
        }
        let [len, wid] = config.guard.footprint_m;
        if !(len > 0.0 && wid > 0.0 && len.is_finite() && wid.is_finite()) {
            return Err(bad(
                "guard.footprint_m",
                format!("must be positive, got [{len}, {wid}]"),
            ));
        }
        if !(config.guard.margin_m >= 0.0 && config.guard.margin_m.is_finite()) {
            return Err(bad(
                "guard.margin_m",
                format!("must be 0 or more, got {}", config.guard.margin_m),
            ));
        }
        if !(config.nav2_velocity_timeout_s > 0.0 && config.nav2_velocity_timeout_s <= 1.0) {
            return Err(bad(
                "nav2_velocity_timeout_s",
                format!(
                    "must be within 0..1 s (the safety watchdog's order), got {}",
                    config.nav2_velocity_timeout_s
                ),
            ));
        }
        if let Err((field, why)) = config.obstacle_layer.check() {
            return Err(bad(&format!("obstacle_layer.{field}"), why));
        }
        Ok(config)
    }

    /// What planners plan against.
    pub fn profile(&self) -> NavProfile {
        NavProfile {
            clearance_m: self.clearance_m,
            footprint_m: self.guard.footprint_m,
            guard_margin_m: self.guard.margin_m,
            depth_obstacles: self.depth_obstacles,
            cruise_mps: self.follower.cruise_mps,
        }
    }
}

/// The navigation plugin.
pub struct NavigationPlugin {
    /// Settings.
    pub config: NavigationConfig,
}

impl NavigationPlugin {
    /// The role this plugin fills.
    pub const ROLE: &'static str = "navigation";
}

/// Registers `follower` under the role `navigation`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register(NavigationPlugin::ROLE, "follower", |s: &PluginSettings| {
        Ok(Box::new(NavigationPlugin {
            config: NavigationConfig::from_settings(s)?,
        }) as Box<dyn Plugin>)
    });
}

impl Plugin for NavigationPlugin {
    fn name(&self) -> &str {
        "follower"
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        app.insert_resource(self.config.profile());
        app.insert_resource(NavState {
            config: self.config,
            grid: None,
            layer: None,
            follower: None,
            last_frame_s: None,
            nav2_unanswered: None,
        });
        app.insert_resource(LiveObstacles::default());
        if self.config.navigator == Navigator::Nav2 {
            app.insert_resource(ExternalNavGoal::default());
            app.insert_resource(ExternalNavProgress::default());
            app.insert_resource(ExternalVelocity::default());
        }
        app.add_systems_in_set(NavSet, drive_request);
        Ok(())
    }
}

/// The grid, the route being followed and the last frame looked at for obstacles.
#[derive(Resource)]
struct NavState {
    config: NavigationConfig,
    grid: Option<NavGrid>,
    /// The live obstacle layer over `grid`'s cells (with `depth_obstacles`).
    layer: Option<ObstacleLayer>,
    follower: Option<(u64, RouteFollower)>,
    last_frame_s: Option<f64>,
    /// With Nav2: the goal Nav2 has not answered yet, since when, and whether that was
    /// reported.
    nav2_unanswered: Option<(u64, f64, bool)>,
}

/// A Nav2 goal unanswered this long is reported (the bridge's `navigate_to_pose` off, or
/// no Nav2 running), seconds.
const NAV2_SILENT_WARN_S: f64 = 5.0;

/// Reports once a goal Nav2 has not heard of within [`NAV2_SILENT_WARN_S`].
fn watch_nav2_answer(
    unanswered: &mut Option<(u64, f64, bool)>,
    goal: u64,
    answered: bool,
    now: f64,
) {
    if answered {
        *unanswered = None;
        return;
    }
    let (id, since, reported) = unanswered.get_or_insert((goal, now, false));
    if *id != goal {
        *unanswered = Some((goal, now, false));
    } else if !*reported && now - *since >= NAV2_SILENT_WARN_S {
        *reported = true;
        tracing::warn!(
            goal,
            "Nav2 has not answered the NavigateToPose goal in {NAV2_SILENT_WARN_S} s: is \
             `navigate_to_pose = true` set for the ROS 2 bridge, and is Nav2's navigator up?"
        );
    }
}

/// With `navigator = "nav2"`: the goal written for the bridge, and what Nav2 said back.
type ExternalNavigator<'w> = (
    Option<ResMut<'w, ExternalNavGoal>>,
    Option<Res<'w, ExternalNavProgress>>,
    Option<Res<'w, ExternalVelocity>>,
);

/// `NavSet`: the planner's request of this tick, driven and guarded.
#[allow(clippy::too_many_arguments)]
fn drive_request(
    mut commands: Commands,
    clock: Res<MissionClock>,
    request: Res<NavRequest>,
    mut feedback: ResMut<NavFeedback>,
    mut state: ResMut<NavState>,
    map: Option<Res<FloorMap>>,
    (frame, mut live): (Res<LatestFrame>, ResMut<LiveObstacles>),
    robots: Query<&RobotPose, With<Robot>>,
    (last_command, limits): (Option<Res<SafeDriveCommand>>, Option<Res<SafetyLimits>>),
    external: ExternalNavigator,
) {
    let now = clock.time_s;
    let state = &mut *state;
    let cfg = state.config;
    // The first map, and every update of it (a `/map` update): the grid and the live
    // layer start again from it (the layer's marks come back with the next frames).
    if let Some(map) = &map
        && (state.grid.is_none() || map.is_changed())
    {
        let grid = NavGrid::new(&map.grid, cfg.clearance_m, false);
        state.layer = cfg
            .depth_obstacles
            .then(|| ObstacleLayer::new(&grid, cfg.obstacle_layer));
        if state.layer.is_some() && !live.points.is_empty() {
            *live = LiveObstacles {
                generation: live.generation + 1,
                points: Vec::new(),
                resolution_m: grid.resolution_m,
            };
        }
        state.grid = Some(grid);
    }
    let pose = robots.iter().next().map(|p| p.0);
    // A request from another tick is not driven: a planner that fell silent stops the chair.
    let command = if request.stamp_s == now {
        &request.command
    } else {
        &NavCommand::Stop
    };
    *feedback = NavFeedback {
        stamp_s: now,
        ..NavFeedback::default()
    };
    // With Nav2 driving, a route is its goal (and nothing else is: the goal is cancelled).
    let (mut external_goal, progress, velocity) = external;
    if cfg.navigator == Navigator::Nav2
        && let Some(goal) = external_goal.as_mut()
    {
        goal.goal = None;
        if let NavCommand::Follow(r) = command {
            let progress = progress.as_deref().copied().unwrap_or_default();
            let answered = progress.id == r.id && progress.state != ExternalGoalState::Sent;
            watch_nav2_answer(&mut state.nav2_unanswered, r.id, answered, now);
            let step = follow_externally(
                r,
                &progress,
                &velocity.as_deref().copied().unwrap_or_default(),
                now,
                cfg.nav2_velocity_timeout_s,
            );
            goal.goal = step.goal;
            feedback.route_id = Some(r.id);
            feedback.status = step.status;
            feedback.remaining_m = step.remaining_m;
            request_drive(&mut commands, step.twist, now);
            return;
        }
    }
    let (Some(grid), Some(pose)) = (state.grid.as_mut(), pose) else {
        request_drive(&mut commands, Twist::default(), now);
        return;
    };
    if let Some(layer) = state.layer.as_mut()
        && let Some(f) = &frame.0
        && state.last_frame_s != Some(f.stamp_s)
    {
        state.last_frame_s = Some(f.stamp_s);
        let update = layer.update(f, Vec2::new(pose.x, pose.y), now);
        if update.changed() && grid.set_live_obstacles(layer.cells()) {
            tracing::debug!(
                t = now,
                cells = layer.len(),
                ?update,
                "live obstacles changed"
            );
            tracing::trace!(points = ?layer.points(), "live obstacles");
            *live = LiveObstacles {
                generation: live.generation + 1,
                points: layer.points(),
                resolution_m: grid.resolution_m,
            };
        }
    }
    let obstacle = frame
        .0
        .as_ref()
        .filter(|f| f.depth_m.len() == (f.intrinsics.width * f.intrinsics.height) as usize)
        .and_then(|f| obstacle_ahead_m(f, &cfg.follower, 4));
    let follower = match command {
        NavCommand::Follow(r) => {
            if state.follower.as_ref().is_none_or(|(id, _)| *id != r.id) {
                state.follower = Some((r.id, RouteFollower::new(cfg.follower, r.route.clone())));
            }
            feedback.route_id = Some(r.id);
            state.follower.as_mut().map(|(_, f)| f)
        }
        _ => None,
    };
    // The rollout starts from what the governor last commanded and obeys its limits.
    let guard = GuardInputs {
        grid,
        config: &cfg.guard,
        // The limits as the governor applies them (within the hard ceilings).
        limits: limits.map_or(RolloutLimits::default(), |l| {
            let l = l.within_ceilings();
            RolloutLimits {
                linear_accel_mps2: l.max_linear_accel_mps2,
                angular_accel_rps2: l.max_angular_accel_rps2,
                max_reverse_mps: l.max_reverse_mps,
            }
        }),
        current: last_command.map_or(Twist::default(), |c| Twist {
            linear_mps: c.linear_mps(),
            angular_rps: c.angular_rps(),
        }),
    };
    let done = execute(
        command,
        follower,
        &cfg.follower,
        &guard,
        pose,
        obstacle,
        cfg.off_route_m,
    );
    feedback.status = done.status;
    feedback.remaining_m = done.remaining_m;
    request_drive(&mut commands, done.twist, now);
}

/// The tick's one drive request.
fn request_drive(commands: &mut Commands, t: Twist, now: f64) {
    commands.insert_resource(DriveRequest {
        linear_mps: t.linear_mps,
        angular_rps: t.angular_rps,
        stamp_s: now,
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{FollowRoute, Leg, NavStatus, Route};
    use garvey_core::frames::Pose2;
    use garvey_core::testing::two_room_map;

    /// An app with the navigation plugin, the two-room map and the chair at (1, 2).
    fn app() -> App {
        let mut app = App::new();
        app.insert_resource(two_room_map());
        app.add_plugin(NavigationPlugin {
            config: NavigationConfig::default(),
        })
        .unwrap();
        app.world
            .spawn((Robot::default(), RobotPose(Pose2::new(1.0, 2.0, 0.0))));
        app
    }

    fn follow(now: f64) -> NavRequest {
        NavRequest {
            stamp_s: now,
            command: NavCommand::Follow(FollowRoute {
                id: 7,
                route: Route {
                    start: Pose2::new(1.0, 2.0, 0.0),
                    legs: vec![Leg::Drive {
                        to: Vec2::new(3.0, 2.0),
                        reverse: false,
                    }],
                    cost_s: 3.0,
                },
                guard_stops: true,
                give_up: false,
            }),
        }
    }

    #[test]
    fn a_request_of_this_tick_is_driven_and_reported() {
        let mut app = app();
        app.insert_resource(follow(0.0));
        app.update();
        let drive = *app.world.resource::<DriveRequest>();
        assert!(drive.linear_mps > 0.0, "{drive:?}");
        let fb = *app.world.resource::<NavFeedback>();
        assert_eq!((fb.route_id, fb.status), (Some(7), NavStatus::Driving));
        assert!((fb.remaining_m - 2.0).abs() < 0.05, "{fb:?}");
    }

    #[test]
    fn a_request_from_an_earlier_tick_stops_the_chair() {
        let mut app = app();
        app.insert_resource(follow(0.0));
        app.update();
        // The planner falls silent: the request still says tick 0.
        app.update();
        let drive = *app.world.resource::<DriveRequest>();
        assert_eq!((drive.linear_mps, drive.angular_rps), (0.0, 0.0));
        assert_eq!(app.world.resource::<NavFeedback>().status, NavStatus::Idle);
    }

    /// `navigator = "nav2"`: the route is Nav2's goal, Nav2's velocity the drive request
    /// while the goal is under way, and a stop cancels the goal.
    #[test]
    fn with_nav2_a_route_is_a_goal_and_its_velocity_the_drive_request() {
        use garvey_core::ecs::{ExternalGoalState, ExternalNavGoal, ExternalVelocity};
        let mut app = App::new();
        app.insert_resource(two_room_map());
        app.add_plugin(NavigationPlugin {
            config: NavigationConfig {
                navigator: Navigator::Nav2,
                ..NavigationConfig::default()
            },
        })
        .unwrap();
        app.world
            .spawn((Robot::default(), RobotPose(Pose2::new(1.0, 2.0, 0.0))));
        app.insert_resource(follow(0.0));
        app.update();
        let goal = app.world.resource::<ExternalNavGoal>().goal;
        assert_eq!(goal, Some((7, Pose2::new(3.0, 2.0, 0.0))));
        let drive = *app.world.resource::<DriveRequest>();
        assert_eq!(
            (drive.linear_mps, drive.angular_rps),
            (0.0, 0.0),
            "not accepted yet"
        );
        // Accepted, and Nav2's controller says 0.3 m/s (for the next tick's time).
        let next = |app: &App| {
            let c = app.world.resource::<MissionClock>();
            c.time_s + c.dt_s
        };
        let now = next(&app);
        app.insert_resource(ExternalNavProgress {
            id: 7,
            state: ExternalGoalState::Active,
            distance_remaining_m: Some(1.2),
        });
        app.insert_resource(ExternalVelocity {
            linear_mps: 0.3,
            angular_rps: 0.0,
            stamp_s: now,
        });
        app.insert_resource(follow(now));
        app.update();
        let drive = *app.world.resource::<DriveRequest>();
        assert_eq!(drive.linear_mps, 0.3);
        let fb = *app.world.resource::<NavFeedback>();
        assert_eq!((fb.status, fb.remaining_m), (NavStatus::Driving, 1.2));
        // The planner stops: the goal is withdrawn.
        let now = next(&app);
        app.insert_resource(NavRequest {
            stamp_s: now,
            command: NavCommand::Stop,
        });
        app.update();
        assert_eq!(app.world.resource::<ExternalNavGoal>().goal, None);
        let drive = *app.world.resource::<DriveRequest>();
        assert_eq!((drive.linear_mps, drive.angular_rps), (0.0, 0.0));
    }

    #[test]
    fn a_nav2_goal_unanswered_for_5_s_is_reported_once() {
        let mut w = None;
        watch_nav2_answer(&mut w, 3, false, 10.0);
        watch_nav2_answer(&mut w, 3, false, 14.9);
        assert_eq!(w, Some((3, 10.0, false)));
        watch_nav2_answer(&mut w, 3, false, 15.0);
        assert_eq!(w, Some((3, 10.0, true)), "reported");
        // A new goal starts the wait again; an answer ends it.
        watch_nav2_answer(&mut w, 4, false, 16.0);
        assert_eq!(w, Some((4, 16.0, false)));
        watch_nav2_answer(&mut w, 4, true, 16.5);
        assert_eq!(w, None);
    }

    #[test]
    fn the_profile_is_published_when_built() {
        let app = app();
        let p = *app.world.resource::<NavProfile>();
        assert_eq!(p, NavigationConfig::default().profile());
        assert_eq!(p.footprint_m, GuardConfig::default().footprint_m);
        // Core's default profile is this plugin's default configuration.
        assert_eq!(p, NavProfile::default());
        let faster = NavigationConfig {
            follower: FollowerConfig {
                cruise_mps: 0.5,
                ..FollowerConfig::default()
            },
            ..NavigationConfig::default()
        };
        assert_eq!(faster.profile().cruise_mps, 0.5);
    }

    #[test]
    fn settings_that_would_misbehave_are_refused_with_their_field() {
        let parse = |text: &str| {
            let mut s = PluginSettings::empty("navigation", "follower");
            s.table = text.parse().unwrap();
            NavigationConfig::from_settings(&s)
        };
        assert!(parse("clearance_m = 0.3").is_ok());
        for (text, field) in [
            ("clearance_m = 0.0", "clearance_m"),
            ("off_route_m = nan", "off_route_m"),
            (
                "follower = { max_turn_rps = -1.0 }",
                "follower.max_turn_rps",
            ),
            ("guard = { footprint_m = [1.1, 0.0] }", "guard.footprint_m"),
            ("guard = { margin_m = -0.1 }", "guard.margin_m"),
            ("nav2_velocity_timeout_s = 5.0", "nav2_velocity_timeout_s"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(
                e.contains(field) && e.contains("[plugins.navigation]"),
                "{text}: {e}"
            );
        }
        let e = parse("clearence_m = 0.3").unwrap_err().to_string();
        assert!(e.contains("clearence_m"), "{e}");
    }
}
