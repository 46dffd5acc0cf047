//! What planners and the navigation layer exchange, as Nav2's navigator and its
//! controller server do: a planner plans a [`Route`] (with the route planner of
//! `garvey-nav`, its global planner) and asks for it to be driven with a [`NavRequest`]
//! each tick; the navigation plugin alone turns that into the `DriveRequest` the safety
//! governor checks, and says what happened in [`NavFeedback`] the same tick.
//!
//! Order within `Decide`: `PlannerSet` writes the request, `NavSet` executes it,
//! `NavFeedbackSet` is where planners read the outcome.

use crate::frames::Pose2;
use bevy_ecs::prelude::Resource;
use glam::Vec2;

/// One leg of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leg {
    /// Turn in place to this heading.
    Turn {
        /// Map yaw, radians.
        yaw: f32,
    },
    /// Drive straight to this point, facing along the leg (or away from it, reversing).
    Drive {
        /// End point, map metres.
        to: Vec2,
        /// Backwards.
        reverse: bool,
    },
}

/// A drivable route.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Where it starts.
    pub start: Pose2,
    /// What to do, in order.
    pub legs: Vec<Leg>,
    /// Estimated time, seconds.
    pub cost_s: f32,
}

impl Route {
    /// The positions visited: the start and the end of every drive.
    pub fn points(&self) -> Vec<Vec2> {
        let mut out = vec![Vec2::new(self.start.x, self.start.y)];
        out.extend(self.legs.iter().filter_map(|l| match l {
            Leg::Drive { to, .. } => Some(*to),
            Leg::Turn { .. } => None,
        }));
        out
    }

    /// Where it ends: the last position, and the heading after the last leg.
    pub fn end(&self) -> Pose2 {
        let mut pose = self.start;
        let mut from = Vec2::new(pose.x, pose.y);
        for l in &self.legs {
            match *l {
                Leg::Turn { yaw } => pose.yaw = yaw,
                Leg::Drive { to, reverse } => {
                    let d = to - from;
                    if d.length() > 1e-4 {
                        pose.yaw =
                            d.y.atan2(d.x) + if reverse { std::f32::consts::PI } else { 0.0 };
                        pose.yaw = crate::frames::wrap_angle(pose.yaw);
                    }
                    (pose.x, pose.y) = (to.x, to.y);
                    from = to;
                }
            }
        }
        pose
    }

    /// Distance driven, metres.
    pub fn length_m(&self) -> f32 {
        self.points().windows(2).map(|w| w[0].distance(w[1])).sum()
    }

    /// Metres driven in reverse.
    pub fn reverse_m(&self) -> f32 {
        let mut from = Vec2::new(self.start.x, self.start.y);
        let mut total = 0.0;
        for l in &self.legs {
            if let Leg::Drive { to, reverse } = *l {
                if reverse {
                    total += from.distance(to);
                }
                from = to;
            }
        }
        total
    }
}

/// What the planner asks the navigation layer to do this tick. Written every tick in
/// `PlannerSet`; a request stamped with another tick than the current one is not driven
/// (the navigation layer stops instead), so a planner that falls silent stops the chair.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct NavRequest {
    /// Mission seconds of the tick it was written in.
    pub stamp_s: f64,
    /// What to do.
    pub command: NavCommand,
}

impl Default for NavRequest {
    fn default() -> Self {
        Self {
            stamp_s: f64::NEG_INFINITY,
            command: NavCommand::Stop,
        }
    }
}

/// One tick's navigation command.
#[derive(Debug, Clone, PartialEq)]
pub enum NavCommand {
    /// Stand still: a zero request, not rolled out (the mission is over, or the chair
    /// waits on purpose while the camera looks).
    Stop,
    /// Stand still, but through the footprint guard, which may edge the chair away from an
    /// obstacle it is still closing on.
    Hold,
    /// Turn in place at this rate, rad/s (a look around without a pan-tilt unit).
    Turn {
        /// Positive is counter-clockwise.
        angular_rps: f32,
    },
    /// Turn in place to face this map heading, radians.
    Face {
        /// Map yaw.
        yaw: f32,
    },
    /// Drive a route.
    Follow(FollowRoute),
}

/// A route to drive, and how its stops are made.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowRoute {
    /// Names the route: a new id starts it from its first leg, the same id goes on.
    pub id: u64,
    /// The route, starting where the chair was when it was planned.
    pub route: Route,
    /// Whether the stop the follower asks for (blocked, off the route, arrived) still goes
    /// through the footprint guard, as driving does. Travel: yes. The final approach to a
    /// found target: no, the chair stops where it is.
    pub guard_stops: bool,
    /// Drive on only if this tick arrives; otherwise stop and report
    /// [`NavStatus::GaveUp`] (the planner gives up on a route it stalled on for long, but
    /// takes an arrival that comes the same tick).
    pub give_up: bool,
}

/// What the navigation layer did with this tick's request.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Default)]
pub struct NavFeedback {
    /// Mission seconds of the tick.
    pub stamp_s: f64,
    /// The route followed, if the request was [`NavCommand::Follow`].
    pub route_id: Option<u64>,
    /// How it went.
    pub status: NavStatus,
    /// Metres of the route left from where the chair is (0 when not following).
    pub remaining_m: f32,
}

/// How following a route went this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NavStatus {
    /// Not following a route (stopped, holding, turning in place).
    #[default]
    Idle,
    /// Driving along it.
    Driving,
    /// At its end (and heading): stopped.
    Arrived,
    /// An obstacle in the depth image is nearer than the stop distance: stopped.
    Blocked,
    /// Farther from the route than the navigation layer's `off_route_m`: stopped, a new
    /// route is wanted.
    OffRoute,
    /// Stopped because the request said [`FollowRoute::give_up`].
    GaveUp,
}

/// What the navigation layer keeps to, published when it is built, so that planners plan
/// routes it can drive and costs it will meet.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct NavProfile {
    /// Radius the map is inflated by for the chair as a disc, metres.
    pub clearance_m: f32,
    /// The chair's rectangle, length x width, metres, centred on base_link.
    pub footprint_m: [f32; 2],
    /// Clearance the footprint guard keeps around that rectangle, metres.
    pub guard_margin_m: f32,
    /// Whether obstacles seen in depth that the map lacks are kept in a live layer
    /// ([`LiveObstacles`]; planners fold them into their grid too).
    pub depth_obstacles: bool,
    /// The speed the route follower cruises at, m/s (the governor caps it too): the
    /// chair's top speed on a straight leg, the bound that time-based metrics use.
    pub cruise_mps: f32,
}

/// The live obstacle layer as the navigation layer last left it: obstacles seen in depth
/// that the floor map lacks (a moved chair, a person), each a cell centre in map metres.
/// The navigation plugin writes it and drives around them; a planner folds them into
/// its own grid when `generation` changes (a new set replaces the old one: cells decay
/// and are cleared, not only added).
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct LiveObstacles {
    /// Bumped whenever the set changes.
    pub generation: u64,
    /// The obstacle cells' centres, map metres.
    pub points: Vec<Vec2>,
    /// The cell edge they were marked on, metres.
    pub resolution_m: f32,
}

impl Default for NavProfile {
    fn default() -> Self {
        Self {
            clearance_m: 0.4,
            footprint_m: [1.1, 0.7],
            guard_margin_m: 0.06,
            depth_obstacles: false,
            // The follower's default (garvey-nav `FollowerConfig::cruise_mps`).
            cruise_mps: 0.7,
        }
    }
}

/// A goal handed to an external navigator (Nav2's `NavigateToPose`, through the ROS 2
/// bridge) instead of driven by garvey's route follower: written by the navigation plugin
/// with `navigator = "nav2"` every tick in `NavSet`, read by the bridge, which sends a
/// new goal when `id` changes and cancels the one under way when `goal` is `None`.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct ExternalNavGoal {
    /// The goal to navigate to now (its id: the planner's route id), if any.
    pub goal: Option<(u64, crate::frames::Pose2)>,
}

/// Where an external navigator's goal stands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ExternalGoalState {
    /// Sent, not yet accepted.
    #[default]
    Sent,
    /// Accepted and under way.
    Active,
    /// Reached.
    Succeeded,
    /// Given up by the navigator (no path, recoveries exhausted).
    Aborted,
    /// Refused by the navigator.
    Rejected,
    /// Cancelled: by garvey (a new goal, a stop, the e-stop) or by the navigator.
    Canceled,
}

/// What the external navigator last said of a goal: written by the bridge in `Sense`.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct ExternalNavProgress {
    /// The goal it is about ([`ExternalNavGoal::goal`]'s id).
    pub id: u64,
    /// Its state.
    pub state: ExternalGoalState,
    /// Metres left, from the navigator's feedback.
    pub distance_remaining_m: Option<f32>,
}

/// The external navigator's velocity command (Nav2's controller output, `cmd_vel_nav`):
/// written by the bridge in `Sense`. The navigation plugin passes it on as its
/// `DriveRequest`, so the safety governor limits it like any other.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct ExternalVelocity {
    /// Forward speed, m/s.
    pub linear_mps: f32,
    /// Turn rate, rad/s.
    pub angular_rps: f32,
    /// Mission seconds it arrived (older than the navigation plugin's timeout: zero).
    pub stamp_s: f64,
}
