//! Pairs RGB and depth images by timestamp into registered RGB-D frames.
//!
//! The ZED2 publishes RGB and depth as separate topics with the same stamp per exposure,
//! but they arrive in either order and either may be lost. Each side keeps a short queue;
//! a new image pairs with the closest image of the other side within the tolerance, and
//! anything older than a pair can never pair any more and is counted as unpaired.

use crate::image::{DepthImage, FrameError, RgbImage};
use garvey_core::ecs::CameraIntrinsics;
use std::collections::VecDeque;

/// An RGB image and its depth, paired.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedFrame {
    /// Stamp of the RGB image, seconds.
    pub stamp_s: f64,
    /// Intrinsics from the latest camera_info.
    pub intrinsics: CameraIntrinsics,
    /// RGB8.
    pub rgb: Vec<u8>,
    /// Depth, metres.
    pub depth_m: Vec<f32>,
}

/// Counters of what the pairer did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct PairingStats {
    /// Frames produced.
    pub paired: u64,
    /// Images that never found a partner.
    pub unpaired: u64,
    /// Pairs dropped for lack of a camera_info or a size mismatch.
    pub rejected: u64,
}

/// The pairing state.
#[derive(Debug, Clone)]
pub struct FramePairer {
    tolerance_s: f64,
    capacity: usize,
    rgb: VecDeque<RgbImage>,
    depth: VecDeque<DepthImage>,
    intrinsics: Option<CameraIntrinsics>,
    /// What happened so far.
    pub stats: PairingStats,
}

impl FramePairer {
    /// A pairer that accepts stamps up to `tolerance_s` apart and queues `capacity` images
    /// per side.
    pub fn new(tolerance_s: f64, capacity: usize) -> Self {
        Self {
            tolerance_s: tolerance_s.max(0.0),
            capacity: capacity.max(1),
            rgb: VecDeque::new(),
            depth: VecDeque::new(),
            intrinsics: None,
            stats: PairingStats::default(),
        }
    }

    /// Sets the intrinsics used for the next frames (from camera_info).
    pub fn set_intrinsics(&mut self, k: CameraIntrinsics) {
        self.intrinsics = Some(k);
    }

    /// The intrinsics in use, if a camera_info has arrived.
    pub fn intrinsics(&self) -> Option<CameraIntrinsics> {
        self.intrinsics
    }

    /// Adds an RGB image; returns a frame if it paired.
    pub fn push_rgb(&mut self, img: RgbImage) -> Option<Result<PairedFrame, FrameError>> {
        let best = closest(
            self.depth.iter().map(|d| d.stamp_s),
            img.stamp_s,
            self.tolerance_s,
        );
        match best {
            Some(i) => {
                self.stats.unpaired += i as u64;
                let depth = self.depth.drain(..=i).next_back()?;
                self.drop_older_rgb(img.stamp_s);
                Some(self.make(img, depth))
            }
            None => {
                push_bounded(&mut self.rgb, img, self.capacity, &mut self.stats.unpaired);
                None
            }
        }
    }

    /// Adds a depth image; returns a frame if it paired.
    pub fn push_depth(&mut self, img: DepthImage) -> Option<Result<PairedFrame, FrameError>> {
        let best = closest(
            self.rgb.iter().map(|r| r.stamp_s),
            img.stamp_s,
            self.tolerance_s,
        );
        match best {
            Some(i) => {
                self.stats.unpaired += i as u64;
                let rgb = self.rgb.drain(..=i).next_back()?;
                let older = self
                    .depth
                    .iter()
                    .take_while(|d| d.stamp_s < rgb.stamp_s)
                    .count();
                self.stats.unpaired += older as u64;
                self.depth.drain(..older);
                Some(self.make(rgb, img))
            }
            None => {
                push_bounded(
                    &mut self.depth,
                    img,
                    self.capacity,
                    &mut self.stats.unpaired,
                );
                None
            }
        }
    }

    fn drop_older_rgb(&mut self, stamp_s: f64) {
        let older = self.rgb.iter().take_while(|r| r.stamp_s < stamp_s).count();
        self.stats.unpaired += older as u64;
        self.rgb.drain(..older);
    }

    fn make(&mut self, rgb: RgbImage, depth: DepthImage) -> Result<PairedFrame, FrameError> {
        let result = self.check(&rgb, &depth).map(|intrinsics| PairedFrame {
            stamp_s: rgb.stamp_s,
            intrinsics,
            rgb: rgb.rgb,
            depth_m: depth.depth_m,
        });
        match &result {
            Ok(_) => self.stats.paired += 1,
            Err(_) => self.stats.rejected += 1,
        }
        result
    }

    fn check(&self, rgb: &RgbImage, depth: &DepthImage) -> Result<CameraIntrinsics, FrameError> {
        if (rgb.width, rgb.height) != (depth.width, depth.height) {
            return Err(FrameError::Mismatch {
                rgb_w: rgb.width,
                rgb_h: rgb.height,
                other: "depth",
                w: depth.width,
                h: depth.height,
            });
        }
        let k = self.intrinsics.ok_or(FrameError::Intrinsics {
            fx: 0.0,
            fy: 0.0,
            width: 0,
            height: 0,
        })?;
        if (k.width, k.height) == (rgb.width, rgb.height) {
            Ok(k)
        } else {
            // camera_info at another resolution (the ZED wrapper can downscale): rescale.
            let sx = rgb.width as f32 / k.width as f32;
            let sy = rgb.height as f32 / k.height as f32;
            if (sx - sy).abs() > 0.01 {
                return Err(FrameError::Mismatch {
                    rgb_w: rgb.width,
                    rgb_h: rgb.height,
                    other: "camera_info",
                    w: k.width,
                    h: k.height,
                });
            }
            Ok(CameraIntrinsics {
                fx: k.fx * sx,
                fy: k.fy * sy,
                cx: (k.cx + 0.5) * sx - 0.5,
                cy: (k.cy + 0.5) * sy - 0.5,
                width: rgb.width,
                height: rgb.height,
            })
        }
    }
}

fn closest(stamps: impl Iterator<Item = f64>, t: f64, tol: f64) -> Option<usize> {
    stamps
        .enumerate()
        .map(|(i, s)| (i, (s - t).abs()))
        .filter(|(_, d)| *d <= tol)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

fn push_bounded<T>(q: &mut VecDeque<T>, v: T, cap: usize, dropped: &mut u64) {
    if q.len() >= cap {
        q.pop_front();
        *dropped += 1;
    }
    q.push_back(v);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rgb(t: f64) -> RgbImage {
        RgbImage {
            stamp_s: t,
            width: 2,
            height: 1,
            rgb: vec![t as u8; 6],
        }
    }
    fn depth(t: f64) -> DepthImage {
        DepthImage {
            stamp_s: t,
            width: 2,
            height: 1,
            depth_m: vec![t as f32; 2],
        }
    }
    fn pairer() -> FramePairer {
        let mut p = FramePairer::new(0.01, 4);
        p.set_intrinsics(CameraIntrinsics::zed2_like(2, 1));
        p
    }

    #[test]
    fn pairs_in_either_order_within_tolerance() {
        let mut p = pairer();
        assert!(p.push_rgb(rgb(1.0)).is_none());
        let f = p.push_depth(depth(1.005)).unwrap().unwrap();
        assert_eq!(f.stamp_s, 1.0);
        assert!(p.push_depth(depth(2.0)).is_none());
        let f = p.push_rgb(rgb(2.0)).unwrap().unwrap();
        assert_eq!(f.depth_m, [2.0, 2.0]);
        assert_eq!(p.stats.paired, 2);
        assert_eq!(p.stats.unpaired, 0);
    }

    #[test]
    fn lost_images_are_counted_not_paired_wrongly() {
        let mut p = pairer();
        p.push_rgb(rgb(1.0)); // its depth is lost
        p.push_rgb(rgb(2.0));
        assert!(
            p.push_depth(depth(1.5)).is_none(),
            "0.5 s apart is not a pair"
        );
        let f = p.push_depth(depth(2.0)).unwrap().unwrap();
        assert_eq!(f.stamp_s, 2.0);
        // rgb 1.0 and depth 1.5 can never pair now.
        assert_eq!(p.stats.unpaired, 2);
    }

    #[test]
    fn missing_camera_info_and_size_mismatch_are_rejected() {
        let mut p = FramePairer::new(0.01, 4);
        p.push_rgb(rgb(1.0));
        assert_eq!(
            p.push_depth(depth(1.0)).unwrap().unwrap_err().kind(),
            "intrinsics"
        );
        p.set_intrinsics(CameraIntrinsics::zed2_like(2, 1));
        p.push_rgb(rgb(2.0));
        let mut d = depth(2.0);
        d.width = 1;
        d.depth_m.pop();
        assert_eq!(p.push_depth(d).unwrap().unwrap_err().kind(), "mismatch");
        assert_eq!(p.stats.rejected, 2);
    }

    #[test]
    fn camera_info_at_half_resolution_is_rescaled() {
        let mut p = FramePairer::new(0.01, 4);
        p.set_intrinsics(CameraIntrinsics::zed2_like(1, 1));
        let mut r = rgb(1.0);
        r.width = 2;
        r.height = 2;
        r.rgb = vec![0; 12];
        let mut d = depth(1.0);
        d.width = 2;
        d.height = 2;
        d.depth_m = vec![1.0; 4];
        p.push_rgb(r);
        let f = p.push_depth(d).unwrap().unwrap();
        assert_eq!(f.intrinsics.width, 2);
        assert!((f.intrinsics.fx - 2.0 * CameraIntrinsics::zed2_like(1, 1).fx).abs() < 1e-4);
    }
}
