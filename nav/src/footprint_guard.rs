//! The footprint guard: checks a drive command against the chair's real shape before the
//! planner sends it, and swaps in the closest safe command when it is not.
//!
//! The map is inflated by a disc (see [`crate::nav_grid`]), which keeps base_link clear
//! but not the corners of a 1.1 m × 0.7 m chair turning near furniture. So every command
//! is rolled out: from the velocity the governor last commanded, the command is followed
//! for `react_s` under the governor's acceleration limits, then the chair brakes to a stop
//! at those limits. The command is safe when the rectangular footprint keeps `margin_m`
//! from every obstacle at every step of that rollout; since the rollout ends stopped, a
//! safe command never commits the chair to a contact it cannot brake out of.
//!
//! When the wanted command is not safe, sampled alternatives (slower, straighter, turning
//! only, reversing) are rolled out and the safe one nearest to the wanted command wins.
//! When none is safe (the chair is already closer than the margin), the alternative that
//! increases the footprint's clearance the most is taken, so the chair backs out instead
//! of freezing.

use crate::follower::Twist;
use crate::nav_grid::NavGrid;
use garvey_core::frames::Pose2;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Guard settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuardConfig {
    /// The base's footprint, length × width, metres, centred on base_link.
    pub footprint_m: [f32; 2],
    /// Clearance the footprint keeps from obstacles, metres.
    pub margin_m: f32,
    /// How long a command is assumed to be held before braking, seconds.
    pub react_s: f32,
    /// Rollout time step, seconds.
    pub step_s: f32,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            footprint_m: [1.1, 0.7],
            margin_m: 0.06,
            react_s: 0.4,
            step_s: 0.1,
        }
    }
}

/// The governor's limits the rollout obeys (copied from `SafetyLimits`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutLimits {
    /// Linear acceleration, m/s².
    pub linear_accel_mps2: f32,
    /// Angular acceleration, rad/s².
    pub angular_accel_rps2: f32,
    /// Fastest reverse, m/s (positive).
    pub max_reverse_mps: f32,
}

impl Default for RolloutLimits {
    fn default() -> Self {
        Self {
            linear_accel_mps2: 0.5,
            angular_accel_rps2: 1.2,
            max_reverse_mps: 0.2,
        }
    }
}

/// What the guard did with a command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardDecision {
    /// The command to send.
    pub twist: Twist,
    /// The wanted command was replaced.
    pub substituted: bool,
    /// No safe command moves the chair towards what was wanted (it stands, or backs out).
    pub stalled: bool,
}

/// Smallest clearance of the footprint at `pose` (obstacle distance at its perimeter),
/// metres; negative never, zero when touching or outside the map.
pub fn footprint_clearance_m(nav: &NavGrid, pose: Pose2, length_m: f32, width_m: f32) -> f32 {
    let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
    // Perimeter samples every ~5 cm on the interpolated distance field.
    let step = 0.05f32;
    let nx = (length_m / step).ceil() as i32;
    let ny = (width_m / step).ceil() as i32;
    let mut min = f32::MAX;
    let mut sample = |lx: f32, ly: f32| {
        let p = Vec2::new(pose.x + c * lx - s * ly, pose.y + s * lx + c * ly);
        min = min.min(nav.obstacle_distance_smooth(p).max(0.0));
    };
    let (hl, hw) = (length_m * 0.5, width_m * 0.5);
    for i in 0..=nx {
        let lx = -hl + length_m * i as f32 / nx as f32;
        sample(lx, -hw);
        sample(lx, hw);
    }
    for j in 1..ny {
        let ly = -hw + width_m * j as f32 / ny as f32;
        sample(-hl, ly);
        sample(hl, ly);
    }
    min
}

fn approach(from: f32, to: f32, max_step: f32) -> f32 {
    from + (to - from).clamp(-max_step, max_step)
}

/// The smallest footprint clearance along the rollout of `twist` from `pose` moving at
/// `current`: held for `react_s`, then braked to a stop (the start pose included).
pub fn rollout_clearance_m(
    nav: &NavGrid,
    cfg: &GuardConfig,
    limits: &RolloutLimits,
    pose: Pose2,
    current: Twist,
    twist: Twist,
) -> f32 {
    let [len, wid] = cfg.footprint_m;
    rollout_ahead_m(nav, cfg, limits, pose, current, twist)
        .0
        .min(footprint_clearance_m(nav, pose, len, wid))
}

/// The rollout's smallest clearance after the start pose, and its clearance at the end.
fn rollout_ahead_m(
    nav: &NavGrid,
    cfg: &GuardConfig,
    limits: &RolloutLimits,
    pose: Pose2,
    current: Twist,
    twist: Twist,
) -> (f32, f32) {
    let [len, wid] = cfg.footprint_m;
    let dt = cfg.step_s.max(0.02);
    let (mut v, mut w) = (current.linear_mps, current.angular_rps);
    let mut p = pose;
    let mut min = f32::MAX;
    let mut last = f32::MAX;
    let mut t = 0.0f32;
    // Hold, then brake; stop when at rest after the hold (at most a few seconds).
    while t < 6.0 {
        let holding = t < cfg.react_s;
        let (tv, tw) = if holding {
            (twist.linear_mps, twist.angular_rps)
        } else {
            (0.0, 0.0)
        };
        v = approach(v, tv, limits.linear_accel_mps2 * dt);
        w = approach(w, tw, limits.angular_accel_rps2 * dt);
        let mid = p.yaw + w * dt * 0.5;
        p = Pose2::new(
            p.x + v * mid.cos() * dt,
            p.y + v * mid.sin() * dt,
            p.yaw + w * dt,
        );
        t += dt;
        last = footprint_clearance_m(nav, p, len, wid);
        min = min.min(last);
        if !holding && v == 0.0 && w == 0.0 {
            break;
        }
    }
    (min, last)
}

/// Checks `wanted` and returns it or the closest safe alternative (see the module doc).
pub fn guard(
    nav: &NavGrid,
    cfg: &GuardConfig,
    limits: &RolloutLimits,
    pose: Pose2,
    current: Twist,
    wanted: Twist,
) -> GuardDecision {
    let [len, wid] = cfg.footprint_m;
    let here = footprint_clearance_m(nav, pose, len, wid);
    let ahead = |t: Twist| rollout_ahead_m(nav, cfg, limits, pose, current, t);
    // Inside the margin already (the chair was pushed, or the map is coarse): any motion
    // that gets no closer than now is allowed, so the chair can work its way out.
    let need = cfg.margin_m.min(here);
    let wanted_clear = ahead(wanted).0;
    if wanted_clear >= need {
        return GuardDecision {
            twist: wanted,
            substituted: false,
            stalled: false,
        };
    }
    let (v0, w0) = (wanted.linear_mps, wanted.angular_rps);
    // Slower versions of the wanted speed, creeping forward (an arc can get out of a
    // pocket a turn in place cannot), standing, reversing.
    let mut vs = vec![v0 * 0.6, v0 * 0.3, 0.0, -0.1, -limits.max_reverse_mps];
    for creep in [0.1f32, 0.2] {
        if !vs.contains(&creep) {
            vs.push(creep);
        }
    }
    let mut ws = vec![w0, 0.0, 0.25, -0.25, 0.5, -0.5, 0.8, -0.8];
    ws.push(w0 * 0.5);
    let mut best_safe: Option<(f32, Twist)> = None;
    // An escape never gets closer than the chair is now and ends with more clearance.
    let mut best_escape: Option<(f32, Twist)> = None;
    for &v in &vs {
        for &w in &ws {
            let t = Twist {
                linear_mps: v.max(-limits.max_reverse_mps),
                angular_rps: w,
            };
            let (min_ahead, end) = ahead(t);
            if min_ahead >= need {
                // Nearest to the wanted command; reversing and losing the turn direction
                // cost extra, standing still most.
                let mut cost = 2.0 * (v - v0).abs() + 0.5 * (w - w0).abs();
                // Backing up while turning the wanted way (a three-point turn) beats
                // turning back the other way, which only oscillates.
                if v < 0.0 {
                    cost += 0.3;
                }
                if w * w0 < 0.0 {
                    cost += 2.0;
                }
                if v == 0.0 && w == 0.0 {
                    cost += 5.0;
                }
                if best_safe.is_none_or(|(bc, _)| cost < bc) {
                    best_safe = Some((cost, t));
                }
            } else if min_ahead >= here - 1e-3
                && end > here + 0.01
                && best_escape.is_none_or(|(be, _)| end > be)
            {
                best_escape = Some((end, t));
            }
        }
    }
    match best_safe {
        Some((_, t)) => GuardDecision {
            twist: t,
            substituted: true,
            stalled: t == Twist::default() || t.linear_mps < 0.0,
        },
        None => GuardDecision {
            // Already inside the margin: take whatever gains clearance, else stand still.
            twist: best_escape.map_or(Twist::default(), |(_, t)| t),
            substituted: true,
            stalled: true,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::{CellState, OccupancyGrid};

    /// A 6 × 4 m room with 0.1 m walls and a 1 × 1 m box at (3, 0.5)..(4, 1.5).
    fn room() -> NavGrid {
        let mut g = OccupancyGrid::filled(Vec2::new(-0.2, -0.2), 0.05, 128, 88, CellState::Free);
        for y in 0..g.height {
            for x in 0..g.width {
                let p = g.center_of(x, y);
                let wall = p.x < 0.0 || p.y < 0.0 || p.x > 6.0 || p.y > 4.0;
                let table = (3.0..4.0).contains(&p.x) && (0.5..1.5).contains(&p.y);
                if wall || table {
                    g.set(x, y, CellState::Occupied);
                }
            }
        }
        NavGrid::new(&g, 0.4, false)
    }

    fn fwd(v: f32) -> Twist {
        Twist {
            linear_mps: v,
            angular_rps: 0.0,
        }
    }

    #[test]
    fn clearance_of_the_rectangle_not_the_disc() {
        let nav = room();
        // base_link 0.5 m from the box's left face: a disc of 0.4 fits, but facing the
        // box the front (0.55 m ahead) is inside it.
        let facing = Pose2::new(2.5, 1.0, 0.0);
        assert_eq!(footprint_clearance_m(&nav, facing, 1.1, 0.7), 0.0);
        let sideways = Pose2::new(2.5, 1.0, std::f32::consts::FRAC_PI_2);
        assert!(footprint_clearance_m(&nav, sideways, 1.1, 0.7) > 0.1);
    }

    #[test]
    fn driving_at_the_box_brakes_in_time() {
        let nav = room();
        let (cfg, lim) = (GuardConfig::default(), RolloutLimits::default());
        // At 0.7 m/s the chair needs ~0.5 m to stop: 1.2 m from the front to the box is
        // fine, 0.6 m is not and the guard slows or stops.
        let far = Pose2::new(1.25, 1.0, 0.0);
        let d = guard(&nav, &cfg, &lim, far, fwd(0.7), fwd(0.7));
        assert!(!d.substituted, "{d:?}");
        let near = Pose2::new(1.85, 1.0, 0.0);
        let d = guard(&nav, &cfg, &lim, near, fwd(0.7), fwd(0.7));
        assert!(d.substituted);
        assert!(d.twist.linear_mps < 0.7, "{d:?}");
        // And whatever it chose really is safe.
        assert!(rollout_clearance_m(&nav, &cfg, &lim, near, fwd(0.7), d.twist) >= cfg.margin_m);
    }

    #[test]
    fn a_turn_in_place_that_would_swing_a_corner_into_the_wall_is_replaced() {
        let nav = room();
        let (cfg, lim) = (GuardConfig::default(), RolloutLimits::default());
        // Along the bottom wall, 0.45 m from it: driving straight is fine, spinning
        // in place swings the corners (0.65 m from base_link) into the wall.
        let pose = Pose2::new(1.5, 0.45, 0.0);
        let spin = Twist {
            linear_mps: 0.0,
            angular_rps: 0.8,
        };
        let d = guard(&nav, &cfg, &lim, pose, Twist::default(), spin);
        assert!(d.substituted, "{d:?}");
        assert!(
            rollout_clearance_m(&nav, &cfg, &lim, pose, Twist::default(), d.twist) >= cfg.margin_m
        );
        let d = guard(&nav, &cfg, &lim, pose, Twist::default(), fwd(0.5));
        assert!(!d.substituted, "{d:?}");
    }

    #[test]
    fn already_too_close_backs_out_instead_of_freezing() {
        let nav = room();
        let (cfg, lim) = (GuardConfig::default(), RolloutLimits::default());
        // Front 2 cm from the box.
        let pose = Pose2::new(3.0 - 0.57, 1.0, 0.0);
        let here = footprint_clearance_m(&nav, pose, 1.1, 0.7);
        assert!(here < cfg.margin_m);
        let d = guard(&nav, &cfg, &lim, pose, Twist::default(), fwd(0.5));
        assert!(d.substituted);
        assert_ne!(d.twist, Twist::default(), "{d:?}");
        // It moves, and never closer to the box than it is.
        let min = rollout_clearance_m(&nav, &cfg, &lim, pose, Twist::default(), d.twist);
        assert!(min >= here - 0.006, "{min} < {here}");
    }
}
