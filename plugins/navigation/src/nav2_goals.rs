//! Routes driven by an external navigator (Nav2's `NavigateToPose`) instead of garvey's
//! follower, pure: a planner's [`FollowRoute`] becomes a goal at the route's end (the
//! route id is the goal id, so a new route is a new goal), the navigator's progress
//! becomes the [`NavStatus`] the planner reads, and its velocity command becomes the
//! drive request, which the safety governor limits like any other. Stops, holds and
//! turns in place stay garvey's (the caller cancels the goal then).

use garvey_core::ecs::{
    ExternalGoalState, ExternalNavProgress, ExternalVelocity, FollowRoute, NavStatus,
};
use garvey_core::frames::Pose2;
use garvey_nav::follower::Twist;

/// One tick of a route handed to the external navigator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalStep {
    /// The goal to hold the navigator to (`None`: cancel it).
    pub goal: Option<(u64, Pose2)>,
    /// The drive request: the navigator's velocity while its goal is under way, else zero.
    pub twist: Twist,
    /// What the planner is told.
    pub status: NavStatus,
    /// Metres left: the navigator's estimate, else the route's length.
    pub remaining_m: f32,
}

/// `route` this tick, given the navigator's last `progress` and `velocity` at `now_s`; a
/// velocity older than `velocity_timeout_s` counts as zero (the navigator fell silent).
pub fn follow_externally(
    route: &FollowRoute,
    progress: &ExternalNavProgress,
    velocity: &ExternalVelocity,
    now_s: f64,
    velocity_timeout_s: f64,
) -> ExternalStep {
    let ours = progress.id == route.id;
    let state = ours.then_some(progress.state);
    let remaining_m = progress
        .distance_remaining_m
        .filter(|d| ours && d.is_finite())
        .unwrap_or_else(|| route.route.length_m());
    let status = match state {
        _ if route.give_up => NavStatus::GaveUp,
        // Not heard of yet (the bridge sends it this cycle), sent or under way.
        None | Some(ExternalGoalState::Sent | ExternalGoalState::Active) => NavStatus::Driving,
        Some(ExternalGoalState::Succeeded) => NavStatus::Arrived,
        // The navigator found no way (or was stopped): the planner plans again from where
        // the chair is, as when it leaves garvey's route.
        Some(
            ExternalGoalState::Aborted | ExternalGoalState::Rejected | ExternalGoalState::Canceled,
        ) => NavStatus::OffRoute,
    };
    let fresh = now_s - velocity.stamp_s <= velocity_timeout_s
        && velocity.linear_mps.is_finite()
        && velocity.angular_rps.is_finite();
    let driving = status == NavStatus::Driving && state == Some(ExternalGoalState::Active);
    ExternalStep {
        goal: (!route.give_up).then(|| (route.id, route.route.end())),
        twist: if driving && fresh {
            Twist {
                linear_mps: velocity.linear_mps,
                angular_rps: velocity.angular_rps,
            }
        } else {
            Twist::default()
        },
        status,
        remaining_m: if status == NavStatus::Arrived {
            0.0
        } else {
            remaining_m
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{Leg, Route};
    use glam::Vec2;

    fn route(id: u64) -> FollowRoute {
        FollowRoute {
            id,
            route: Route {
                start: Pose2::new(0.0, 0.0, 0.0),
                legs: vec![
                    Leg::Drive {
                        to: Vec2::new(3.0, 0.0),
                        reverse: false,
                    },
                    Leg::Turn { yaw: 1.0 },
                ],
                cost_s: 5.0,
            },
            guard_stops: true,
            give_up: false,
        }
    }

    fn progress(id: u64, state: ExternalGoalState) -> ExternalNavProgress {
        ExternalNavProgress {
            id,
            state,
            distance_remaining_m: Some(1.5),
        }
    }

    const MOVING: ExternalVelocity = ExternalVelocity {
        linear_mps: 0.4,
        angular_rps: 0.1,
        stamp_s: 9.9,
    };

    #[test]
    fn a_route_is_a_goal_at_its_end_driven_with_the_navigators_velocity() {
        let s = follow_externally(
            &route(3),
            &progress(3, ExternalGoalState::Active),
            &MOVING,
            10.0,
            0.5,
        );
        assert_eq!(s.goal, Some((3, Pose2::new(3.0, 0.0, 1.0))));
        assert_eq!(s.status, NavStatus::Driving);
        assert_eq!((s.twist.linear_mps, s.twist.angular_rps), (0.4, 0.1));
        assert_eq!(s.remaining_m, 1.5);
    }

    #[test]
    fn until_the_goal_is_accepted_and_when_the_navigator_falls_silent_the_chair_stands() {
        // Progress of the previous goal: this one is not heard of yet.
        let s = follow_externally(
            &route(4),
            &progress(3, ExternalGoalState::Active),
            &MOVING,
            10.0,
            0.5,
        );
        assert_eq!(s.status, NavStatus::Driving);
        assert_eq!(s.twist, Twist::default());
        assert_eq!(s.remaining_m, 3.0, "the route's own length");
        let s = follow_externally(
            &route(4),
            &progress(4, ExternalGoalState::Sent),
            &MOVING,
            10.0,
            0.5,
        );
        assert_eq!(s.twist, Twist::default());
        // Accepted, but its last velocity is 0.6 s old.
        let s = follow_externally(
            &route(4),
            &progress(4, ExternalGoalState::Active),
            &MOVING,
            10.5,
            0.5,
        );
        assert_eq!(s.twist, Twist::default());
        let nan = ExternalVelocity {
            linear_mps: f32::NAN,
            ..MOVING
        };
        let s = follow_externally(
            &route(4),
            &progress(4, ExternalGoalState::Active),
            &nan,
            10.0,
            0.5,
        );
        assert_eq!(s.twist, Twist::default());
    }

    #[test]
    fn the_navigators_outcome_is_what_the_planner_reads() {
        let at = |state| follow_externally(&route(5), &progress(5, state), &MOVING, 10.0, 0.5);
        let s = at(ExternalGoalState::Succeeded);
        assert_eq!((s.status, s.remaining_m), (NavStatus::Arrived, 0.0));
        assert_eq!(s.twist, Twist::default());
        for state in [
            ExternalGoalState::Aborted,
            ExternalGoalState::Rejected,
            ExternalGoalState::Canceled,
        ] {
            let s = at(state);
            assert_eq!(s.status, NavStatus::OffRoute, "{state:?}");
            assert_eq!(s.twist, Twist::default());
        }
        // Given up by the planner: cancelled.
        let give_up = FollowRoute {
            give_up: true,
            ..route(5)
        };
        let s = follow_externally(
            &give_up,
            &progress(5, ExternalGoalState::Active),
            &MOVING,
            10.0,
            0.5,
        );
        assert_eq!((s.goal, s.status), (None, NavStatus::GaveUp));
        assert_eq!(s.twist, Twist::default());
    }
}
