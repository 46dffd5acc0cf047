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
    /// Clamps a requested pan and tilt into range.
    pub fn clamp(&self, pan_rad: f32, tilt_rad: f32) -> (f32, f32) {
        (
            pan_rad.clamp(-self.pan_max_rad, self.pan_max_rad),
            tilt_rad.clamp(self.tilt_min_rad, self.tilt_max_rad),
        )
    }
}
