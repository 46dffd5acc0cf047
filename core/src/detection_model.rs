//! How likely the detector is to see the target at a point, from one camera pose: the
//! model behind negative evidence ("I looked at that table and saw no keys") and behind
//! the expected gain of a view.
//!
//! P(detect) = base rate × f(image size) × f(viewing angle) × f(range) × visible fraction.
//! The image size is the target's apparent area in pixels, fx·fy × area ×
//! cos(incidence)^k / depth² (k = 1.5, see `incidence_exponent`; a detector needs so many
//! pixels, the oracle detector's default is 10); the
//! viewing angle is between the line of sight and the surface normal (a table top seen
//! edge-on hides what lies on it, which the cosine already shrinks, and beyond
//! `max_incidence_deg` nothing is seen); the visible fraction comes from the depth image
//! (a point whose pixel shows something nearer is occluded) or, for planning, is assumed.

use crate::ecs::CameraIntrinsics;
use crate::frames::RigidTransform;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// Parameters of the detection-probability model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionModel {
    /// Area of the target seen face-on, m² (a bunch of keys: a ring and 2-4 blades of
    /// 4.5 × 1.6 cm, about 0.004 m²).
    pub target_area_m2: f32,
    /// Below this apparent area the detector never fires, pixels. The oracle detector's
    /// cut-off is 10 pixels, but the estimate is rough (how the keys lie, the dish's rim,
    /// half a pixel of edge): keys the model put at 5-9 pixels, on a key dish seen from
    /// the nearest pose the chair fits, the oracle counted 10-14. From 6, such a view
    /// still promises a little, so a likely surface there is inspected, not written off.
    pub min_pixels: f32,
    /// At or above this apparent area the size factor is 1, pixels.
    pub full_pixels: f32,
    /// Beyond this range the detector never fires, metres.
    pub max_range_m: f32,
    /// Grazing views beyond this angle from the surface normal see nothing, degrees.
    pub max_incidence_deg: f32,
    /// Detection probability in ideal conditions.
    pub base_rate: f32,
    /// The apparent area goes with cos(incidence) to this power: 1 is pure
    /// foreshortening; more also counts what a rim, the surface's clutter and the
    /// target's own flatness hide at grazing views. The simulator's keys in a key dish
    /// seen at 70-80° from the normal show 12-28 % of their unoccluded pixels (about
    /// cos²); 1.5 stays a little optimistic, so the planner still goes for such views.
    pub incidence_exponent: f32,
    /// A depth pixel nearer than expected by more than this occludes the point, metres.
    pub occlusion_tolerance_m: f32,
}

impl Default for DetectionModel {
    fn default() -> Self {
        Self {
            target_area_m2: 0.004,
            min_pixels: 6.0,
            full_pixels: 30.0,
            max_range_m: 6.0,
            max_incidence_deg: 85.0,
            base_rate: 0.9,
            incidence_exponent: 1.5,
            occlusion_tolerance_m: 0.12,
        }
    }
}

/// A camera as the model needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// Pinhole intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// map_from_optical.
    pub map_from_optical: RigidTransform,
}

impl CameraView {
    /// Camera centre in the map.
    pub fn position(&self) -> Vec3 {
        self.map_from_optical.translation
    }

    /// Projects a map point: pixel (u, v) and depth along the optical axis, if in front.
    pub fn project(&self, p_map: Vec3) -> Option<(Vec2, f32)> {
        let p = self.map_from_optical.inverse().transform_point(p_map);
        if p.z <= 0.05 {
            return None;
        }
        let k = &self.intrinsics;
        Some((
            Vec2::new(k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy),
            p.z,
        ))
    }

    /// Whether a pixel lies inside the image.
    pub fn in_image(&self, uv: Vec2) -> bool {
        uv.x >= 0.0
            && uv.y >= 0.0
            && uv.x < self.intrinsics.width as f32
            && uv.y < self.intrinsics.height as f32
    }
}

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl DetectionModel {
    /// P(detect) of a target at `point` lying on a surface with unit normal `normal`,
    /// seen from `camera`, with `visible` the fraction of it not occluded (0..1).
    /// Zero outside the image.
    pub fn probability(&self, camera: &CameraView, point: Vec3, normal: Vec3, visible: f32) -> f32 {
        let Some((uv, depth)) = camera.project(point) else {
            return 0.0;
        };
        if !camera.in_image(uv) {
            return 0.0;
        }
        self.probability_at(
            depth,
            (camera.position() - point).normalize_or_zero(),
            normal,
            camera.intrinsics.fy,
        ) * visible.clamp(0.0, 1.0)
    }

    /// The same without the image test: `to_camera` is the unit vector from the point to
    /// the camera, `focal_px` the focal length.
    pub fn probability_at(
        &self,
        depth_m: f32,
        to_camera: Vec3,
        normal: Vec3,
        focal_px: f32,
    ) -> f32 {
        if depth_m > self.max_range_m {
            return 0.0;
        }
        let cos = to_camera.dot(normal);
        let cos_max = self.max_incidence_deg.to_radians().cos();
        if cos <= cos_max {
            return 0.0;
        }
        let d = depth_m.max(1e-3);
        let pixels =
            focal_px * focal_px * self.target_area_m2 * cos.powf(self.incidence_exponent) / (d * d);
        let size = smoothstep(self.min_pixels, self.full_pixels, pixels);
        let angle = smoothstep(cos_max, (cos_max + 0.1).min(1.0), cos);
        let range = 1.0 - smoothstep(self.max_range_m * 0.8, self.max_range_m, depth_m);
        self.base_rate * size * angle * range
    }

    /// Fraction of `points` visible in a depth image (row-major metres, NaN invalid):
    /// in the image, and no depth pixel nearer than expected by more than the tolerance.
    /// A NaN or out-of-range pixel counts as visible (nothing was in the way).
    pub fn visible_fraction(&self, camera: &CameraView, depth_m: &[f32], points: &[Vec3]) -> f32 {
        if points.is_empty() {
            return 0.0;
        }
        let w = camera.intrinsics.width as usize;
        let mut seen = 0usize;
        for p in points {
            let Some((uv, z)) = camera.project(*p) else {
                continue;
            };
            if !camera.in_image(uv) {
                continue;
            }
            let d = depth_m
                .get(uv.y as usize * w + uv.x as usize)
                .copied()
                .unwrap_or(f32::NAN);
            if !d.is_finite() || d + self.occlusion_tolerance_m >= z {
                seen += 1;
            }
        }
        seen as f32 / points.len() as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{CameraFrames, CameraMount, Pose2};

    fn camera(pose: Pose2, tilt: f32) -> CameraView {
        CameraView {
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            map_from_optical: CameraFrames::new(pose, &CameraMount::default(), 0.0, tilt)
                .map_from_optical(),
        }
    }

    #[test]
    fn nearer_and_facing_is_likelier() {
        let m = DetectionModel::default();
        let cam = camera(Pose2::new(0.0, 0.0, 0.0), -0.4);
        // Camera at (0.3, 0, 1.2): a table top 0.6 m ahead of it is seen well, one 1.5 m
        // ahead shows the keys too small for the detector.
        let near = m.probability(&cam, Vec3::new(0.9, 0.0, 0.75), Vec3::Z, 1.0);
        let mid = m.probability(&cam, Vec3::new(1.1, 0.0, 0.75), Vec3::Z, 1.0);
        let far = m.probability(&cam, Vec3::new(1.8, 0.0, 0.75), Vec3::Z, 1.0);
        assert!(near > 0.8, "{near}");
        assert!(mid > 0.0 && mid < near, "{mid} {near}");
        assert_eq!(far, 0.0);
        // Behind the camera and outside the image: zero.
        assert_eq!(
            m.probability(&cam, Vec3::new(-2.0, 0.0, 0.7), Vec3::Z, 1.0),
            0.0
        );
        assert_eq!(
            m.probability(&cam, Vec3::new(0.5, 3.0, 0.7), Vec3::Z, 1.0),
            0.0
        );
        // Occluded halves it.
        let half = m.probability(&cam, Vec3::new(0.9, 0.0, 0.75), Vec3::Z, 0.5);
        assert!((half - near * 0.5).abs() < 1e-6);
        // A surface above the camera, seen from below: nothing.
        let above = m.probability(&cam, Vec3::new(0.9, 0.0, 1.8), Vec3::Z, 1.0);
        assert_eq!(above, 0.0);
    }

    #[test]
    fn depth_image_occludes() {
        let m = DetectionModel::default();
        let cam = camera(Pose2::new(0.0, 0.0, 0.0), 0.0);
        let n = 320 * 240;
        let point = Vec3::new(3.0, 0.0, 1.2);
        assert_eq!(m.visible_fraction(&cam, &vec![f32::NAN; n], &[point]), 1.0);
        assert_eq!(m.visible_fraction(&cam, &vec![1.0; n], &[point]), 0.0);
        assert_eq!(m.visible_fraction(&cam, &vec![3.05; n], &[point]), 1.0);
    }
}
