//! Frustum point clouds for Frustum PointNet, from a depth image (runtime) or from a
//! SUN RGB-D point list (datasets).
//!
//! The rules (DATA.md, Frustum PointNets' SUN RGB-D variant):
//! - points in the **upright camera** frame (x right, y down, z forward, gravity-aligned);
//! - a point belongs to the frustum when its pixel coordinate (u, v), pixel centres at
//!   integers like the intrinsics, lies in `x1 <= u < x2`, `y1 <= v < y2`;
//! - NaN, non-positive and out-of-range depth is dropped;
//! - the frustum angle is that of the 2D box centre back-projected at depth 20:
//!   `frustum_angle = -atan2(z, x)`, and the cloud is rotated about the up axis by
//!   `rot_angle = pi/2 + frustum_angle` with `x' = cos·x - sin·z`, `z' = sin·x + cos·z`,
//!   so the box centre looks straight down +z;
//! - resampled to `num_point` points with replacement, from a seeded generator, so the
//!   same frame gives the same cloud;
//! - channels x y z r g b, rgb in 0..1.
//!
//! Under this rotation a box yaw (counter-clockwise about up, in upright depth) becomes
//! `yaw + rot_angle`; [`crate::box_decode`] undoes it.

use crate::proposals::Proposal2d;
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, upright_depth_to_upright_camera};
use glam::{Mat3, Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Channels per frustum point: x y z r g b.
pub const POINT_CHANNELS: usize = 6;

/// How frustums are built.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrustumConfig {
    /// Points per frustum after resampling (the model's NUM_POINT).
    pub num_point: usize,
    /// Frustums with fewer valid points than this give no box (and a counted warning).
    pub min_points: usize,
    /// Depth beyond this is ignored, metres (SUN RGB-D clamps at 8 m).
    pub max_depth_m: f32,
    /// Seed of the resampling generator (mixed with the proposal index).
    pub seed: u64,
}

impl Default for FrustumConfig {
    fn default() -> Self {
        Self {
            num_point: 1024,
            min_points: 8,
            max_depth_m: 8.0,
            seed: 0,
        }
    }
}

/// One frustum, ready for the network.
#[derive(Debug, Clone, PartialEq)]
pub struct FrustumCloud {
    /// `num_point * 6` values: rotated upright-camera x y z, then r g b in 0..1.
    pub points: Vec<f32>,
    /// The rotation applied about the up axis, radians (pi/2 + frustum angle).
    pub rot_angle: f32,
    /// Valid points inside the 2D box before resampling.
    pub valid_points: usize,
    /// The proposal it came from.
    pub proposal: Proposal2d,
}

/// Why a proposal has no frustum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrustumSkip {
    /// Fewer valid depth points in the box than `min_points`.
    TooFewPoints {
        /// How many there were.
        found: usize,
    },
}

/// The camera model a frustum needs: intrinsics plus the rotation from the optical frame
/// to the upright camera frame (gravity-aligned at the camera).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrustumCamera {
    /// Pinhole intrinsics (pixel centres at integers).
    pub intrinsics: CameraIntrinsics,
    /// upright_camera_from_optical rotation.
    pub upright_camera_from_optical: Mat3,
}

impl FrustumCamera {
    /// The camera of a frame.
    pub fn new(intrinsics: CameraIntrinsics, frames: &CameraFrames) -> Self {
        let upright_depth_from_optical =
            (frames.map_from_upright_depth().inverse() * frames.map_from_optical()).matrix();
        // upright camera = (x, -z, y) of upright depth
        let cam_from_depth = Mat3::from_cols(Vec3::X, Vec3::Z, -Vec3::Y);
        Self {
            intrinsics,
            upright_camera_from_optical: cam_from_depth * upright_depth_from_optical,
        }
    }

    /// The upright-camera direction of pixel (u, v) scaled to optical depth `d`.
    pub fn back_project(&self, u: f32, v: f32, d: f32) -> Vec3 {
        let k = &self.intrinsics;
        let optical = Vec3::new((u - k.cx) * d / k.fx, (v - k.cy) * d / k.fy, d);
        self.upright_camera_from_optical * optical
    }

    /// The rotation angle that centres a 2D box: `pi/2 + frustum_angle`.
    pub fn rot_angle(&self, bbox: &[f32; 4]) -> f32 {
        let c = self.back_project((bbox[0] + bbox[2]) * 0.5, (bbox[1] + bbox[3]) * 0.5, 20.0);
        let frustum_angle = -c.z.atan2(c.x);
        std::f32::consts::FRAC_PI_2 + frustum_angle
    }
}

/// Rotates an upright-camera point about the up axis the way the frustum is centred.
pub fn rotate_to_center(p: Vec3, rot_angle: f32) -> Vec3 {
    let (s, c) = rot_angle.sin_cos();
    Vec3::new(c * p.x - s * p.z, p.y, s * p.x + c * p.z)
}

/// Undoes [`rotate_to_center`].
pub fn rotate_from_center(p: Vec3, rot_angle: f32) -> Vec3 {
    rotate_to_center(p, -rot_angle)
}

/// Reusable buffers, so a frame with 16 boxes does not allocate per box.
#[derive(Debug, Default, Clone)]
pub struct FrustumScratch {
    candidates: Vec<[f32; POINT_CHANNELS]>,
}

/// Frustum extraction from a registered RGB-D frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrustumExtractor {
    /// The rules.
    pub config: FrustumConfig,
}

impl FrustumExtractor {
    /// An extractor with these rules.
    pub fn new(config: FrustumConfig) -> Self {
        Self { config }
    }

    /// The frustum of proposal `index` in a frame whose buffers were validated
    /// ([`crate::image_prep::validate_frame`]).
    pub fn from_frame(
        &self,
        frame: &RgbdFrame,
        camera: &FrustumCamera,
        proposal: &Proposal2d,
        index: usize,
        scratch: &mut FrustumScratch,
    ) -> Result<FrustumCloud, FrustumSkip> {
        let k = &frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let b = proposal.bbox;
        // Integer pixel u is inside when x1 <= u < x2.
        let u0 = b[0].ceil().max(0.0) as usize;
        let v0 = b[1].ceil().max(0.0) as usize;
        let u1 = (b[2].ceil().max(0.0) as usize).min(w);
        let v1 = (b[3].ceil().max(0.0) as usize).min(h);
        let rot = camera.rot_angle(&b);
        scratch.candidates.clear();
        for v in v0..v1 {
            let row = v * w;
            for u in u0..u1 {
                let d = frame.depth_m[row + u];
                if !(d > 0.0 && d <= self.config.max_depth_m) {
                    continue; // NaN, zero, negative and far depth
                }
                let p = rotate_to_center(camera.back_project(u as f32, v as f32, d), rot);
                let c = &frame.rgb[(row + u) * 3..(row + u) * 3 + 3];
                scratch.candidates.push([
                    p.x,
                    p.y,
                    p.z,
                    c[0] as f32 / 255.0,
                    c[1] as f32 / 255.0,
                    c[2] as f32 / 255.0,
                ]);
            }
        }
        self.resample(scratch, rot, proposal, index)
    }

    /// The frustum of proposal `index` among points given in upright depth coordinates
    /// with their pixel coordinates (SUN RGB-D `depth/ID.txt` projected through the calib).
    pub fn from_points(
        &self,
        points: &[DatasetPoint],
        camera: &FrustumCamera,
        proposal: &Proposal2d,
        index: usize,
        scratch: &mut FrustumScratch,
    ) -> Result<FrustumCloud, FrustumSkip> {
        let b = proposal.bbox;
        let rot = camera.rot_angle(&b);
        scratch.candidates.clear();
        for p in points {
            let inside = p.uv.x >= b[0] && p.uv.x < b[2] && p.uv.y >= b[1] && p.uv.y < b[3];
            if !inside || !p.upright_depth.is_finite() {
                continue;
            }
            let cam = upright_depth_to_upright_camera(p.upright_depth);
            if !(cam.z > 0.0 && cam.z <= self.config.max_depth_m) {
                continue;
            }
            let q = rotate_to_center(cam, rot);
            scratch
                .candidates
                .push([q.x, q.y, q.z, p.rgb[0], p.rgb[1], p.rgb[2]]);
        }
        self.resample(scratch, rot, proposal, index)
    }

    fn resample(
        &self,
        scratch: &FrustumScratch,
        rot_angle: f32,
        proposal: &Proposal2d,
        index: usize,
    ) -> Result<FrustumCloud, FrustumSkip> {
        let n = scratch.candidates.len();
        if n < self.config.min_points.max(1) {
            return Err(FrustumSkip::TooFewPoints { found: n });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(
            self.config.seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        let mut points = Vec::with_capacity(self.config.num_point * POINT_CHANNELS);
        for _ in 0..self.config.num_point {
            points.extend_from_slice(&scratch.candidates[rng.random_range(0..n)]);
        }
        Ok(FrustumCloud {
            points,
            rot_angle,
            valid_points: n,
            proposal: *proposal,
        })
    }
}

/// A dataset point: where it projects in the image, where it is, what colour it has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatasetPoint {
    /// Pixel coordinate (pixel centres at integers).
    pub uv: Vec2,
    /// Position in upright depth coordinates (x right, y forward, z up), metres.
    pub upright_depth: Vec3,
    /// Colour, 0..1.
    pub rgb: [f32; 3],
}

/// The one-hot class vector the network takes, `num_class` long; `None` when the class is
/// not one the model knows.
pub fn one_hot(model_index: Option<usize>, num_class: usize) -> Option<Vec<f32>> {
    let i = model_index.filter(|i| *i < num_class)?;
    let mut v = vec![0.0; num_class];
    v[i] = 1.0;
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::frames::{CameraMount, Pose2};
    use garvey_core::taxonomy::ObjectClassId;
    use std::f32::consts::FRAC_PI_2;

    fn wall_frame(depth: f32, tilt: f32) -> RgbdFrame {
        let k = CameraIntrinsics::zed2_like(64, 48);
        RgbdFrame {
            stamp_s: 0.0,
            intrinsics: k,
            frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, tilt),
            rgb: (0..64 * 48 * 3).map(|i| (i % 251) as u8).collect(),
            depth_m: vec![depth; 64 * 48],
        }
    }

    fn proposal(b: [f32; 4]) -> Proposal2d {
        Proposal2d {
            bbox: b,
            class: ObjectClassId(1),
            score: 0.9,
        }
    }

    #[test]
    fn centred_box_in_a_level_camera_needs_no_rotation() {
        let f = wall_frame(2.0, 0.0);
        let cam = FrustumCamera::new(f.intrinsics, &f.frames);
        let k = f.intrinsics;
        let b = [k.cx - 5.0, k.cy - 5.0, k.cx + 5.0, k.cy + 5.0];
        assert!(cam.rot_angle(&b).abs() < 1e-5);
        let ex = FrustumExtractor::new(FrustumConfig::default());
        let fr = ex
            .from_frame(&f, &cam, &proposal(b), 0, &mut FrustumScratch::default())
            .unwrap();
        assert_eq!(fr.points.len(), 1024 * 6);
        assert_eq!(fr.valid_points, 100);
        for p in fr.points.chunks_exact(6) {
            assert!((p[2] - 2.0).abs() < 1e-4, "depth along z: {p:?}");
            assert!((0.0..=1.0).contains(&p[3]));
        }
    }

    #[test]
    fn off_centre_boxes_rotate_onto_the_forward_axis() {
        let f = wall_frame(3.0, 0.2);
        let cam = FrustumCamera::new(f.intrinsics, &f.frames);
        let ex = FrustumExtractor::new(FrustumConfig {
            num_point: 256,
            ..Default::default()
        });
        // A small box far to the right: its rotated centroid has x ~ 0.
        let b = [54.0, 20.0, 58.0, 24.0];
        let fr = ex
            .from_frame(&f, &cam, &proposal(b), 3, &mut FrustumScratch::default())
            .unwrap();
        let mean_x: f32 = fr.points.chunks_exact(6).map(|p| p[0]).sum::<f32>() / 256.0;
        assert!(mean_x.abs() < 0.05, "mean x {mean_x}");
        assert!(fr.rot_angle > 0.0, "right of centre turns from x towards z");
        // rotate back recovers the unrotated direction
        let p = Vec3::new(fr.points[0], fr.points[1], fr.points[2]);
        let back = rotate_from_center(p, fr.rot_angle);
        assert!(back.x > 0.0);
        assert!((rotate_to_center(back, fr.rot_angle) - p).length() < 1e-5);
    }

    #[test]
    fn nan_depth_is_dropped_and_an_empty_frustum_is_a_skip() {
        let mut f = wall_frame(2.0, 0.0);
        let cam = FrustumCamera::new(f.intrinsics, &f.frames);
        let ex = FrustumExtractor::new(FrustumConfig::default());
        // Box [10, 10, 20, 20): make its left half NaN, one pixel too far.
        for v in 10..20 {
            for u in 10..15 {
                f.depth_m[v * 64 + u] = f32::NAN;
            }
        }
        f.depth_m[10 * 64 + 15] = 50.0;
        let fr = ex
            .from_frame(
                &f,
                &cam,
                &proposal([10.0, 10.0, 20.0, 20.0]),
                0,
                &mut FrustumScratch::default(),
            )
            .unwrap();
        assert_eq!(fr.valid_points, 49);
        assert!(fr.points.iter().all(|v| v.is_finite()));
        let empty = ex.from_frame(
            &f,
            &cam,
            &proposal([10.0, 10.0, 15.0, 20.0]),
            0,
            &mut FrustumScratch::default(),
        );
        assert_eq!(empty, Err(FrustumSkip::TooFewPoints { found: 0 }));
    }

    #[test]
    fn resampling_is_deterministic_per_seed_and_index() {
        let f = wall_frame(2.0, 0.0);
        let cam = FrustumCamera::new(f.intrinsics, &f.frames);
        let ex = FrustumExtractor::new(FrustumConfig::default());
        let p = proposal([5.0, 5.0, 40.0, 30.0]);
        let mut s = FrustumScratch::default();
        let a = ex.from_frame(&f, &cam, &p, 1, &mut s).unwrap();
        let b = ex.from_frame(&f, &cam, &p, 1, &mut s).unwrap();
        let c = ex.from_frame(&f, &cam, &p, 2, &mut s).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.points, c.points);
    }

    #[test]
    fn dataset_points_and_depth_images_agree() {
        let f = wall_frame(2.5, 0.0);
        let cam = FrustumCamera::new(f.intrinsics, &f.frames);
        // The same wall as a point list in upright depth with pixel coordinates.
        let mut pts = Vec::new();
        for v in 0..48 {
            for u in 0..64 {
                let c = cam.back_project(u as f32, v as f32, 2.5);
                let i = (v * 64 + u) * 3;
                pts.push(DatasetPoint {
                    uv: Vec2::new(u as f32, v as f32),
                    upright_depth: Vec3::new(c.x, c.z, -c.y),
                    rgb: [
                        f.rgb[i] as f32 / 255.0,
                        f.rgb[i + 1] as f32 / 255.0,
                        f.rgb[i + 2] as f32 / 255.0,
                    ],
                });
            }
        }
        let ex = FrustumExtractor::new(FrustumConfig::default());
        let p = proposal([3.5, 7.0, 30.2, 41.0]);
        let mut s = FrustumScratch::default();
        let a = ex.from_frame(&f, &cam, &p, 0, &mut s).unwrap();
        let b = ex.from_points(&pts, &cam, &p, 0, &mut s).unwrap();
        assert_eq!(a.valid_points, b.valid_points);
        for (x, y) in a.points.iter().zip(&b.points) {
            assert!((x - y).abs() < 1e-4);
        }
    }

    #[test]
    fn one_hot_vectors() {
        assert_eq!(one_hot(Some(2), 4), Some(vec![0.0, 0.0, 1.0, 0.0]));
        assert_eq!(one_hot(Some(4), 4), None);
        assert_eq!(one_hot(None, 4), None);
        let _ = FRAC_PI_2;
    }
}
