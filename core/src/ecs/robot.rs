//! The robot entity: its pose, measured velocity, and pan-tilt state.

use crate::frames::{CameraMount, Pose2};
use bevy_ecs::prelude::Component;
use serde::{Deserialize, Serialize};

/// Marks the robot entity. Holds what does not change during a mission.
#[derive(Debug, Clone, Copy, PartialEq, Component, Default)]
pub struct Robot {
    /// Where the pan-tilt unit holds the camera.
    pub mount: CameraMount,
    /// Pan and tilt ranges and slew rate.
    pub pan_tilt_limits: PanTiltLimits,
}

/// Pose of base_link in the map (ground truth in simulation, localisation on the robot).
#[derive(Debug, Clone, Copy, PartialEq, Component, Default, Serialize, Deserialize)]
pub struct RobotPose(pub Pose2);

/// Measured base velocity.
#[derive(Debug, Clone, Copy, PartialEq, Component, Default, Serialize, Deserialize)]
pub struct BaseVelocity {
    /// Forward speed, m/s.
    pub linear_mps: f32,
    /// Turn rate, rad/s, counter-clockwise positive.
    pub angular_rps: f32,
}

/// Current pan and tilt of the camera unit.
#[derive(Debug, Clone, Copy, PartialEq, Component, Default, Serialize, Deserialize)]
pub struct PanTiltState {
    /// Pan, radians, positive = left.
    pub pan_rad: f32,
    /// Tilt, radians, positive = looking up.
    pub tilt_rad: f32,
}

/// The pan-tilt unit's joint limits and slew rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PanTiltLimits {
    /// Pan range, radians (symmetric about forward).
    pub pan_max_rad: f32,
    /// Lowest tilt, radians (negative looks down).
    pub tilt_min_rad: f32,
    /// Highest tilt, radians.
    pub tilt_max_rad: f32,
    /// Slew rate of either joint, rad/s.
    pub slew_rps: f32,
}

impl Default for PanTiltLimits {
    fn default() -> Self {
        Self {
            pan_max_rad: 2.6,
            tilt_min_rad: -0.8,
            tilt_max_rad: 0.5,
            slew_rps: 1.5,
        }
    }
}

impl PanTiltLimits {
    /// Clamps a requested pan and tilt into range. Never panics, unlike `f32::clamp`, on
    /// limits [`PanTiltLimits::validate`] would refuse (NaN, min above max): a NaN bound
    /// is ignored and the result is then at most the upper bound.
    pub fn clamp(&self, pan_rad: f32, tilt_rad: f32) -> (f32, f32) {
        (
            pan_rad.max(-self.pan_max_rad).min(self.pan_max_rad),
            tilt_rad.max(self.tilt_min_rad).min(self.tilt_max_rad),
        )
    }

    /// Checks the limits; the message names the field (`pan_max_rad: ...`).
    pub fn validate(&self) -> Result<(), String> {
        for (field, v) in [
            ("pan_max_rad", self.pan_max_rad),
            ("tilt_min_rad", self.tilt_min_rad),
            ("tilt_max_rad", self.tilt_max_rad),
        ] {
            if !v.is_finite() {
                return Err(format!(
                    "{field}: must be a finite number of radians, got {v}"
                ));
            }
        }
        if self.pan_max_rad < 0.0 {
            return Err(format!(
                "pan_max_rad: must be 0 or more (the range is symmetric), got {}",
                self.pan_max_rad
            ));
        }
        if self.tilt_min_rad > self.tilt_max_rad {
            return Err(format!(
                "tilt_min_rad: {} is above tilt_max_rad {}",
                self.tilt_min_rad, self.tilt_max_rad
            ));
        }
        if !(self.slew_rps.is_finite() && self.slew_rps > 0.0) {
            return Err(format!(
                "slew_rps: must be a positive number, got {}",
                self.slew_rps
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod pan_tilt_tests {
    use super::*;

    #[test]
    fn bad_limits_are_refused_naming_the_field() {
        let ok = PanTiltLimits::default();
        assert_eq!(ok.validate(), Ok(()));
        let cases = [
            (
                PanTiltLimits {
                    pan_max_rad: f32::NAN,
                    ..ok
                },
                "pan_max_rad",
            ),
            (
                PanTiltLimits {
                    pan_max_rad: -1.0,
                    ..ok
                },
                "pan_max_rad",
            ),
            (
                PanTiltLimits {
                    tilt_min_rad: f32::INFINITY,
                    ..ok
                },
                "tilt_min_rad",
            ),
            (
                PanTiltLimits {
                    tilt_min_rad: 0.6,
                    ..ok
                },
                "tilt_min_rad: 0.6 is above",
            ),
            (
                PanTiltLimits {
                    slew_rps: 0.0,
                    ..ok
                },
                "slew_rps",
            ),
        ];
        for (limits, want) in cases {
            let e = limits.validate().unwrap_err();
            assert!(e.starts_with(want), "{e}");
        }
    }

    #[test]
    fn clamping_never_panics_on_bad_limits() {
        let ok = PanTiltLimits::default();
        assert_eq!(ok.clamp(9.0, -9.0), (2.6, -0.8));
        assert_eq!(ok.clamp(0.1, 0.2), (0.1, 0.2));
        for bad in [
            PanTiltLimits {
                pan_max_rad: f32::NAN,
                tilt_min_rad: f32::NAN,
                ..ok
            },
            PanTiltLimits {
                pan_max_rad: -1.0,
                tilt_min_rad: 1.0,
                tilt_max_rad: -1.0,
                ..ok
            },
        ] {
            let (p, t) = bad.clamp(0.3, 0.3);
            assert!(!p.is_nan() && !t.is_nan());
        }
    }
}
