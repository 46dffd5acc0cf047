//! Camera frames as the `Sense` stage delivers them, from the simulator or from ROS.

use crate::frames::CameraFrames;
use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics in pixels (0-based pixel centres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    /// Focal length in x, pixels.
    pub fx: f32,
    /// Focal length in y, pixels.
    pub fy: f32,
    /// Principal point x, pixels.
    pub cx: f32,
    /// Principal point y, pixels.
    pub cy: f32,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl CameraIntrinsics {
    /// ZED2-like intrinsics at a resolution: about 110 degrees horizontal field of view
    /// (the ZED2's 2.12 mm lens), square pixels, centred principal point.
    pub fn zed2_like(width: u32, height: u32) -> Self {
        let hfov = 110f32.to_radians();
        let f = width as f32 * 0.5 / (hfov * 0.5).tan();
        Self {
            fx: f,
            fy: f,
            cx: (width as f32 - 1.0) * 0.5,
            cy: (height as f32 - 1.0) * 0.5,
            width,
            height,
        }
    }

    /// Horizontal field of view, radians.
    pub fn hfov_rad(&self) -> f32 {
        2.0 * (self.width as f32 * 0.5 / self.fx).atan()
    }

    /// Vertical field of view, radians.
    pub fn vfov_rad(&self) -> f32 {
        2.0 * (self.height as f32 * 0.5 / self.fy).atan()
    }

    /// True when the focal lengths are positive and finite and the size is not zero.
    pub fn is_valid(&self) -> bool {
        self.fx.is_finite()
            && self.fy.is_finite()
            && self.fx > 0.0
            && self.fy > 0.0
            && self.width > 0
            && self.height > 0
    }
}

/// One registered RGB-D frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdFrame {
    /// Mission time of the exposure, seconds.
    pub stamp_s: f64,
    /// Intrinsics of both images (depth is registered to RGB).
    pub intrinsics: CameraIntrinsics,
    /// The camera's frames at the exposure.
    pub frames: CameraFrames,
    /// RGB8, row-major, `width * height * 3` bytes.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis in metres, row-major; NaN where invalid.
    pub depth_m: Vec<f32>,
}

/// The newest frame from the `Sense` stage, if any has arrived.
#[derive(Debug, Clone, Default, Resource)]
pub struct LatestFrame(pub Option<RgbdFrame>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zed2_like_has_110_degree_hfov() {
        let k = CameraIntrinsics::zed2_like(640, 480);
        assert!((k.hfov_rad().to_degrees() - 110.0).abs() < 0.01);
        assert!(k.is_valid());
    }
}
