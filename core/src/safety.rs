//! The one place where drive commands are made safe for the person in the wheelchair.
//!
//! Planners and path followers write a [`DriveRequest`]. In the `Act` stage, before any
//! actuator runs, the governor turns it into a [`SafeDriveCommand`]: speeds clamped,
//! accelerations limited, and a stop when the request, the camera or odometry goes stale
//! (watchdog) or an emergency stop is latched. Actuators (the simulator, the ROS bridge)
//! read only `SafeDriveCommand`, whose fields are private to this module, so no planner
//! can hand them anything that did not pass through [`govern`].

use crate::app::SafetyGovernorSet;
use crate::ecs::MissionClock;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Velocity, acceleration and watchdog limits of the base.
#[derive(Debug, Clone, Copy, PartialEq, Resource, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyLimits {
    /// Fastest forward speed, m/s.
    pub max_linear_mps: f32,
    /// Fastest reverse speed, m/s (positive number).
    pub max_reverse_mps: f32,
    /// Fastest turn rate, rad/s.
    pub max_angular_rps: f32,
    /// Largest change of forward speed, m/s².
    pub max_linear_accel_mps2: f32,
    /// Largest change of turn rate, rad/s².
    pub max_angular_accel_rps2: f32,
    /// Deceleration used for a watchdog or emergency stop, m/s² (harder than normal, but
    /// not a wall: a person is seated).
    pub stop_decel_mps2: f32,
    /// A request, camera frame or odometry older than this stops the base, seconds.
    pub watchdog_s: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        // A powered wheelchair indoors: walking pace, gentle accelerations.
        Self {
            max_linear_mps: 0.8,
            max_reverse_mps: 0.2,
            max_angular_rps: 0.8,
            max_linear_accel_mps2: 0.5,
            max_angular_accel_rps2: 1.2,
            stop_decel_mps2: 1.5,
            watchdog_s: 0.5,
        }
    }
}

impl SafetyLimits {
    /// Checks that every limit is positive and finite; `origin` names the source.
    pub fn validate(&self, origin: &str) -> Result<(), crate::CoreError> {
        let fields = [
            ("max_linear_mps", self.max_linear_mps as f64),
            ("max_reverse_mps", self.max_reverse_mps as f64),
            ("max_angular_rps", self.max_angular_rps as f64),
            ("max_linear_accel_mps2", self.max_linear_accel_mps2 as f64),
            ("max_angular_accel_rps2", self.max_angular_accel_rps2 as f64),
            ("stop_decel_mps2", self.stop_decel_mps2 as f64),
            ("watchdog_s", self.watchdog_s),
        ];
        for (name, v) in fields {
            let allowed = (v.is_finite() && v > 0.0) || (name == "max_reverse_mps" && v == 0.0);
            if !allowed {
                return Err(crate::CoreError::Invalid {
                    origin: format!("{origin}: safety.{name}"),
                    message: format!("must be a positive number, got {v}"),
                });
            }
        }
        Ok(())
    }
}

/// What a planner or path follower wants the base to do.
#[derive(Debug, Clone, Copy, PartialEq, Resource, Default, Serialize, Deserialize)]
pub struct DriveRequest {
    /// Forward speed, m/s.
    pub linear_mps: f32,
    /// Turn rate, rad/s.
    pub angular_rps: f32,
    /// Mission time the request was made; older than the watchdog means stop.
    pub stamp_s: f64,
}

/// When the sensors last delivered, written by the `Sense` provider.
#[derive(Debug, Clone, Copy, PartialEq, Resource, Default)]
pub struct SensorHeartbeat {
    /// Mission time of the last camera frame.
    pub camera_s: Option<f64>,
    /// Mission time of the last odometry (or pose) update.
    pub odometry_s: Option<f64>,
}

/// A latched emergency stop (a button, `/garvey/estop`); clear it to drive again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Resource, Default)]
pub struct EmergencyStop(pub bool);

/// Why the governor is stopping the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No drive request yet, or the last one is older than the watchdog.
    StaleRequest,
    /// No camera frame within the watchdog.
    CameraSilent,
    /// No odometry within the watchdog.
    OdometrySilent,
    /// The emergency stop is latched.
    EmergencyStop,
    /// A request had non-finite numbers.
    InvalidRequest,
}

/// The only velocity command actuators may execute. Built by the governor alone.
#[derive(Debug, Clone, Copy, PartialEq, Resource, Serialize)]
pub struct SafeDriveCommand {
    linear_mps: f32,
    angular_rps: f32,
    stop: Option<StopReason>,
}

impl SafeDriveCommand {
    /// Forward speed to execute, m/s.
    pub fn linear_mps(&self) -> f32 {
        self.linear_mps
    }
    /// Turn rate to execute, rad/s.
    pub fn angular_rps(&self) -> f32 {
        self.angular_rps
    }
    /// Set while the governor is stopping the base, with the reason.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }
    /// A standing start.
    pub(crate) fn zero() -> Self {
        Self {
            linear_mps: 0.0,
            angular_rps: 0.0,
            stop: Some(StopReason::StaleRequest),
        }
    }
}

/// Everything the governor looks at in one tick.
#[derive(Debug, Clone, Copy)]
pub struct GovernorInput {
    /// Mission time now.
    pub now_s: f64,
    /// Tick length, seconds.
    pub dt_s: f32,
    /// The command executed last tick.
    pub previous: (f32, f32),
    /// The planner's request, if any.
    pub request: Option<DriveRequest>,
    /// Sensor freshness.
    pub heartbeat: SensorHeartbeat,
    /// Whether the e-stop is latched.
    pub estop: bool,
    /// Whether odometry is required (the simulator's pose is always fresh).
    pub require_odometry: bool,
}

/// The pure rule: clamp, rate-limit, and stop on watchdog or e-stop.
pub fn govern(limits: &SafetyLimits, input: &GovernorInput) -> SafeDriveCommand {
    let stale = |t: Option<f64>| t.is_none_or(|t| input.now_s - t > limits.watchdog_s);
    let stop = if input.estop {
        Some(StopReason::EmergencyStop)
    } else if stale(input.heartbeat.camera_s) {
        Some(StopReason::CameraSilent)
    } else if input.require_odometry && stale(input.heartbeat.odometry_s) {
        Some(StopReason::OdometrySilent)
    } else {
        match input.request {
            None => Some(StopReason::StaleRequest),
            Some(r) if !(r.linear_mps.is_finite() && r.angular_rps.is_finite()) => {
                Some(StopReason::InvalidRequest)
            }
            Some(r) if input.now_s - r.stamp_s > limits.watchdog_s => {
                Some(StopReason::StaleRequest)
            }
            Some(_) => None,
        }
    };
    let (prev_lin, prev_ang) = input.previous;
    let dt = input.dt_s.max(0.0);
    let step =
        |from: f32, to: f32, max_rate: f32| from + (to - from).clamp(-max_rate * dt, max_rate * dt);
    let (lin, ang) = match (stop, input.request) {
        (None, Some(r)) => {
            let want_lin = r
                .linear_mps
                .clamp(-limits.max_reverse_mps, limits.max_linear_mps);
            let want_ang = r
                .angular_rps
                .clamp(-limits.max_angular_rps, limits.max_angular_rps);
            (
                step(prev_lin, want_lin, limits.max_linear_accel_mps2),
                step(prev_ang, want_ang, limits.max_angular_accel_rps2),
            )
        }
        // Stopping: brake at the stop deceleration; the turn rate brakes in proportion.
        _ => {
            let ang_decel = limits.stop_decel_mps2 * limits.max_angular_accel_rps2
                / limits.max_linear_accel_mps2;
            (
                step(prev_lin, 0.0, limits.stop_decel_mps2),
                step(prev_ang, 0.0, ang_decel),
            )
        }
    };
    // Never exceed the speed limits, even when the previous command was out of range.
    let lin = lin.clamp(-limits.max_reverse_mps, limits.max_linear_mps);
    let ang = ang.clamp(-limits.max_angular_rps, limits.max_angular_rps);
    SafeDriveCommand {
        linear_mps: lin,
        angular_rps: ang,
        stop,
    }
}

/// Whether the governor also watches odometry (the ROS bridge sets this; the simulator's
/// ground-truth pose cannot go silent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Resource, Default)]
pub struct RequireOdometry(pub bool);

/// The governor as a system; [`crate::App::new`] adds it to `Act` before every actuator.
pub fn safety_governor_system(
    limits: Res<SafetyLimits>,
    clock: Res<MissionClock>,
    request: Option<Res<DriveRequest>>,
    heartbeat: Res<SensorHeartbeat>,
    estop: Res<EmergencyStop>,
    require_odometry: Res<RequireOdometry>,
    mut command: ResMut<SafeDriveCommand>,
) {
    let input = GovernorInput {
        now_s: clock.time_s,
        dt_s: clock.dt_s as f32,
        previous: (command.linear_mps, command.angular_rps),
        request: request.map(|r| *r),
        heartbeat: *heartbeat,
        estop: estop.0,
        require_odometry: require_odometry.0,
    };
    let next = govern(&limits, &input);
    if next.stop != command.stop
        && let Some(reason) = next.stop
    {
        tracing::info!(?reason, "safety governor stopping the base");
    }
    *command = next;
}

/// Registers the governor's resources and system on a schedule.
pub(crate) fn install(world: &mut World, schedule: &mut Schedule) {
    world.init_resource::<SafetyLimits>();
    world.init_resource::<SensorHeartbeat>();
    world.init_resource::<EmergencyStop>();
    world.init_resource::<RequireOdometry>();
    world.insert_resource(SafeDriveCommand::zero());
    schedule.add_systems(safety_governor_system.in_set(SafetyGovernorSet));
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fresh(now: f64) -> SensorHeartbeat {
        SensorHeartbeat {
            camera_s: Some(now),
            odometry_s: Some(now),
        }
    }

    fn input(now: f64, prev: (f32, f32), req: Option<DriveRequest>) -> GovernorInput {
        GovernorInput {
            now_s: now,
            dt_s: 0.1,
            previous: prev,
            request: req,
            heartbeat: fresh(now),
            estop: false,
            require_odometry: true,
        }
    }

    #[test]
    fn accelerates_within_limits() {
        let l = SafetyLimits::default();
        let r = DriveRequest {
            linear_mps: 5.0,
            angular_rps: -5.0,
            stamp_s: 1.0,
        };
        let c = govern(&l, &input(1.0, (0.0, 0.0), Some(r)));
        assert!((c.linear_mps() - 0.05).abs() < 1e-6);
        assert!((c.angular_rps() + 0.12).abs() < 1e-6);
        assert_eq!(c.stop_reason(), None);
    }

    #[test]
    fn watchdog_stops_on_silent_camera_and_stale_request() {
        let l = SafetyLimits::default();
        let r = DriveRequest {
            linear_mps: 0.5,
            angular_rps: 0.0,
            stamp_s: 10.0,
        };
        let mut i = input(10.0, (0.5, 0.0), Some(r));
        i.heartbeat.camera_s = Some(9.0);
        let c = govern(&l, &i);
        assert_eq!(c.stop_reason(), Some(StopReason::CameraSilent));
        assert!(c.linear_mps() < 0.5);
        let c = govern(&l, &input(11.0, (0.5, 0.0), Some(r)));
        assert_eq!(c.stop_reason(), Some(StopReason::StaleRequest));
        let mut i = input(10.0, (0.5, 0.0), Some(r));
        i.estop = true;
        assert_eq!(
            govern(&l, &i).stop_reason(),
            Some(StopReason::EmergencyStop)
        );
    }

    #[test]
    fn nan_requests_stop() {
        let l = SafetyLimits::default();
        let r = DriveRequest {
            linear_mps: f32::NAN,
            angular_rps: 0.0,
            stamp_s: 1.0,
        };
        let c = govern(&l, &input(1.0, (0.3, 0.0), Some(r)));
        assert_eq!(c.stop_reason(), Some(StopReason::InvalidRequest));
        assert!(c.linear_mps().is_finite());
    }

    proptest! {
        #[test]
        fn output_never_breaks_limits(prev_l in -3.0f32..3.0, prev_a in -3.0f32..3.0,
                                      lin in -10.0f32..10.0, ang in -10.0f32..10.0, age in 0.0f64..2.0) {
            let l = SafetyLimits::default();
            let prev = (prev_l.clamp(-l.max_reverse_mps, l.max_linear_mps), prev_a.clamp(-l.max_angular_rps, l.max_angular_rps));
            let r = DriveRequest { linear_mps: lin, angular_rps: ang, stamp_s: 5.0 - age };
            let c = govern(&l, &input(5.0, prev, Some(r)));
            prop_assert!(c.linear_mps() <= l.max_linear_mps && c.linear_mps() >= -l.max_reverse_mps);
            prop_assert!(c.angular_rps().abs() <= l.max_angular_rps);
            let max_dl = l.max_linear_accel_mps2.max(l.stop_decel_mps2) * 0.1 + 1e-5;
            prop_assert!((c.linear_mps() - prev.0).abs() <= max_dl);
        }
    }
}
