//! One tick's [`NavCommand`] executed: the twist to request and what to tell the planner.
//! Pure: the grid, the follower and the guard's inputs are passed in.

use garvey_core::ecs::{NavCommand, NavStatus};
use garvey_core::frames::{Pose2, wrap_angle};
use garvey_nav::follower::{FollowStatus, FollowerConfig, RouteFollower, Twist, turn_towards};
use garvey_nav::footprint_guard::{GuardConfig, RolloutLimits, guard};
use garvey_nav::nav_grid::NavGrid;
use glam::Vec2;

/// What the guard needs besides the twist: the grid, its settings, the governor's
/// limits and the command it sent last (the rollout starts from there).
pub struct GuardInputs<'a> {
    /// Clearance-inflated grid with obstacle distances.
    pub grid: &'a NavGrid,
    /// Footprint and margin.
    pub config: &'a GuardConfig,
    /// Acceleration and reverse limits of the governor.
    pub limits: RolloutLimits,
    /// What the governor commanded last.
    pub current: Twist,
}

impl GuardInputs<'_> {
    /// `wanted`, or the nearest command whose rollout keeps the footprint clear.
    pub fn guard(&self, pose: Pose2, wanted: Twist) -> Twist {
        guard(
            self.grid,
            self.config,
            &self.limits,
            pose,
            self.current,
            wanted,
        )
        .twist
    }
}

/// What a tick of following did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Executed {
    /// The twist to request.
    pub twist: Twist,
    /// The route's status.
    pub status: NavStatus,
    /// Metres of the route left (0 when not following one).
    pub remaining_m: f32,
}

/// Executes `command` from `pose`. `follower` is the follower of the route in the command
/// (the caller keeps it across ticks); `obstacle_ahead_m` is the depth image's nearest
/// obstacle in the corridor ahead; `off_route_m` the distance off the route that stops it.
pub fn execute(
    command: &NavCommand,
    follower: Option<&mut RouteFollower>,
    follower_config: &FollowerConfig,
    guard: &GuardInputs,
    pose: Pose2,
    obstacle_ahead_m: Option<f32>,
    off_route_m: f32,
) -> Executed {
    let idle = |twist: Twist| Executed {
        twist,
        status: NavStatus::Idle,
        remaining_m: 0.0,
    };
    match command {
        NavCommand::Stop => idle(Twist::default()),
        NavCommand::Hold => idle(guard.guard(pose, Twist::default())),
        NavCommand::Turn { angular_rps } => idle(guard.guard(
            pose,
            Twist {
                linear_mps: 0.0,
                angular_rps: *angular_rps,
            },
        )),
        NavCommand::Face { yaw } => {
            let turn = turn_towards(wrap_angle(yaw - pose.yaw), follower_config.max_turn_rps);
            idle(guard.guard(pose, turn))
        }
        NavCommand::Follow(request) => {
            let Some(follower) = follower else {
                return idle(Twist::default());
            };
            let p = Vec2::new(pose.x, pose.y);
            let off = follower.off_route_m(p) > off_route_m;
            let (status, twist) = match follower.step(pose, obstacle_ahead_m) {
                // An arrival counts even on a tick the route was to be given up on.
                FollowStatus::Arrived => (NavStatus::Arrived, Twist::default()),
                _ if off => (NavStatus::OffRoute, Twist::default()),
                _ if request.give_up => (NavStatus::GaveUp, Twist::default()),
                FollowStatus::Driving(t) => (NavStatus::Driving, t),
                FollowStatus::Blocked => (NavStatus::Blocked, Twist::default()),
            };
            let twist = if status == NavStatus::Driving || request.guard_stops {
                guard.guard(pose, twist)
            } else {
                twist
            };
            Executed {
                twist,
                status,
                remaining_m: follower.remaining_m(p),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{FollowRoute, Leg, Route};
    use garvey_core::testing::two_rooms;

    fn inputs(grid: &NavGrid, cfg: &GuardConfig) -> GuardInputs<'static> {
        // Leaked so the test helpers stay short: a few small grids per test run.
        let grid: &'static NavGrid = Box::leak(Box::new(grid.clone()));
        let cfg: &'static GuardConfig = Box::leak(Box::new(*cfg));
        GuardInputs {
            grid,
            config: cfg,
            limits: RolloutLimits::default(),
            current: Twist::default(),
        }
    }

    fn straight(id: u64, to: Vec2) -> FollowRoute {
        FollowRoute {
            id,
            route: Route {
                start: Pose2::new(1.0, 2.0, 0.0),
                legs: vec![Leg::Drive { to, reverse: false }],
                cost_s: 1.0,
            },
            guard_stops: true,
            give_up: false,
        }
    }

    #[test]
    fn a_route_in_open_space_is_driven_forward_and_arrives() {
        let grid = NavGrid::new(&two_rooms(), 0.4, false);
        let g = inputs(&grid, &GuardConfig::default());
        let cfg = FollowerConfig::default();
        let req = straight(1, Vec2::new(3.0, 2.0));
        let mut f = RouteFollower::new(cfg, req.route.clone());
        let cmd = NavCommand::Follow(req);
        let e = execute(
            &cmd,
            Some(&mut f),
            &cfg,
            &g,
            Pose2::new(1.0, 2.0, 0.0),
            None,
            0.3,
        );
        assert_eq!(e.status, NavStatus::Driving);
        assert!(e.twist.linear_mps > 0.0);
        assert!((e.remaining_m - 2.0).abs() < 0.05);
        let e = execute(
            &cmd,
            Some(&mut f),
            &cfg,
            &g,
            Pose2::new(3.0, 2.0, 0.0),
            None,
            0.3,
        );
        assert_eq!(e.status, NavStatus::Arrived);
        assert_eq!(e.twist, Twist::default());
    }

    #[test]
    fn off_the_route_and_given_up_routes_stop() {
        let grid = NavGrid::new(&two_rooms(), 0.4, false);
        let g = inputs(&grid, &GuardConfig::default());
        let cfg = FollowerConfig::default();
        let req = straight(1, Vec2::new(3.2, 2.0));
        let mut f = RouteFollower::new(cfg, req.route.clone());
        let off = Pose2::new(2.0, 2.8, 0.0);
        let e = execute(
            &NavCommand::Follow(req.clone()),
            Some(&mut f),
            &cfg,
            &g,
            off,
            None,
            0.3,
        );
        assert_eq!(e.status, NavStatus::OffRoute);
        assert_eq!(e.twist, Twist::default());
        let give_up = FollowRoute {
            give_up: true,
            ..req
        };
        let mut f = RouteFollower::new(cfg, give_up.route.clone());
        let on = Pose2::new(1.5, 2.0, 0.0);
        let e = execute(
            &NavCommand::Follow(give_up),
            Some(&mut f),
            &cfg,
            &g,
            on,
            None,
            0.3,
        );
        assert_eq!(e.status, NavStatus::GaveUp);
        assert_eq!(e.twist, Twist::default());
    }

    #[test]
    fn a_blocked_route_stops_and_says_so() {
        let grid = NavGrid::new(&two_rooms(), 0.4, false);
        let g = inputs(&grid, &GuardConfig::default());
        let cfg = FollowerConfig::default();
        let req = straight(1, Vec2::new(3.2, 2.0));
        let mut f = RouteFollower::new(cfg, req.route.clone());
        let pose = Pose2::new(1.0, 2.0, 0.0);
        let e = execute(
            &NavCommand::Follow(req),
            Some(&mut f),
            &cfg,
            &g,
            pose,
            Some(0.05),
            0.3,
        );
        assert_eq!(e.status, NavStatus::Blocked);
        assert_eq!(e.twist.linear_mps, 0.0);
    }

    #[test]
    fn turns_in_place_and_faces_a_heading() {
        let grid = NavGrid::new(&two_rooms(), 0.4, false);
        let g = inputs(&grid, &GuardConfig::default());
        let cfg = FollowerConfig::default();
        let pose = Pose2::new(1.0, 2.0, 0.0);
        let e = execute(
            &NavCommand::Turn { angular_rps: 0.6 },
            None,
            &cfg,
            &g,
            pose,
            None,
            0.3,
        );
        assert_eq!((e.twist.linear_mps, e.twist.angular_rps), (0.0, 0.6));
        assert_eq!(e.status, NavStatus::Idle);
        let e = execute(
            &NavCommand::Face { yaw: -1.5 },
            None,
            &cfg,
            &g,
            pose,
            None,
            0.3,
        );
        assert!(e.twist.angular_rps < 0.0, "{:?}", e.twist);
        let e = execute(&NavCommand::Stop, None, &cfg, &g, pose, None, 0.3);
        assert_eq!(e.twist, Twist::default());
    }
}
