//! Frustum PointNet v1 output decoding: from the network's segmentation logits, T-Net
//! centre offset and box-head vector to an amodal, gravity-aligned 3D box in the upright
//! depth frame, then in the map.
//!
//! - centre = mask centroid + T-Net offset + box-net residual, in the rotated frustum
//!   frame (upright camera axes). The mask is `logit[1] > logit[0]`; an empty mask falls
//!   back to the centroid of all points (the training code does the same);
//! - heading: argmax over `num_heading_bin` bins, `angle = h·2π/NH + residual·π/NH`;
//! - size: argmax over the size clusters (one per class), `size = mean·(1 + residual)`;
//! - rotate back by `-rot_angle`, so yaw (upright depth, counter-clockwise about up)
//!   `= angle - rot_angle`.
//!
//! Box-head layout: `3 + 2·NH + 4·NS` values: centre residual (3), heading scores (NH),
//! heading residuals (NH, normalised by π/NH), size scores (NS), size residuals (3·NS,
//! normalised by the cluster's mean size).

use crate::error::PerceptionError;
use crate::frustum::{POINT_CHANNELS, rotate_from_center};
use garvey_core::frames::{CameraFrames, upright_camera_to_upright_depth};
use garvey_core::geometry::OrientedBox;
use glam::Vec3;
use std::f32::consts::PI;

/// The shape of the box head and the size clusters it refers to.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxHeadLayout {
    /// Heading bins (12 for Frustum PointNets).
    pub num_heading_bin: usize,
    /// Mean full size (length, width, height) per size cluster, metres.
    pub mean_sizes: Vec<Vec3>,
}

impl BoxHeadLayout {
    /// Values per box-head row: `3 + 2·NH + 4·NS`.
    pub fn len(&self) -> usize {
        3 + 2 * self.num_heading_bin + 4 * self.mean_sizes.len()
    }

    /// True when there are no size clusters (a layout that decodes nothing).
    pub fn is_empty(&self) -> bool {
        self.mean_sizes.is_empty()
    }
}

/// One frustum's raw network outputs.
#[derive(Debug, Clone, Copy)]
pub struct FrustumNetRow<'a> {
    /// The frustum's input points, `N * 6` (rotated xyz, rgb).
    pub points: &'a [f32],
    /// Segmentation logits, `N * 2` (background, object).
    pub seg_logits: &'a [f32],
    /// Stage-1 T-Net centre offset from the mask centroid.
    pub center_offset: [f32; 3],
    /// Box-head vector, [`BoxHeadLayout::len`] values.
    pub box_params: &'a [f32],
}

/// A decoded 3D box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedBox {
    /// The box in the upright depth frame of the camera (x right, y forward, z up).
    pub upright_depth: OrientedBox,
    /// Fraction of the frustum points segmented as the object.
    pub mask_fraction: f32,
    /// Probability-like confidence of the chosen heading bin (softmax).
    pub heading_confidence: f32,
    /// Softmax confidence of the chosen size cluster.
    pub size_confidence: f32,
}

impl DecodedBox {
    /// The box in the map frame.
    pub fn in_map(&self, frames: &CameraFrames) -> OrientedBox {
        self.upright_depth
            .transformed(&frames.map_from_upright_depth())
    }

    /// The box in the upright camera frame: centre in (x right, y down, z forward); the
    /// yaw stays the upright-depth yaw (the same angle measured from x towards z).
    pub fn upright_camera_center(&self) -> Vec3 {
        garvey_core::frames::upright_depth_to_upright_camera(self.upright_depth.center)
    }
}

fn argmax_softmax(v: &[f32]) -> (usize, f32) {
    let (mut best, mut max) = (0, f32::NEG_INFINITY);
    for (i, x) in v.iter().enumerate() {
        if *x > max {
            best = i;
            max = *x;
        }
    }
    let denom: f32 = v.iter().map(|x| (x - max).exp()).sum();
    (best, 1.0 / denom)
}

/// Decodes one frustum; errors name the malformed output, `Ok(None)` means the outputs
/// were not finite (never a NaN box).
pub fn decode_box(
    row: &FrustumNetRow<'_>,
    layout: &BoxHeadLayout,
    rot_angle: f32,
) -> Result<Option<DecodedBox>, PerceptionError> {
    let n = row.points.len() / POINT_CHANNELS;
    if n == 0 || !row.points.len().is_multiple_of(POINT_CHANNELS) {
        return Err(PerceptionError::ModelOutput {
            name: "points".into(),
            message: format!(
                "{} values is not a multiple of {POINT_CHANNELS}",
                row.points.len()
            ),
        });
    }
    if row.seg_logits.len() != 2 * n {
        return Err(PerceptionError::ModelOutput {
            name: "seg_logits".into(),
            message: format!(
                "expected {} values (N = {n} x 2), got {}",
                2 * n,
                row.seg_logits.len()
            ),
        });
    }
    if row.box_params.len() != layout.len() || layout.is_empty() || layout.num_heading_bin == 0 {
        return Err(PerceptionError::ModelOutput {
            name: "box_params".into(),
            message: format!(
                "expected {} values (3 + 2x{} heading + 4x{} size), got {}",
                layout.len(),
                layout.num_heading_bin,
                layout.mean_sizes.len(),
                row.box_params.len()
            ),
        });
    }
    let (mut sum, mut count, mut all) = (Vec3::ZERO, 0usize, Vec3::ZERO);
    for (p, l) in row
        .points
        .chunks_exact(POINT_CHANNELS)
        .zip(row.seg_logits.chunks_exact(2))
    {
        let xyz = Vec3::new(p[0], p[1], p[2]);
        all += xyz;
        if l[1] > l[0] {
            sum += xyz;
            count += 1;
        }
    }
    let centroid = if count > 0 {
        sum / count as f32
    } else {
        all / n as f32
    };
    let b = row.box_params;
    let nh = layout.num_heading_bin;
    let ns = layout.mean_sizes.len();
    let center_rot = centroid + Vec3::from(row.center_offset) + Vec3::new(b[0], b[1], b[2]);
    let (h, heading_confidence) = argmax_softmax(&b[3..3 + nh]);
    let angle = h as f32 * 2.0 * PI / nh as f32 + b[3 + nh + h] * PI / nh as f32;
    let size_scores = &b[3 + 2 * nh..3 + 2 * nh + ns];
    let (s, size_confidence) = argmax_softmax(size_scores);
    let r = 3 + 2 * nh + ns + 3 * s;
    let mean = layout.mean_sizes[s];
    let size = (mean * (Vec3::ONE + Vec3::new(b[r], b[r + 1], b[r + 2]))).max(Vec3::splat(0.02));
    let center_cam = rotate_from_center(center_rot, rot_angle);
    let mut yaw = angle - rot_angle;
    // Wrap to (-pi, pi] so equal boxes compare equal.
    yaw = (yaw + PI).rem_euclid(2.0 * PI) - PI;
    let bbox = OrientedBox::new(upright_camera_to_upright_depth(center_cam), size, yaw);
    if !bbox.is_valid() || !heading_confidence.is_finite() || !size_confidence.is_finite() {
        return Ok(None);
    }
    Ok(Some(DecodedBox {
        upright_depth: bbox,
        mask_fraction: count as f32 / n as f32,
        heading_confidence,
        size_confidence,
    }))
}

/// The inverse used by training targets and tests: the heading bin and normalised residual
/// of an angle (any value; wrapped to 0..2π), as Frustum PointNets' `angle2class`.
pub fn angle_to_bin(angle: f32, num_heading_bin: usize) -> (usize, f32) {
    let per = 2.0 * PI / num_heading_bin as f32;
    let a = angle.rem_euclid(2.0 * PI);
    let shifted = (a + per / 2.0).rem_euclid(2.0 * PI);
    let bin = ((shifted / per) as usize).min(num_heading_bin - 1);
    let residual = shifted - (bin as f32 * per + per / 2.0);
    (bin, residual / (PI / num_heading_bin as f32))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frustum::rotate_to_center;
    use garvey_core::frames::{CameraMount, Pose2, upright_depth_to_upright_camera};

    fn layout() -> BoxHeadLayout {
        BoxHeadLayout {
            num_heading_bin: 12,
            mean_sizes: vec![Vec3::new(2.0, 1.6, 0.9), Vec3::new(0.6, 0.55, 0.8)],
        }
    }

    /// Builds the network outputs that a perfect model would give for `truth` (upright
    /// depth), seen through a frustum with `rot_angle`; the points are the box's corners.
    fn perfect_outputs(
        truth: &OrientedBox,
        rot_angle: f32,
        cluster: usize,
    ) -> (Vec<f32>, Vec<f32>, [f32; 3], Vec<f32>) {
        let l = layout();
        let mut points = Vec::new();
        for c in truth.corners() {
            let p = rotate_to_center(upright_depth_to_upright_camera(c), rot_angle);
            points.extend_from_slice(&[p.x, p.y, p.z, 0.5, 0.5, 0.5]);
        }
        // Two background points far away.
        points.extend_from_slice(&[9.0, 9.0, 9.0, 0.0, 0.0, 0.0, -9.0, 9.0, 9.0, 0.0, 0.0, 0.0]);
        let mut seg = Vec::new();
        for i in 0..10 {
            seg.extend_from_slice(if i < 8 { &[0.0, 1.0] } else { &[1.0, 0.0] });
        }
        let centroid = rotate_to_center(upright_depth_to_upright_camera(truth.center), rot_angle);
        let offset = [0.1, -0.2, 0.3];
        let mut b = vec![0.0; l.len()];
        b[0] = -0.1;
        b[1] = 0.2;
        b[2] = -0.3;
        let _ = centroid;
        let (bin, res) = angle_to_bin(truth.yaw + rot_angle, 12);
        b[3 + bin] = 5.0;
        b[3 + 12 + bin] = res;
        b[3 + 24 + cluster] = 5.0;
        let mean = l.mean_sizes[cluster];
        let rel = truth.size() / mean - Vec3::ONE;
        let r = 3 + 24 + 2 + 3 * cluster;
        b[r..r + 3].copy_from_slice(&[rel.x, rel.y, rel.z]);
        (points, seg, offset, b)
    }

    #[test]
    fn perfect_outputs_decode_to_the_true_box_at_any_frustum_angle() {
        for (rot, yaw) in [(0.0, 0.3), (-0.7, 2.9), (0.9, -1.2), (0.2, 3.1)] {
            let truth = OrientedBox::new(Vec3::new(0.8, 3.0, -0.5), Vec3::new(1.9, 1.5, 1.0), yaw);
            let (pts, seg, off, b) = perfect_outputs(&truth, rot, 0);
            let row = FrustumNetRow {
                points: &pts,
                seg_logits: &seg,
                center_offset: off,
                box_params: &b,
            };
            let d = decode_box(&row, &layout(), rot).unwrap().unwrap();
            assert!(
                (d.upright_depth.iou(&truth) - 1.0).abs() < 1e-3,
                "rot {rot} yaw {yaw}: {:?} vs {truth:?}",
                d.upright_depth
            );
            assert!((d.mask_fraction - 0.8).abs() < 1e-6);
        }
    }

    #[test]
    fn angle_bins_round_trip() {
        for a in [0.0f32, 0.1, 0.26, 1.0, 3.0, 6.2, -0.3, 7.0] {
            let (bin, res) = angle_to_bin(a, 12);
            let back = bin as f32 * 2.0 * PI / 12.0 + res * PI / 12.0;
            let d = (back - a).rem_euclid(2.0 * PI);
            assert!(d < 1e-4 || (2.0 * PI - d) < 1e-4, "{a} -> {bin} {res}");
            assert!(res.abs() <= 1.0 + 1e-5);
        }
    }

    #[test]
    fn malformed_outputs_are_errors_and_nan_outputs_are_no_box() {
        let truth = OrientedBox::new(Vec3::new(0.0, 2.0, 0.0), Vec3::ONE, 0.0);
        let (pts, seg, off, mut b) = perfect_outputs(&truth, 0.0, 1);
        let short = FrustumNetRow {
            points: &pts,
            seg_logits: &seg[..4],
            center_offset: off,
            box_params: &b,
        };
        assert!(
            decode_box(&short, &layout(), 0.0)
                .unwrap_err()
                .to_string()
                .contains("seg_logits")
        );
        let bad = FrustumNetRow {
            points: &pts,
            seg_logits: &seg,
            center_offset: off,
            box_params: &b[..10],
        };
        assert!(
            decode_box(&bad, &layout(), 0.0)
                .unwrap_err()
                .to_string()
                .contains("box_params")
        );
        b[0] = f32::NAN;
        let nan = FrustumNetRow {
            points: &pts,
            seg_logits: &seg,
            center_offset: off,
            box_params: &b,
        };
        assert_eq!(decode_box(&nan, &layout(), 0.0).unwrap(), None);
    }

    #[test]
    fn empty_mask_falls_back_to_all_points_and_map_frame_moves_the_box() {
        let truth = OrientedBox::new(Vec3::new(0.0, 2.0, 0.0), Vec3::ONE, 0.0);
        let (pts, _, off, b) = perfect_outputs(&truth, 0.0, 1);
        let seg = [1.0, 0.0].repeat(10);
        let row = FrustumNetRow {
            points: &pts,
            seg_logits: &seg,
            center_offset: off,
            box_params: &b,
        };
        let d = decode_box(&row, &layout(), 0.0).unwrap().unwrap();
        assert_eq!(d.mask_fraction, 0.0);
        let frames =
            CameraFrames::new(Pose2::new(1.0, 0.0, 0.0), &CameraMount::default(), 0.0, 0.0);
        // Robot faces +x: upright depth forward (y) is map +x.
        let m = d.in_map(&frames);
        let expected = frames
            .map_from_upright_depth()
            .transform_point(d.upright_depth.center);
        assert!(m.center.distance(expected) < 1e-5);
        assert!(m.center.x > 1.0);
    }
}
