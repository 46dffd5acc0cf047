//! The wheelchair's body and motors: its size and mass, and the differential-drive motor
//! model that turns a commanded (linear, angular) speed into wheel speeds the motors can
//! actually reach. The safety governor in garvey-core limits the *commands*; this model
//! limits what the hardware can physically do, so a bad command still cannot make the
//! simulated base jump.

use garvey_core::ecs::PanTiltLimits;
use garvey_core::frames::CameraMount;
use serde::{Deserialize, Serialize};

/// A powered wheelchair with a seated person and the camera mast.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelchairConfig {
    /// Chair plus person, kg.
    pub mass_kg: f32,
    /// Footprint length (forward), metres.
    pub length_m: f32,
    /// Footprint width, metres.
    pub width_m: f32,
    /// Height of the collision box from the floor (a seated person's head), metres.
    pub height_m: f32,
    /// Ground clearance below the collision box, metres.
    pub clearance_m: f32,
    /// Distance between the drive wheels, metres.
    pub wheel_track_m: f32,
    /// Fastest wheel surface speed the motors reach, m/s.
    pub max_wheel_speed_mps: f32,
    /// Largest wheel acceleration the motors deliver, m/s².
    pub max_wheel_accel_mps2: f32,
    /// Fastest forward speed of the controller, m/s.
    pub max_linear_mps: f32,
    /// Fastest reverse speed of the controller, m/s (positive number).
    pub max_reverse_mps: f32,
    /// Fastest turn rate of the controller, rad/s.
    pub max_angular_rps: f32,
    /// Where the pan-tilt unit sits on the base.
    pub mount: CameraMount,
    /// The pan-tilt unit's ranges and slew rate.
    pub pan_tilt: PanTiltLimits,
}

impl Default for WheelchairConfig {
    fn default() -> Self {
        // A mid-wheel-drive indoor power chair: about 6 km/h top speed.
        Self {
            mass_kg: 120.0,
            length_m: 1.1,
            width_m: 0.7,
            height_m: crate::generate::CHAIR_HEIGHT_M,
            clearance_m: 0.05,
            wheel_track_m: 0.56,
            max_wheel_speed_mps: 1.8,
            max_wheel_accel_mps2: 1.2,
            max_linear_mps: 1.6,
            max_reverse_mps: 0.6,
            max_angular_rps: 2.0,
            mount: CameraMount::default(),
            pan_tilt: PanTiltLimits::default(),
        }
    }
}

/// The state of the two drive motors: wheel surface speeds, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveMotors {
    /// Left wheel, m/s.
    pub left_mps: f32,
    /// Right wheel, m/s.
    pub right_mps: f32,
}

impl DriveMotors {
    /// Body speeds of the current wheel speeds: (linear m/s, angular rad/s).
    pub fn body_velocity(&self, cfg: &WheelchairConfig) -> (f32, f32) {
        (
            0.5 * (self.left_mps + self.right_mps),
            (self.right_mps - self.left_mps) / cfg.wheel_track_m,
        )
    }

    /// Moves the wheels towards the speeds a command asks for, within the motor limits,
    /// over `dt_s`. Non-finite commands are treated as a stop.
    pub fn drive(&mut self, cfg: &WheelchairConfig, linear_mps: f32, angular_rps: f32, dt_s: f32) {
        let (lin, ang) = if linear_mps.is_finite() && angular_rps.is_finite() {
            (
                linear_mps.clamp(-cfg.max_reverse_mps, cfg.max_linear_mps),
                angular_rps.clamp(-cfg.max_angular_rps, cfg.max_angular_rps),
            )
        } else {
            (0.0, 0.0)
        };
        let half_track = 0.5 * cfg.wheel_track_m;
        let (mut l, mut r) = (lin - ang * half_track, lin + ang * half_track);
        // Scale both wheels down together so the path's curvature is kept.
        let fastest = l.abs().max(r.abs());
        if fastest > cfg.max_wheel_speed_mps {
            let k = cfg.max_wheel_speed_mps / fastest;
            l *= k;
            r *= k;
        }
        let dv = cfg.max_wheel_accel_mps2 * dt_s.max(0.0);
        self.left_mps += (l - self.left_mps).clamp(-dv, dv);
        self.right_mps += (r - self.right_mps).clamp(-dv, dv);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motors_respect_speed_and_acceleration() {
        let cfg = WheelchairConfig::default();
        let mut m = DriveMotors::default();
        let dt = 0.01;
        let mut prev = m.body_velocity(&cfg);
        for _ in 0..1000 {
            m.drive(&cfg, 50.0, 40.0, dt);
            let (v, w) = m.body_velocity(&cfg);
            assert!(v <= cfg.max_linear_mps + 1e-5 && w.abs() <= cfg.max_angular_rps + 1e-5);
            assert!(m.left_mps.abs() <= cfg.max_wheel_speed_mps + 1e-5);
            assert!(m.right_mps.abs() <= cfg.max_wheel_speed_mps + 1e-5);
            assert!((v - prev.0).abs() <= cfg.max_wheel_accel_mps2 * dt + 1e-5);
            prev = (v, w);
        }
        m.drive(&cfg, f32::NAN, 0.0, 10.0);
        assert_eq!(m.body_velocity(&cfg), (0.0, 0.0));
    }
}
