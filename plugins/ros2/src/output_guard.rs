//! The I/O thread's own safety rules, pure so each is tested alone: why it must force zero
//! velocity this cycle ([`forced_stop`]), what it may publish after what it published last
//! ([`OutputLimiter`]), and which queued images are worth decoding ([`newest`]).
//!
//! They are the bridge's second line, behind the governor: they hold even when the main
//! loop stalls, dies or hands over something the governor would never have made.

use garvey_core::safety::{MAX_TICK_S, SafetyLimits};
use std::time::{Duration, Instant};

/// What the stop rule looks at, as ages at one instant (`None`: never received).
#[derive(Debug, Clone, Copy)]
pub struct StopInputs {
    /// A stop was asked for (a signal, Ctrl-C).
    pub shutdown: bool,
    /// `/garvey/estop` is latched.
    pub estop_latched: bool,
    /// Age of the last e-stop message.
    pub estop_age: Option<Duration>,
    /// With a heartbeat configured, an e-stop silent for longer than this stops the base.
    pub estop_heartbeat: Option<Duration>,
    /// Age of the last paired camera frame.
    pub camera_age: Option<Duration>,
    /// Age of the last pose.
    pub odometry_age: Option<Duration>,
    /// Age of the main loop's last command.
    pub command_age: Option<Duration>,
    /// `sensor_timeout_s`.
    pub timeout: Duration,
}

/// Why the bridge must publish zero now, in the order the reasons are checked, or `None`.
pub fn forced_stop(i: &StopInputs) -> Option<&'static str> {
    let silent = |age: Option<Duration>, limit: Duration| age.is_none_or(|a| a > limit);
    if i.shutdown {
        Some("shutdown")
    } else if i.estop_latched {
        Some("emergency_stop")
    } else if i.estop_heartbeat.is_some_and(|h| silent(i.estop_age, h)) {
        Some("estop_heartbeat_silent")
    } else if silent(i.camera_age, i.timeout) {
        Some("camera_silent")
    } else if silent(i.odometry_age, i.timeout) {
        Some("odometry_silent")
    } else if silent(i.command_age, i.timeout) {
        Some("main_loop_silent")
    } else {
        None
    }
}

/// Clamps and ramps what the I/O thread publishes, from what it published last.
///
/// The governor already does both, but from the main loop's side: a command handed over
/// after a stall, or one the bridge never sent because it was forcing zero, would reach
/// the base as a jump. Here the ramp starts from the last *published* velocity, so after a
/// forced stop the base speeds up from rest at the mission's accelerations (held to the
/// hard ceilings). Slowing down, and a forced stop, take effect at once: stopping is never
/// what hurts, and a stop must be on the wire within the timeout.
#[derive(Debug, Clone)]
pub struct OutputLimiter {
    limits: SafetyLimits,
    last: (f32, f32),
    last_at: Option<Instant>,
}

impl OutputLimiter {
    /// A limiter at rest, with `limits` held to the hard ceilings.
    pub fn new(limits: &SafetyLimits) -> Self {
        Self {
            limits: limits.within_ceilings(),
            last: (0.0, 0.0),
            last_at: None,
        }
    }

    /// The velocity last published.
    pub fn last(&self) -> (f32, f32) {
        self.last
    }

    /// What to publish at `now` for the governor's `want`; zero while `forced`. Speeding up
    /// is limited by the time since the last publish, at most [`MAX_TICK_S`] of it.
    pub fn next(&mut self, want: (f32, f32), forced: bool, now: Instant) -> (f32, f32) {
        let dt = self
            .last_at
            .map(|t| now.saturating_duration_since(t).as_secs_f32())
            .unwrap_or(0.0)
            .min(MAX_TICK_S);
        let l = &self.limits;
        let out = if forced {
            (0.0, 0.0)
        } else {
            let v = clamp_speed(want.0, l.max_reverse_mps, l.max_linear_mps);
            let w = clamp_speed(want.1, l.max_angular_rps, l.max_angular_rps);
            (
                ramp_up(self.last.0, v, l.max_linear_accel_mps2 * dt),
                ramp_up(self.last.1, w, l.max_angular_accel_rps2 * dt),
            )
        };
        self.last = out;
        self.last_at = Some(now);
        out
    }
}

/// `v` within `-backward..=forward` (both 0 or more); anything not a number is zero.
fn clamp_speed(v: f32, backward: f32, forward: f32) -> f32 {
    if v.is_finite() {
        v.clamp(-backward, forward)
    } else {
        0.0
    }
}

/// From `last` towards `want`: slowing down at once, speeding up by at most `step`. A
/// change of direction passes through rest, so it speeds up from zero.
fn ramp_up(last: f32, want: f32, step: f32) -> f32 {
    let from = if last * want > 0.0 { last } else { 0.0 };
    if want.abs() <= from.abs() {
        want
    } else {
        from + (want - from).clamp(-step, step)
    }
}

/// The newest `keep` of `queued` (oldest first) and how many older ones were left out.
/// Images queued behind newer ones are stale: decoding them only delays the next cycle's
/// stop decision.
pub fn newest<T>(mut queued: Vec<T>, keep: usize) -> (Vec<T>, usize) {
    let stale = queued.len().saturating_sub(keep);
    queued.drain(..stale);
    (queued, stale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const MS: Duration = Duration::from_millis(1);

    /// A fault applied to live inputs, and the reason it must give.
    type Fault = (fn(&mut StopInputs), &'static str);

    fn live() -> StopInputs {
        StopInputs {
            shutdown: false,
            estop_latched: false,
            estop_age: None,
            estop_heartbeat: None,
            camera_age: Some(10 * MS),
            odometry_age: Some(10 * MS),
            command_age: Some(10 * MS),
            timeout: 500 * MS,
        }
    }

    #[test]
    fn live_inputs_force_nothing_and_each_fault_is_named() {
        assert_eq!(forced_stop(&live()), None);
        let cases: [Fault; 7] = [
            (|i| i.shutdown = true, "shutdown"),
            (|i| i.estop_latched = true, "emergency_stop"),
            (|i| i.camera_age = Some(501 * MS), "camera_silent"),
            (|i| i.camera_age = None, "camera_silent"),
            (|i| i.odometry_age = Some(2000 * MS), "odometry_silent"),
            (|i| i.command_age = None, "main_loop_silent"),
            (
                |i| {
                    i.estop_heartbeat = Some(200 * MS);
                    i.estop_age = Some(250 * MS);
                },
                "estop_heartbeat_silent",
            ),
        ];
        for (fault, reason) in cases {
            let mut i = live();
            fault(&mut i);
            assert_eq!(forced_stop(&i), Some(reason));
        }
    }

    #[test]
    fn the_estop_heartbeat_is_checked_only_when_configured() {
        let mut i = live();
        i.estop_age = None;
        assert_eq!(forced_stop(&i), None, "no heartbeat asked for");
        i.estop_heartbeat = Some(200 * MS);
        assert_eq!(
            forced_stop(&i),
            Some("estop_heartbeat_silent"),
            "never heard"
        );
        i.estop_age = Some(150 * MS);
        assert_eq!(forced_stop(&i), None);
    }

    #[test]
    fn after_a_forced_stop_the_output_ramps_up_from_rest() {
        let limits = SafetyLimits::default();
        let mut g = OutputLimiter::new(&limits);
        let t0 = Instant::now();
        assert_eq!(
            g.next((0.5, 0.0), false, t0),
            (0.0, 0.0),
            "no time has passed"
        );
        let mut t = t0;
        for _ in 0..20 {
            t += 50 * MS;
            g.next((0.5, 0.0), false, t);
        }
        assert!(
            (g.last().0 - 0.5).abs() < 1e-5,
            "reached after 0.5 s at 0.5 m/s²"
        );
        t += 10 * MS;
        assert_eq!(
            g.next((0.5, 0.0), true, t),
            (0.0, 0.0),
            "forced: zero at once"
        );
        // A long stall, then the governor's old command again: one capped step, no jump.
        t += Duration::from_secs(2);
        let (v, _) = g.next((0.5, 0.0), false, t);
        assert!(
            (v - limits.max_linear_accel_mps2 * MAX_TICK_S).abs() < 1e-6,
            "{v}"
        );
    }

    #[test]
    fn commands_past_the_ceilings_or_not_numbers_are_clamped() {
        let mut g = OutputLimiter::new(&SafetyLimits {
            max_linear_accel_mps2: 1e9,
            max_angular_accel_rps2: 1e9,
            ..SafetyLimits::default()
        });
        let t0 = Instant::now();
        g.next((0.0, 0.0), false, t0);
        let t1 = t0 + Duration::from_secs(1);
        let (v, w) = g.next((50.0, -50.0), false, t1);
        // The accelerations above were held to the hard ceilings (1 m/s², 3 rad/s²) and the
        // speeds to the mission's limits.
        assert_eq!((v, w), (0.25, -0.75));
        assert_eq!(g.next((f32::NAN, f32::INFINITY), false, t1), (0.0, 0.0));
        assert_eq!(g.next((-5.0, 0.0), false, t1 + 100 * MS).0, -0.1);
    }

    #[test]
    fn only_the_newest_images_are_decoded() {
        assert_eq!(newest(vec![1, 2, 3, 4, 5], 2), (vec![4, 5], 3));
        assert_eq!(newest(vec![1], 2), (vec![1], 0));
        assert_eq!(newest(Vec::<u8>::new(), 2), (vec![], 0));
    }

    proptest! {
        /// Whatever the governor hands over, and whenever: no published step speeds the
        /// base up by more than the acceleration limit allows for the time since the last
        /// publish (the hard ceiling of a tick at most), and nothing exceeds the limits.
        #[test]
        fn no_published_step_speeds_up_past_the_acceleration_limit(
            steps in proptest::collection::vec(
                (-5.0f32..5.0, -5.0f32..5.0, 0u64..600, any::<bool>(), any::<bool>()),
                1..200,
            ),
        ) {
            let limits = SafetyLimits::default();
            let mut g = OutputLimiter::new(&limits);
            let mut t = Instant::now();
            let mut prev = g.next((0.0, 0.0), true, t);
            for (v, w, ms, forced, nan) in steps {
                t += Duration::from_millis(ms);
                let want = if nan { (f32::NAN, w) } else { (v, w) };
                let out = g.next(want, forced, t);
                let dt = (ms as f32 / 1000.0).min(MAX_TICK_S);
                let speed_up = |a: f32, b: f32| if a * b > 0.0 { b.abs() - a.abs() } else { b.abs() };
                prop_assert!(speed_up(prev.0, out.0) <= limits.max_linear_accel_mps2 * dt + 1e-5);
                prop_assert!(speed_up(prev.1, out.1) <= limits.max_angular_accel_rps2 * dt + 1e-5);
                prop_assert!(out.0 <= limits.max_linear_mps && out.0 >= -limits.max_reverse_mps);
                prop_assert!(out.1.abs() <= limits.max_angular_rps);
                if forced {
                    prop_assert_eq!(out, (0.0, 0.0));
                }
                prev = out;
            }
        }
    }
}
