//! A differential-drive route follower (turns in place, pure pursuit on each straight leg,
//! forward or reversing), and the obstacle clearance ahead measured from the depth image.
//!
//! The follower only *asks*: its output becomes a `DriveRequest`, and the safety governor
//! in `Act` clamps speeds and accelerations and runs the watchdog. The follower still
//! plans speeds the governor will not have to cut hard (it slows before the goal and in
//! tight turns), so the executed path stays close to the planned one.

use crate::route::{Leg, Route};
use garvey_core::ecs::RgbdFrame;
use garvey_core::frames::Pose2;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Follower settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FollowerConfig {
    /// Look-ahead distance along the path, metres.
    pub lookahead_m: f32,
    /// Cruise speed, m/s (the governor caps it too).
    pub cruise_mps: f32,
    /// Fastest turn rate asked for, rad/s.
    pub max_turn_rps: f32,
    /// Turn in place when the heading error exceeds this, radians.
    pub turn_in_place_rad: f32,
    /// The goal is reached within this distance, metres.
    pub goal_tolerance_m: f32,
    /// Final heading is reached within this, radians.
    pub heading_tolerance_rad: f32,
    /// Deceleration planned towards the goal, m/s² (below the governor's limit).
    pub decel_mps2: f32,
    /// Stop when an obstacle ahead is nearer than this to the front of the base, metres.
    pub stop_distance_m: f32,
    /// Slow down linearly from this distance to the stop distance, metres.
    pub slow_distance_m: f32,
    /// How far the base extends ahead of base_link, metres.
    pub front_extent_m: f32,
    /// Half the width of the corridor checked for obstacles, metres.
    pub corridor_half_width_m: f32,
}

impl Default for FollowerConfig {
    fn default() -> Self {
        Self {
            lookahead_m: 0.6,
            cruise_mps: 0.7,
            max_turn_rps: 0.8,
            turn_in_place_rad: 0.9,
            goal_tolerance_m: 0.15,
            heading_tolerance_rad: 0.12,
            decel_mps2: 0.4,
            stop_distance_m: 0.08,
            slow_distance_m: 0.5,
            front_extent_m: 0.55,
            corridor_half_width_m: 0.35,
        }
    }
}

/// One control output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Forward speed, m/s.
    pub linear_mps: f32,
    /// Turn rate, rad/s.
    pub angular_rps: f32,
}

/// What the follower did this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FollowStatus {
    /// Still driving.
    Driving(Twist),
    /// At the goal position (and heading, if one was asked for): stopped.
    Arrived,
    /// An obstacle blocks the way closer than the stop distance: stopped.
    Blocked,
}

pub use garvey_core::frames::wrap_angle;

/// Drives a [`Route`] leg by leg: turns in place to each heading, then follows each
/// straight leg by pure pursuit on the leg's line (forward, or in reverse with the same
/// law applied to the chair turned round), slowing to a stop where a turn or a change of
/// direction follows.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteFollower {
    /// Settings.
    pub config: FollowerConfig,
    route: Route,
    leg: usize,
    /// Where the current leg starts (the previous drive's end).
    leg_start: Vec2,
}

/// A drive leg ends when the chair is this close to its end, or past it, metres.
const LEG_END_TOLERANCE_M: f32 = 0.05;
/// A turn leg ends within this heading error, radians.
const TURN_TOLERANCE_RAD: f32 = 0.05;

impl RouteFollower {
    /// A follower for `route`, which starts where the chair is.
    pub fn new(config: FollowerConfig, route: Route) -> Self {
        let leg_start = Vec2::new(route.start.x, route.start.y);
        Self {
            config,
            route,
            leg: 0,
            leg_start,
        }
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The positions the route visits, start first.
    pub fn path(&self) -> Vec<Vec2> {
        self.route.points()
    }

    /// Whether every leg is done.
    pub fn finished(&self) -> bool {
        self.leg >= self.route.legs.len()
    }

    /// Metres still to drive from `p`.
    pub fn remaining_m(&self, p: Vec2) -> f32 {
        let mut from = p;
        let mut total = 0.0;
        for l in &self.route.legs[self.leg.min(self.route.legs.len())..] {
            if let Leg::Drive { to, .. } = *l {
                total += from.distance(to);
                from = to;
            }
        }
        total
    }

    /// How far `p` is off the current drive leg's line, metres (0 while turning).
    pub fn off_route_m(&self, p: Vec2) -> f32 {
        match self.route.legs.get(self.leg) {
            Some(Leg::Drive { to, .. }) => {
                let (a, b) = (self.leg_start, *to);
                let ab = b - a;
                let t = if ab.length_squared() > 1e-9 {
                    ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                p.distance(a + ab * t)
            }
            _ => 0.0,
        }
    }

    /// One control step. `obstacle_ahead_m` (from the depth image) can stop forward legs.
    pub fn step(&mut self, pose: Pose2, obstacle_ahead_m: Option<f32>) -> FollowStatus {
        let c = self.config;
        let p = Vec2::new(pose.x, pose.y);
        loop {
            let Some(&leg) = self.route.legs.get(self.leg) else {
                return FollowStatus::Arrived;
            };
            match leg {
                Leg::Turn { yaw } => {
                    let err = wrap_angle(yaw - pose.yaw);
                    if err.abs() <= TURN_TOLERANCE_RAD {
                        self.leg += 1;
                        continue;
                    }
                    return FollowStatus::Driving(turn_towards(err, c.max_turn_rps));
                }
                Leg::Drive { to, reverse } => {
                    let (a, b) = (self.leg_start, to);
                    let ab = b - a;
                    let len = ab.length();
                    let t = if len > 1e-6 {
                        (p - a).dot(ab) / (len * len)
                    } else {
                        1.0
                    };
                    if t >= 1.0 || p.distance(b) <= LEG_END_TOLERANCE_M {
                        self.leg += 1;
                        self.leg_start = b;
                        continue;
                    }
                    // Pure pursuit on the leg's line, for the chair facing the way it
                    // moves (turned round when reversing: the same turn rate).
                    let facing = if reverse {
                        wrap_angle(pose.yaw + std::f32::consts::PI)
                    } else {
                        pose.yaw
                    };
                    let ahead = (t.max(0.0) + c.lookahead_m / len.max(1e-3)).min(1.0);
                    let target = a + ab * ahead;
                    let d = target - p;
                    let err = wrap_angle(d.y.atan2(d.x) - facing);
                    if err.abs() > c.turn_in_place_rad {
                        return FollowStatus::Driving(turn_towards(err, c.max_turn_rps));
                    }
                    let l = d.length().max(0.05);
                    let curvature = 2.0 * err.sin() / l;
                    let remaining = p.distance(b);
                    // Stop at the leg's end unless the next leg drives on the same way.
                    let carries_on = matches!(
                        self.route.legs.get(self.leg + 1),
                        Some(Leg::Drive { reverse: r, .. }) if *r == reverse
                    );
                    let top = if reverse { 0.15 } else { c.cruise_mps };
                    let mut v = if carries_on {
                        top
                    } else {
                        top.min((2.0 * c.decel_mps2 * remaining).sqrt().max(0.05))
                    };
                    if curvature.abs() > 1e-3 {
                        v = v.min(c.max_turn_rps / curvature.abs());
                    }
                    v *= (1.0 - err.abs() / c.turn_in_place_rad).clamp(0.2, 1.0);
                    if !reverse && let Some(free) = obstacle_ahead_m {
                        if free <= c.stop_distance_m {
                            return FollowStatus::Blocked;
                        }
                        let scale = ((free - c.stop_distance_m)
                            / (c.slow_distance_m - c.stop_distance_m))
                            .clamp(0.0, 1.0);
                        v *= scale.max(0.15);
                    }
                    let w = (v * curvature).clamp(-c.max_turn_rps, c.max_turn_rps);
                    return FollowStatus::Driving(Twist {
                        linear_mps: if reverse { -v } else { v },
                        angular_rps: w,
                    });
                }
            }
        }
    }
}

/// A turn in place towards a heading error.
pub fn turn_towards(err_rad: f32, max_turn_rps: f32) -> Twist {
    // The rate from which the turn still stops in time at half the governor's angular
    // deceleration (1.2 rad/s²), with a floor so the last few degrees do not take
    // forever: a proportional law overshoots against the ramp and swings back and forth.
    let w = (2.0 * 0.6 * err_rad.abs())
        .sqrt()
        .min(max_turn_rps)
        .max(0.12);
    let w = w * err_rad.signum();
    Twist {
        linear_mps: 0.0,
        angular_rps: w,
    }
}

/// Free distance ahead of the base's front, from the depth image: the nearest point that
/// is above the floor, below the camera mount, inside a corridor as wide as the base and
/// ahead of it. `None` when nothing is in the corridor (or no frame).
pub fn obstacle_ahead_m(frame: &RgbdFrame, config: &FollowerConfig, stride: usize) -> Option<f32> {
    let k = frame.intrinsics;
    let map_from_optical = frame.frames.map_from_optical();
    let base_from_map = frame.frames.map_from_base.inverse();
    let base_from_optical = base_from_map * map_from_optical;
    let (w, h) = (k.width as usize, k.height as usize);
    let mut nearest: Option<f32> = None;
    let stride = stride.max(1);
    for v in (0..h).step_by(stride) {
        for u in (0..w).step_by(stride) {
            let d = frame.depth_m[v * w + u];
            if !d.is_finite() || d <= 0.0 {
                continue;
            }
            let p_opt = Vec3::new(
                (u as f32 - k.cx) * d / k.fx,
                (v as f32 - k.cy) * d / k.fy,
                d,
            );
            let p = base_from_optical.transform_point(p_opt);
            // Ignore the floor (and small bumps the casters roll over) and anything
            // higher than the wheelchair with its occupant.
            if p.z < 0.08 || p.z > 1.5 {
                continue;
            }
            if p.x <= 0.0 || p.y.abs() > config.corridor_half_width_m {
                continue;
            }
            let free = p.x - config.front_extent_m;
            nearest = Some(nearest.map_or(free, |n: f32| n.min(free)));
        }
    }
    nearest.map(|n| n.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount};

    /// A route through `points` (the first is the start, facing +x), then a turn to
    /// `final_yaw` if given.
    fn route(points: &[Vec2], final_yaw: Option<f32>) -> RouteFollower {
        let mut legs: Vec<Leg> = points[1..]
            .iter()
            .map(|&to| Leg::Drive { to, reverse: false })
            .collect();
        legs.extend(final_yaw.map(|yaw| Leg::Turn { yaw }));
        let start = Pose2::new(points[0].x, points[0].y, 0.0);
        RouteFollower::new(
            FollowerConfig::default(),
            Route {
                start,
                legs,
                cost_s: 0.0,
            },
        )
    }

    /// Integrates a unicycle with the follower for `steps` ticks of `dt`.
    fn drive(f: &mut RouteFollower, mut pose: Pose2, steps: usize, dt: f32) -> (Pose2, bool) {
        for _ in 0..steps {
            match f.step(pose, None) {
                FollowStatus::Arrived => return (pose, true),
                FollowStatus::Blocked => return (pose, false),
                FollowStatus::Driving(t) => {
                    pose.yaw = wrap_angle(pose.yaw + t.angular_rps * dt);
                    pose.x += t.linear_mps * pose.yaw.cos() * dt;
                    pose.y += t.linear_mps * pose.yaw.sin() * dt;
                }
            }
        }
        (pose, false)
    }

    #[test]
    fn follows_an_l_shaped_path_and_ends_facing_the_goal_heading() {
        let path = [Vec2::ZERO, Vec2::new(3.0, 0.0), Vec2::new(3.0, 3.0)];
        let mut f = route(&path, Some(std::f32::consts::PI));
        let (pose, arrived) = drive(&mut f, Pose2::new(0.0, 0.0, 0.0), 400, 0.1);
        assert!(arrived);
        assert!(
            Vec2::new(pose.x, pose.y).distance(Vec2::new(3.0, 3.0)) < 0.2,
            "{pose:?}"
        );
        assert!(wrap_angle(pose.yaw - std::f32::consts::PI).abs() < 0.15);
    }

    #[test]
    fn drives_a_route_with_a_reverse_leg_and_a_final_turn() {
        let route = Route {
            start: Pose2::new(0.0, 0.0, 0.0),
            legs: vec![
                Leg::Drive {
                    to: Vec2::new(2.0, 0.0),
                    reverse: false,
                },
                Leg::Drive {
                    to: Vec2::new(1.0, 0.0),
                    reverse: true,
                },
                Leg::Turn {
                    yaw: std::f32::consts::FRAC_PI_2,
                },
                Leg::Drive {
                    to: Vec2::new(1.0, 1.5),
                    reverse: false,
                },
            ],
            cost_s: 0.0,
        };
        let mut f = RouteFollower::new(FollowerConfig::default(), route);
        let mut pose = Pose2::new(0.0, 0.0, 0.0);
        let dt = 0.1;
        let mut reversed = false;
        let mut worst_off = 0.0f32;
        let mut arrived = false;
        for _ in 0..600 {
            worst_off = worst_off.max(f.off_route_m(Vec2::new(pose.x, pose.y)));
            match f.step(pose, None) {
                FollowStatus::Arrived => {
                    arrived = true;
                    break;
                }
                FollowStatus::Blocked => panic!("blocked with no obstacle"),
                FollowStatus::Driving(t) => {
                    reversed |= t.linear_mps < 0.0;
                    pose.yaw = wrap_angle(pose.yaw + t.angular_rps * dt);
                    pose.x += t.linear_mps * pose.yaw.cos() * dt;
                    pose.y += t.linear_mps * pose.yaw.sin() * dt;
                }
            }
        }
        assert!(arrived && f.finished());
        assert!(reversed, "the second leg is driven backwards");
        assert!(
            Vec2::new(pose.x, pose.y).distance(Vec2::new(1.0, 1.5)) < 0.1,
            "{pose:?}"
        );
        assert!(
            (pose.yaw - std::f32::consts::FRAC_PI_2).abs() < 0.15,
            "{pose:?}"
        );
        assert!(worst_off < 0.1, "{worst_off}");
    }

    #[test]
    fn turns_in_place_when_the_path_is_behind() {
        let mut f = route(&[Vec2::ZERO, Vec2::new(-2.0, 0.0)], None);
        let FollowStatus::Driving(t) = f.step(Pose2::new(0.0, 0.0, 0.0), None) else {
            panic!()
        };
        assert_eq!(t.linear_mps, 0.0);
        assert!(t.angular_rps.abs() > 0.5);
    }

    #[test]
    fn obstacle_slows_then_blocks() {
        let mut f = route(&[Vec2::ZERO, Vec2::new(5.0, 0.0)], None);
        let pose = Pose2::new(1.0, 0.0, 0.0);
        let FollowStatus::Driving(free) = f.step(pose, None) else {
            panic!()
        };
        let FollowStatus::Driving(slow) = f.step(pose, Some(0.3)) else {
            panic!()
        };
        assert!(slow.linear_mps < free.linear_mps);
        assert_eq!(f.step(pose, Some(0.05)), FollowStatus::Blocked);
    }

    #[test]
    fn depth_obstacle_ahead_ignores_the_floor() {
        let k = CameraIntrinsics::zed2_like(64, 48);
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let frames = CameraFrames::new(pose, &CameraMount::default(), 0.0, -0.3);
        let map_from_optical = frames.map_from_optical();
        let optical_from_map = map_from_optical.inverse();
        // Render a depth image of the floor plus a wall at x = 2 m.
        let mut depth = vec![f32::NAN; 64 * 48];
        let cam = map_from_optical.translation;
        for v in 0..48 {
            for u in 0..64 {
                let dir_opt = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
                let dir = map_from_optical.transform_vector(dir_opt);
                let mut t_best = f32::INFINITY;
                if dir.z < 0.0 {
                    t_best = t_best.min(-cam.z / dir.z);
                }
                if dir.x > 0.0 {
                    t_best = t_best.min((2.0 - cam.x) / dir.x);
                }
                if t_best.is_finite() {
                    let hit = cam + dir * t_best;
                    depth[v * 64 + u] = optical_from_map.transform_point(hit).z;
                }
            }
        }
        let frame = RgbdFrame {
            stamp_s: 0.0,
            intrinsics: k,
            frames,
            rgb: vec![],
            depth_m: depth.clone(),
        };
        let c = FollowerConfig::default();
        let free = obstacle_ahead_m(&frame, &c, 1).unwrap();
        assert!((free - (2.0 - c.front_extent_m)).abs() < 0.1, "{free}");
        // Only floor: nothing ahead.
        let floor_only: Vec<f32> = depth
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let (u, v) = (i % 64, i / 64);
                let dir = map_from_optical.transform_vector(Vec3::new(
                    (u as f32 - k.cx) / k.fx,
                    (v as f32 - k.cy) / k.fy,
                    1.0,
                ));
                if dir.z < 0.0 && (cam + dir * (-cam.z / dir.z)).x < 2.0 {
                    *d
                } else {
                    f32::NAN
                }
            })
            .collect();
        let frame = RgbdFrame {
            depth_m: floor_only,
            ..frame
        };
        assert_eq!(obstacle_ahead_m(&frame, &c, 1), None);
    }
}
