//! The one place where drive commands are made safe for the person in the wheelchair.
//!
//! Planners and path followers write a [`DriveRequest`]. In the `Act` stage, before any
//! actuator runs, the governor turns it into a [`SafeDriveCommand`]: speeds clamped,
//! accelerations limited, and a stop when the request, the camera or odometry goes stale
//! (watchdog) or an emergency stop is latched. Actuators (the simulator, the ROS bridge)
//! read only `SafeDriveCommand`, whose fields are private to this module, so no planner
//! can hand them anything that did not pass through [`govern`].
//!
//! The governor holds every limit to the `HARD_*` ceilings whatever the `SafetyLimits`
//! resource says, counts a stamp that is not a number or lies in the future as stale, and
//! ramps over at most [`MAX_TICK_S`] of a tick from what the base executed (rest after an
//! actuator's own stop, [`ActuatorStopped`]), so a stall of the main loop cannot make the
//! chair jump. It takes the e-stop and the sensors' heartbeat as the world provider left
//! them at the end of `Sense` ([`crate::app::SafetyInputSet`]); a later plugin's write to
//! either is undone.

use crate::app::{SafetyGovernorSet, SafetyInputSet};
use crate::ecs::MissionClock;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Fastest forward speed any configuration may set, m/s. A powered wheelchair's top speed is
/// about 1.7 m/s (6 km/h) and the simulated chair's 1.6 m/s, so indoors the governor, not
/// the motor controller, is what limits the chair; twice the default, three times the
/// robot's 0.5.
pub const HARD_MAX_LINEAR_MPS: f32 = 1.5;
/// Fastest reverse speed any configuration may set, m/s: reversing, the camera does not
/// see where the chair goes.
pub const HARD_MAX_REVERSE_MPS: f32 = 0.5;
/// Fastest turn rate any configuration may set, rad/s (about a quarter turn a second).
pub const HARD_MAX_ANGULAR_RPS: f32 = 1.5;
/// Largest forward acceleration any configuration may set, m/s²: twice the default; a
/// seated person feels more as a push.
pub const HARD_MAX_LINEAR_ACCEL_MPS2: f32 = 1.0;
/// Largest change of turn rate any configuration may set, rad/s² (2.5 times the default).
pub const HARD_MAX_ANGULAR_ACCEL_RPS2: f32 = 3.0;
/// Hardest stop any configuration may set, m/s² (about 0.25 g): harder, and a person
/// without a belt slides forward out of the seat.
pub const HARD_MAX_STOP_DECEL_MPS2: f32 = 2.5;
/// Gentlest stop any configuration may set, m/s²: from the fastest speed the chair still
/// stands within 3 s, so a stop cannot be configured away.
pub const HARD_MIN_STOP_DECEL_MPS2: f32 = 0.5;
/// Longest watchdog any configuration may set, seconds: at the fastest speed the chair
/// drives 1.5 m on a silent camera, request or odometry before it starts to brake. The ROS
/// bridge's `sensor_timeout_s` is held to it as well.
pub const HARD_MAX_WATCHDOG_S: f64 = 1.0;
/// Fastest the governor brakes a turn in a stop, rad/s² (the hardest stop at the largest
/// turn acceleration per forward acceleration): the turn's stop deceleration is derived
/// from three limits, and a plugin that writes a tiny forward acceleration must not make
/// it a jump.
const HARD_MAX_ANGULAR_STOP_DECEL_RPS2: f32 =
    HARD_MAX_STOP_DECEL_MPS2 * HARD_MAX_ANGULAR_ACCEL_RPS2 / HARD_MAX_LINEAR_ACCEL_MPS2;

/// How far ahead of the clock a stamp may be and still count, seconds. The ROS bridge
/// reads its receive times just after the tick's clock, so they may lead it by a little; a
/// stamp further ahead is a broken clock, and trusting it would keep a dead sensor fresh
/// for as long as it leads.
pub const FUTURE_STAMP_TOLERANCE_S: f64 = 0.1;

/// Longest tick the governor ramps over, seconds. A longer tick is a stall of the main loop
/// (ONNX, the disk, the first tick after loading models): ramped over whole, its first
/// command would jump. Above the slowest simulated tick in the repository (a 5 Hz camera,
/// 0.2 s), so simulated ramps are unchanged; the robot ticks at 15 Hz.
pub const MAX_TICK_S: f32 = 0.25;

/// Velocity, acceleration and watchdog limits of the base.
///
/// The fields are public so a mission file or plugin can configure them, but the governor
/// applies [`SafetyLimits::within_ceilings`], so no value written here takes the base past
/// the `HARD_*` ceilings of this module.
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
    /// Checks that every limit is a positive number within its hard ceiling; `origin`
    /// names the source.
    pub fn validate(&self, origin: &str) -> Result<(), crate::CoreError> {
        let fields = [
            (
                "max_linear_mps",
                self.max_linear_mps as f64,
                HARD_MAX_LINEAR_MPS as f64,
            ),
            (
                "max_reverse_mps",
                self.max_reverse_mps as f64,
                HARD_MAX_REVERSE_MPS as f64,
            ),
            (
                "max_angular_rps",
                self.max_angular_rps as f64,
                HARD_MAX_ANGULAR_RPS as f64,
            ),
            (
                "max_linear_accel_mps2",
                self.max_linear_accel_mps2 as f64,
                HARD_MAX_LINEAR_ACCEL_MPS2 as f64,
            ),
            (
                "max_angular_accel_rps2",
                self.max_angular_accel_rps2 as f64,
                HARD_MAX_ANGULAR_ACCEL_RPS2 as f64,
            ),
            (
                "stop_decel_mps2",
                self.stop_decel_mps2 as f64,
                HARD_MAX_STOP_DECEL_MPS2 as f64,
            ),
            ("watchdog_s", self.watchdog_s, HARD_MAX_WATCHDOG_S),
        ];
        let invalid = |name: &str, message: String| crate::CoreError::Invalid {
            origin: format!("{origin}: safety.{name}"),
            message,
        };
        for (name, v, ceiling) in fields {
            // Shown as written: 1.6 read as f32 is 1.600000023841858 as f64.
            let shown = if name == "watchdog_s" {
                v.to_string()
            } else {
                (v as f32).to_string()
            };
            let allowed = (v.is_finite() && v > 0.0) || (name == "max_reverse_mps" && v == 0.0);
            if !allowed {
                return Err(invalid(
                    name,
                    format!("must be a positive number, got {shown}"),
                ));
            }
            if v > ceiling {
                return Err(invalid(
                    name,
                    format!("{shown} is above the hard ceiling of {ceiling}"),
                ));
            }
        }
        if self.stop_decel_mps2 < HARD_MIN_STOP_DECEL_MPS2 {
            return Err(invalid(
                "stop_decel_mps2",
                format!(
                    "{} is below the hard floor of {HARD_MIN_STOP_DECEL_MPS2}",
                    self.stop_decel_mps2
                ),
            ));
        }
        Ok(())
    }

    /// The limits the governor applies: every field within its hard ceiling, whatever
    /// wrote the resource (a validated file is unchanged). A value that is not a positive
    /// number becomes the cautious end: no motion for a speed or an acceleration, zero for
    /// the watchdog (no stamp is fresh), the hardest stop for the stop deceleration.
    pub fn within_ceilings(&self) -> SafetyLimits {
        // `v > 0.0` is false for NaN, so NaN takes the cautious branch too.
        let capped = |v: f32, ceiling: f32| if v > 0.0 { v.min(ceiling) } else { 0.0 };
        let stop_decel_mps2 = if self.stop_decel_mps2 > 0.0 {
            self.stop_decel_mps2
                .clamp(HARD_MIN_STOP_DECEL_MPS2, HARD_MAX_STOP_DECEL_MPS2)
        } else {
            HARD_MAX_STOP_DECEL_MPS2
        };
        SafetyLimits {
            max_linear_mps: capped(self.max_linear_mps, HARD_MAX_LINEAR_MPS),
            max_reverse_mps: capped(self.max_reverse_mps, HARD_MAX_REVERSE_MPS),
            max_angular_rps: capped(self.max_angular_rps, HARD_MAX_ANGULAR_RPS),
            max_linear_accel_mps2: capped(self.max_linear_accel_mps2, HARD_MAX_LINEAR_ACCEL_MPS2),
            max_angular_accel_rps2: capped(
                self.max_angular_accel_rps2,
                HARD_MAX_ANGULAR_ACCEL_RPS2,
            ),
            stop_decel_mps2,
            watchdog_s: if self.watchdog_s > 0.0 {
                self.watchdog_s.min(HARD_MAX_WATCHDOG_S)
            } else {
                0.0
            },
        }
    }

    /// How fast a stop brakes the turn, rad/s²: in proportion to the forward stop, as the
    /// turn accelerates in proportion to the forward speed; the hardest ratio when the
    /// accelerations give none (zero), and never past the hardest angular stop.
    fn angular_stop_decel_rps2(&self) -> f32 {
        let decel = self.stop_decel_mps2 * self.max_angular_accel_rps2 / self.max_linear_accel_mps2;
        if decel.is_finite() && decel > 0.0 {
            decel.min(HARD_MAX_ANGULAR_STOP_DECEL_RPS2)
        } else {
            self.stop_decel_mps2 * HARD_MAX_ANGULAR_ACCEL_RPS2 / HARD_MAX_LINEAR_ACCEL_MPS2
        }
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
    /// Tick length, seconds; ramps use at most [`MAX_TICK_S`] of it.
    pub dt_s: f32,
    /// What the base executed last: the governor's last command, or zero when an actuator
    /// stopped the base on its own since (see [`executed_last`]).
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
///
/// `limits` are applied [`within_ceilings`](SafetyLimits::within_ceilings), so even a
/// resource a plugin overwrote cannot take the base past the hard ceilings.
pub fn govern(limits: &SafetyLimits, input: &GovernorInput) -> SafeDriveCommand {
    let limits = &limits.within_ceilings();
    let fresh = |t: f64| is_fresh(input.now_s, t, limits.watchdog_s);
    let stale = |t: Option<f64>| !t.is_some_and(fresh);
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
            Some(r) if !fresh(r.stamp_s) => Some(StopReason::StaleRequest),
            Some(_) => None,
        }
    };
    // A previous command that is not a number cannot be ramped from; rest can.
    let finite_or_rest = |v: f32| if v.is_finite() { v } else { 0.0 };
    let (prev_lin, prev_ang) = (
        finite_or_rest(input.previous.0),
        finite_or_rest(input.previous.1),
    );
    // `dt_s > 0.0` is false for NaN: no time, no change.
    let dt = if input.dt_s > 0.0 {
        input.dt_s.min(MAX_TICK_S)
    } else {
        0.0
    };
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
        _ => (
            step(prev_lin, 0.0, limits.stop_decel_mps2),
            step(prev_ang, 0.0, limits.angular_stop_decel_rps2()),
        ),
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

/// Whether a stamp is recent enough to drive on: a number, no older than the watchdog, and
/// no further ahead than [`FUTURE_STAMP_TOLERANCE_S`]. Under a zero watchdog (what
/// [`SafetyLimits::within_ceilings`] makes of one that is not a number) nothing is.
fn is_fresh(now_s: f64, stamp_s: f64, watchdog_s: f64) -> bool {
    let age = now_s - stamp_s;
    // A NaN or infinite stamp or clock gives a NaN or infinite age, which is never fresh.
    watchdog_s > 0.0 && age.is_finite() && age <= watchdog_s && age >= -FUTURE_STAMP_TOLERANCE_S
}

/// Whether the governor also watches odometry (the ROS bridge sets this; the simulator's
/// ground-truth pose cannot go silent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Resource, Default)]
pub struct RequireOdometry(pub bool);

/// Set by an actuator that stopped the base on its own since the governor's last command
/// (the ROS bridge does, when the main loop was silent past its timeout, on e-stop or on
/// silent sensors): the base stands, whatever the governor commanded last. Written every
/// tick by that actuator, before the governor; the simulator executes every command and
/// never sets it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Resource, Default)]
pub struct ActuatorStopped(pub bool);

/// What the base executed last: the governor's last command, or rest when an actuator has
/// stopped the base since. Ramping from the old command after such a stop would jump the
/// chair from rest to it.
pub fn executed_last(command: &SafeDriveCommand, actuator_stopped: bool) -> (f32, f32) {
    if actuator_stopped {
        (0.0, 0.0)
    } else {
        (command.linear_mps, command.angular_rps)
    }
}

/// The e-stop and the heartbeat as the world provider left them at the end of `Sense`
/// ([`SafetyInputSet`]). Private to this module: no plugin can name it, let alone write it.
#[derive(Debug, Clone, Copy, PartialEq, Resource, Default)]
struct SafetyInputs {
    estop: bool,
    heartbeat: SensorHeartbeat,
}

/// `SafetyInputSet`: the governor's inputs of this tick.
fn take_safety_inputs(
    estop: Res<EmergencyStop>,
    heartbeat: Res<SensorHeartbeat>,
    mut inputs: ResMut<SafetyInputs>,
) {
    *inputs = SafetyInputs {
        estop: estop.0,
        heartbeat: *heartbeat,
    };
}

/// Undoes a write to the e-stop or the heartbeat made after `Sense` (by a perception,
/// scene or planning plugin): the governor goes by what the provider wrote, and so does
/// the next tick. Warns once per resource.
fn undo_late_safety_writes(
    inputs: &SafetyInputs,
    estop: &mut EmergencyStop,
    heartbeat: &mut SensorHeartbeat,
    warned: &mut [bool; 2],
) {
    if estop.0 != inputs.estop {
        if !std::mem::replace(&mut warned[0], true) {
            tracing::warn!(
                "EmergencyStop was written after Sense (by a plugin of a later stage): ignored; only the world provider sets it"
            );
        }
        estop.0 = inputs.estop;
    }
    if *heartbeat != inputs.heartbeat {
        if !std::mem::replace(&mut warned[1], true) {
            tracing::warn!(
                "SensorHeartbeat was written after Sense (by a plugin of a later stage): ignored; only the world provider sets it"
            );
        }
        *heartbeat = inputs.heartbeat;
    }
}

/// The governor as a system; [`crate::App::new`] adds it to `Act` before every actuator.
/// It goes by the e-stop and heartbeat taken at the end of `Sense`, not by what the
/// resources hold now.
#[allow(clippy::too_many_arguments)]
fn safety_governor_system(
    limits: Res<SafetyLimits>,
    clock: Res<MissionClock>,
    request: Option<Res<DriveRequest>>,
    inputs: Option<Res<SafetyInputs>>,
    mut heartbeat: ResMut<SensorHeartbeat>,
    mut estop: ResMut<EmergencyStop>,
    mut warned: Local<[bool; 2]>,
    require_odometry: Res<RequireOdometry>,
    actuator_stopped: Res<ActuatorStopped>,
    mut command: ResMut<SafeDriveCommand>,
) {
    // Without the inputs of this tick (removed), stop: as if the e-stop were pressed.
    let inputs = inputs.map_or(
        SafetyInputs {
            estop: true,
            heartbeat: SensorHeartbeat::default(),
        },
        |i| *i,
    );
    undo_late_safety_writes(&inputs, &mut estop, &mut heartbeat, &mut warned);
    let input = GovernorInput {
        now_s: clock.time_s,
        dt_s: clock.dt_s as f32,
        previous: executed_last(&command, actuator_stopped.0),
        request: request.map(|r| *r),
        heartbeat: inputs.heartbeat,
        estop: inputs.estop,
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
    world.init_resource::<ActuatorStopped>();
    world.init_resource::<SafetyInputs>();
    world.insert_resource(SafeDriveCommand::zero());
    schedule.add_systems(take_safety_inputs.in_set(SafetyInputSet));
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

    #[test]
    fn validate_refuses_limits_above_the_ceilings_naming_field_and_ceiling() {
        SafetyLimits::default().validate("default").unwrap();
        let err = |l: SafetyLimits| l.validate("robot.toml").unwrap_err().to_string();
        let l = SafetyLimits {
            max_linear_mps: 50.0,
            ..Default::default()
        };
        let e = err(l);
        assert!(
            e.contains("robot.toml: safety.max_linear_mps") && e.contains("1.5"),
            "{e}"
        );
        let l = SafetyLimits {
            max_angular_rps: 1.6,
            ..Default::default()
        };
        let e = err(l);
        assert!(e.ends_with("1.6 is above the hard ceiling of 1.5"), "{e}");
        let l = SafetyLimits {
            watchdog_s: 1e6,
            ..Default::default()
        };
        let e = err(l);
        assert!(
            e.contains("safety.watchdog_s") && e.contains("ceiling of 1"),
            "{e}"
        );
        let l = SafetyLimits {
            stop_decel_mps2: 0.01,
            ..Default::default()
        };
        assert!(err(l).contains("safety.stop_decel_mps2"));
        // At the ceilings exactly is allowed.
        SafetyLimits {
            max_linear_mps: HARD_MAX_LINEAR_MPS,
            max_reverse_mps: HARD_MAX_REVERSE_MPS,
            max_angular_rps: HARD_MAX_ANGULAR_RPS,
            max_linear_accel_mps2: HARD_MAX_LINEAR_ACCEL_MPS2,
            max_angular_accel_rps2: HARD_MAX_ANGULAR_ACCEL_RPS2,
            stop_decel_mps2: HARD_MAX_STOP_DECEL_MPS2,
            watchdog_s: HARD_MAX_WATCHDOG_S,
        }
        .validate("max")
        .unwrap();
    }

    #[test]
    fn validated_limits_are_applied_unchanged() {
        let l = SafetyLimits::default();
        assert_eq!(l.within_ceilings(), l);
    }

    /// A plugin may overwrite the `SafetyLimits` resource with anything; the governor
    /// still holds the base to the hard ceilings, and its watchdogs still fire.
    #[test]
    fn overwritten_limits_cannot_exceed_the_ceilings() {
        let wild = SafetyLimits {
            max_linear_mps: 50.0,
            max_reverse_mps: f32::INFINITY,
            max_angular_rps: 1e9,
            max_linear_accel_mps2: 1e3,
            max_angular_accel_rps2: 1e3,
            stop_decel_mps2: 1e-9,
            watchdog_s: 1e6,
        };
        let r = DriveRequest {
            linear_mps: 50.0,
            angular_rps: 50.0,
            stamp_s: 1.0,
        };
        let mut prev = (0.0, 0.0);
        for _ in 0..100 {
            let c = govern(&wild, &input(1.0, prev, Some(r)));
            assert!(c.linear_mps() - prev.0 <= HARD_MAX_LINEAR_ACCEL_MPS2 * 0.1 + 1e-6);
            assert!(c.angular_rps() - prev.1 <= HARD_MAX_ANGULAR_ACCEL_RPS2 * 0.1 + 1e-6);
            prev = (c.linear_mps(), c.angular_rps());
        }
        assert_eq!(prev, (HARD_MAX_LINEAR_MPS, HARD_MAX_ANGULAR_RPS));
        // A camera silent for 2 s stops the base although the resource says 1e6 s, and
        // the stop brakes at no less than the hard floor.
        let mut i = input(3.0, prev, Some(DriveRequest { stamp_s: 3.0, ..r }));
        i.heartbeat.camera_s = Some(1.0);
        let c = govern(&wild, &i);
        assert_eq!(c.stop_reason(), Some(StopReason::CameraSilent));
        assert!(c.linear_mps() <= HARD_MAX_LINEAR_MPS - HARD_MIN_STOP_DECEL_MPS2 * 0.1 + 1e-6);
        // Limits that are not numbers allow no motion.
        let nan = SafetyLimits {
            max_linear_mps: f32::NAN,
            max_angular_rps: f32::NAN,
            ..Default::default()
        };
        let c = govern(&nan, &input(1.0, (0.0, 0.0), Some(r)));
        assert_eq!((c.linear_mps(), c.angular_rps()), (0.0, 0.0));
    }

    #[test]
    fn bad_stamps_are_stale() {
        let l = SafetyLimits::default();
        let r = DriveRequest {
            linear_mps: 0.5,
            angular_rps: 0.0,
            stamp_s: 10.0,
        };
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 10.0 + 0.5] {
            let mut i = input(10.0, (0.5, 0.0), Some(r));
            i.heartbeat.camera_s = Some(bad);
            assert_eq!(
                govern(&l, &i).stop_reason(),
                Some(StopReason::CameraSilent),
                "{bad}"
            );
            let mut i = input(10.0, (0.5, 0.0), Some(r));
            i.heartbeat.odometry_s = Some(bad);
            assert_eq!(
                govern(&l, &i).stop_reason(),
                Some(StopReason::OdometrySilent),
                "{bad}"
            );
            let i = input(10.0, (0.5, 0.0), Some(DriveRequest { stamp_s: bad, ..r }));
            assert_eq!(
                govern(&l, &i).stop_reason(),
                Some(StopReason::StaleRequest),
                "{bad}"
            );
        }
        // So does a watchdog that is not a number, even for stamps of this very instant.
        let nan_watchdog = SafetyLimits {
            watchdog_s: f64::NAN,
            ..l
        };
        let c = govern(&nan_watchdog, &input(10.0, (0.5, 0.0), Some(r)));
        assert_eq!(c.stop_reason(), Some(StopReason::CameraSilent));
        // A clock that is not a number makes every stamp stale.
        let mut i = input(10.0, (0.5, 0.0), Some(r));
        i.now_s = f64::NAN;
        assert_eq!(govern(&l, &i).stop_reason(), Some(StopReason::CameraSilent));
        // Within the tolerance ahead (the bridge's receive times lead the clock a little),
        // the stamps count.
        let ahead = 10.0 + FUTURE_STAMP_TOLERANCE_S / 2.0;
        let mut i = input(
            10.0,
            (0.5, 0.0),
            Some(DriveRequest {
                stamp_s: ahead,
                ..r
            }),
        );
        i.heartbeat = SensorHeartbeat {
            camera_s: Some(ahead),
            odometry_s: Some(ahead),
        };
        assert_eq!(govern(&l, &i).stop_reason(), None);
    }

    #[test]
    fn a_request_that_is_not_a_number_stops_the_base() {
        let l = SafetyLimits::default();
        for (lin, ang) in [
            (0.3, f32::NAN),
            (f32::INFINITY, 0.0),
            (0.0, f32::NEG_INFINITY),
        ] {
            let r = DriveRequest {
                linear_mps: lin,
                angular_rps: ang,
                stamp_s: 1.0,
            };
            let c = govern(&l, &input(1.0, (0.3, 0.2), Some(r)));
            assert_eq!(c.stop_reason(), Some(StopReason::InvalidRequest));
            assert!(c.linear_mps() < 0.3 && c.angular_rps() < 0.2);
        }
    }

    #[test]
    fn a_long_tick_ramps_over_the_capped_tick_only() {
        let l = SafetyLimits::default();
        let r = DriveRequest {
            linear_mps: 0.5,
            angular_rps: 0.0,
            stamp_s: 1.0,
        };
        let mut i = input(1.0, (0.0, 0.0), Some(r));
        i.dt_s = 0.5;
        let c = govern(&l, &i);
        assert!((c.linear_mps() - l.max_linear_accel_mps2 * MAX_TICK_S).abs() < 1e-6);
        for dt in [f32::NAN, f32::NEG_INFINITY, -1.0] {
            i.dt_s = dt;
            assert_eq!(govern(&l, &i).linear_mps(), 0.0, "{dt}");
        }
    }

    /// The case: driving at 0.5 m/s, the main loop stalls for 0.5 s, the bridge's
    /// watchdog stops the base, and on resume the first command starts again from rest.
    #[test]
    fn after_a_stall_the_base_ramps_up_from_rest() {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        install(&mut world, &mut schedule);
        // As `App::new` orders them: the inputs are taken (end of Sense) before the governor.
        schedule.configure_sets(SafetyInputSet.before(SafetyGovernorSet));
        let mut drive = |world: &mut World, now: f64, dt: f64, stopped: bool| {
            let mut clock = world.resource_mut::<MissionClock>();
            clock.time_s = now;
            clock.dt_s = dt;
            *world.resource_mut::<SensorHeartbeat>() = fresh(now);
            world.insert_resource(RequireOdometry(true));
            world.insert_resource(ActuatorStopped(stopped));
            world.insert_resource(DriveRequest {
                linear_mps: 0.5,
                angular_rps: 0.0,
                stamp_s: now,
            });
            schedule.run(world);
            world.resource::<SafeDriveCommand>().linear_mps()
        };
        world.init_resource::<MissionClock>();
        let mut t = 0.0;
        for _ in 0..20 {
            t += 0.1;
            drive(&mut world, t, 0.1, false);
        }
        assert!((world.resource::<SafeDriveCommand>().linear_mps() - 0.5).abs() < 1e-6);
        // The stall: 0.5 s without a tick; the bridge sent zero meanwhile and says so.
        let first = drive(&mut world, t + 0.5, 0.5, true);
        let l = SafetyLimits::default();
        assert!(
            first <= l.max_linear_accel_mps2 * MAX_TICK_S + 1e-6,
            "{first}"
        );
        // Then it ramps on from there, the bridge executing again.
        let second = drive(&mut world, t + 0.6, 0.1, false);
        assert!((second - first - l.max_linear_accel_mps2 * 0.1).abs() < 1e-6);
    }

    /// Any f32, the specials among them often: NaN, both infinities, zero, huge and tiny.
    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            3 => -5.0f32..5.0,
            1 => prop::num::f32::ANY,
            1 => Just(f32::NAN),
            1 => Just(f32::INFINITY),
            1 => Just(f32::NEG_INFINITY),
            1 => Just(0.0f32),
        ]
    }

    /// Any f64 stamp near the clock, or a special one.
    fn any_stamp(now: f64) -> impl Strategy<Value = Option<f64>> {
        prop_oneof![
            3 => (now - 2.0..now + 1.0).prop_map(Some),
            1 => prop::num::f64::ANY.prop_map(Some),
            1 => Just(Some(f64::NAN)),
            1 => Just(None),
        ]
    }

    /// Limits as a plugin might write them: sane, above the ceilings, or not numbers.
    fn any_limits() -> impl Strategy<Value = SafetyLimits> {
        let field = || {
            prop_oneof![
                3 => 0.0f32..3.0,
                1 => any_f32(),
            ]
        };
        (
            field(),
            field(),
            field(),
            field(),
            field(),
            field(),
            any_f32(),
        )
            .prop_map(
                |(lin, rev, ang, lin_acc, ang_acc, stop, watchdog)| SafetyLimits {
                    max_linear_mps: lin,
                    max_reverse_mps: rev,
                    max_angular_rps: ang,
                    max_linear_accel_mps2: lin_acc,
                    max_angular_accel_rps2: ang_acc,
                    stop_decel_mps2: stop,
                    watchdog_s: watchdog as f64,
                },
            )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Whatever the inputs, NaN and infinities among them, and whatever the tick: the
        /// command is a number, within the ceilings and the applied limits, and changes
        /// from a previous command within those limits by no more than the acceleration
        /// (or stop deceleration) times the capped tick.
        #[test]
        fn govern_is_finite_bounded_and_ramped_for_any_input(
            limits in any_limits(),
            prev in (any_f32(), any_f32()),
            lin in any_f32(), ang in any_f32(),
            dt in any_f32(),
            now in prop_oneof![4 => 0.0f64..100.0, 1 => prop::num::f64::ANY],
            stamps in (0.0f64..100.0).prop_flat_map(|t| (any_stamp(t), any_stamp(t), any_stamp(t))),
            has_request in any::<bool>(), estop in any::<bool>(), odo in any::<bool>(),
        ) {
            let input = GovernorInput {
                now_s: now,
                dt_s: dt,
                previous: prev,
                request: has_request.then_some(DriveRequest {
                    linear_mps: lin,
                    angular_rps: ang,
                    stamp_s: stamps.0.unwrap_or(now),
                }),
                heartbeat: SensorHeartbeat { camera_s: stamps.1, odometry_s: stamps.2 },
                estop,
                require_odometry: odo,
            };
            let c = govern(&limits, &input);
            let (v, w) = (c.linear_mps(), c.angular_rps());
            let applied = limits.within_ceilings();
            prop_assert!(v.is_finite() && w.is_finite());
            prop_assert!((-applied.max_reverse_mps..=applied.max_linear_mps).contains(&v));
            prop_assert!(w.abs() <= applied.max_angular_rps);
            prop_assert!((-HARD_MAX_REVERSE_MPS..=HARD_MAX_LINEAR_MPS).contains(&v));
            prop_assert!(w.abs() <= HARD_MAX_ANGULAR_RPS);
            let within = prev.0 <= applied.max_linear_mps && prev.0 >= -applied.max_reverse_mps
                && prev.1.abs() <= applied.max_angular_rps;
            if within {
                let tick = if dt > 0.0 { dt.min(MAX_TICK_S) } else { 0.0 };
                let lin_rate = applied.max_linear_accel_mps2.max(applied.stop_decel_mps2);
                let ang_rate = applied.max_angular_accel_rps2.max(applied.angular_stop_decel_rps2());
                prop_assert!((v - prev.0).abs() <= lin_rate * tick + 1e-5, "{v} from {}", prev.0);
                prop_assert!((w - prev.1).abs() <= ang_rate * tick + 1e-5, "{w} from {}", prev.1);
                prop_assert!(lin_rate <= HARD_MAX_STOP_DECEL_MPS2.max(HARD_MAX_LINEAR_ACCEL_MPS2));
                prop_assert!(ang_rate <= HARD_MAX_ANGULAR_STOP_DECEL_RPS2);
            }
            // Without a fresh, valid request the base only slows down.
            if c.stop_reason().is_some() && within {
                prop_assert!(v.abs() <= prev.0.abs() && w.abs() <= prev.1.abs());
            }
        }
    }
}
