//! The pan-tilt unit: two joints that move towards their target at a fixed slew rate and
//! never leave their limits.

use garvey_core::ecs::{PanTiltLimits, PanTiltState};

/// A pan-tilt unit with its limits, where it is, and where it is going.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanTiltUnit {
    /// Ranges and slew rate.
    pub limits: PanTiltLimits,
    /// Where the joints are.
    pub state: PanTiltState,
    /// Where they are going (already clamped to the limits).
    pub target: PanTiltState,
}

impl PanTiltUnit {
    /// A unit at rest looking straight ahead.
    pub fn new(limits: PanTiltLimits) -> Self {
        Self {
            limits,
            state: PanTiltState::default(),
            target: PanTiltState::default(),
        }
    }

    /// Sets a new target; out-of-range or non-finite requests are clamped or ignored.
    pub fn set_target(&mut self, pan_rad: f32, tilt_rad: f32) {
        if !(pan_rad.is_finite() && tilt_rad.is_finite()) {
            return;
        }
        let (pan_rad, tilt_rad) = self.limits.clamp(pan_rad, tilt_rad);
        self.target = PanTiltState { pan_rad, tilt_rad };
    }

    /// Moves both joints towards the target for `dt_s`.
    pub fn step(&mut self, dt_s: f32) {
        let max = self.limits.slew_rps * dt_s.max(0.0);
        self.state.pan_rad += (self.target.pan_rad - self.state.pan_rad).clamp(-max, max);
        self.state.tilt_rad += (self.target.tilt_rad - self.state.tilt_rad).clamp(-max, max);
    }

    /// Whether the joints have reached the target.
    pub fn settled(&self) -> bool {
        (self.state.pan_rad - self.target.pan_rad).abs() < 1e-4
            && (self.state.tilt_rad - self.target.tilt_rad).abs() < 1e-4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slews_within_limits() {
        let limits = PanTiltLimits::default();
        let mut u = PanTiltUnit::new(limits);
        u.set_target(10.0, -10.0);
        assert_eq!(u.target.pan_rad, limits.pan_max_rad);
        assert_eq!(u.target.tilt_rad, limits.tilt_min_rad);
        u.step(0.1);
        assert!((u.state.pan_rad - limits.slew_rps * 0.1).abs() < 1e-6);
        for _ in 0..100 {
            u.step(0.1);
        }
        assert!(u.settled());
        u.set_target(f32::NAN, 0.0);
        assert_eq!(u.target.pan_rad, limits.pan_max_rad);
    }
}
