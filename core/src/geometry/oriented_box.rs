//! Gravity-aligned oriented boxes: a centre, half-extents and a yaw about the up axis.
//! This is the box SUN RGB-D labels and Frustum PointNet predicts.

use super::{Aabb, convex_polygon_area, convex_polygon_distance, convex_polygon_intersection};
use crate::frames::RigidTransform;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A box that may rotate about z only (gravity-aligned), in metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrientedBox {
    /// Centre of the box.
    pub center: Vec3,
    /// Half of the extent along the box's own x (length), y (width) and z (height) axes.
    pub half_extents: Vec3,
    /// Rotation of the box's x axis from the frame's x axis, counter-clockwise about z.
    pub yaw: f32,
}

impl OrientedBox {
    /// A box from its centre, full size (length, width, height) and yaw.
    pub fn new(center: Vec3, size: Vec3, yaw: f32) -> Self {
        Self {
            center,
            half_extents: size * 0.5,
            yaw,
        }
    }

    /// An unrotated box covering an axis-aligned one.
    pub fn from_aabb(aabb: &Aabb) -> Self {
        Self {
            center: aabb.center(),
            half_extents: aabb.size() * 0.5,
            yaw: 0.0,
        }
    }

    /// Full extents (length, width, height).
    pub fn size(&self) -> Vec3 {
        self.half_extents * 2.0
    }

    /// Volume in cubic metres.
    pub fn volume(&self) -> f32 {
        let s = self.size();
        s.x * s.y * s.z
    }

    /// Unit vectors of the box's own x and y axes in the ground plane.
    pub fn axes_2d(&self) -> (Vec2, Vec2) {
        let (s, c) = self.yaw.sin_cos();
        (Vec2::new(c, s), Vec2::new(-s, c))
    }

    /// The four footprint corners, counter-clockwise.
    pub fn footprint(&self) -> [Vec2; 4] {
        let (ax, ay) = self.axes_2d();
        let c = self.center.truncate();
        let (hx, hy) = (ax * self.half_extents.x, ay * self.half_extents.y);
        [c - hx - hy, c + hx - hy, c + hx + hy, c - hx + hy]
    }

    /// The 8 corners: the footprint at the bottom (0..4), then at the top (4..8).
    pub fn corners(&self) -> [Vec3; 8] {
        let f = self.footprint();
        let (lo, hi) = (
            self.center.z - self.half_extents.z,
            self.center.z + self.half_extents.z,
        );
        std::array::from_fn(|i| f[i % 4].extend(if i < 4 { lo } else { hi }))
    }

    /// Whether a point lies inside or on the box.
    pub fn contains(&self, p: Vec3) -> bool {
        let d = p - self.center;
        let (ax, ay) = self.axes_2d();
        let local = Vec3::new(d.truncate().dot(ax), d.truncate().dot(ay), d.z);
        local.abs().cmple(self.half_extents).all()
    }

    /// The axis-aligned extent of this box in the frame `frame_from_here` maps into.
    ///
    /// `frame_from_here` may rotate arbitrarily; the extent is that of the 8 moved corners.
    pub fn aabb_in(&self, frame_from_here: &RigidTransform) -> Aabb {
        Aabb::from_points(self.corners().map(|c| frame_from_here.transform_point(c)))
            .expect("8 corners")
    }

    /// The axis-aligned extent in this box's own frame.
    pub fn aabb(&self) -> Aabb {
        self.aabb_in(&RigidTransform::IDENTITY)
    }

    /// This box seen from another frame. Valid for transforms that keep z up (rotations
    /// about z only); the yaw turns with the transform.
    pub fn transformed(&self, frame_from_here: &RigidTransform) -> OrientedBox {
        let x_axis =
            frame_from_here.transform_vector(Vec3::new(self.yaw.cos(), self.yaw.sin(), 0.0));
        OrientedBox {
            center: frame_from_here.transform_point(self.center),
            half_extents: self.half_extents,
            yaw: x_axis.y.atan2(x_axis.x),
        }
    }

    /// Vertical overlap length with another box.
    fn z_overlap(&self, other: &OrientedBox) -> f32 {
        let lo = (self.center.z - self.half_extents.z).max(other.center.z - other.half_extents.z);
        let hi = (self.center.z + self.half_extents.z).min(other.center.z + other.half_extents.z);
        (hi - lo).max(0.0)
    }

    /// Volume of the intersection with another gravity-aligned box.
    pub fn intersection_volume(&self, other: &OrientedBox) -> f32 {
        let h = self.z_overlap(other);
        if h <= 0.0 {
            return 0.0;
        }
        convex_polygon_area(&convex_polygon_intersection(
            &self.footprint(),
            &other.footprint(),
        )) * h
    }

    /// Oriented 3D intersection over union (footprint polygon clipping times height overlap).
    pub fn iou(&self, other: &OrientedBox) -> f32 {
        let inter = self.intersection_volume(other);
        let union = self.volume() + other.volume() - inter;
        if union <= 0.0 {
            0.0
        } else {
            (inter / union).clamp(0.0, 1.0)
        }
    }

    /// Distance between centres.
    pub fn center_distance(&self, other: &OrientedBox) -> f32 {
        self.center.distance(other.center)
    }

    /// Smallest distance between the two boxes; 0 when they touch or overlap.
    ///
    /// Both are vertical prisms, so the distance splits exactly into the footprint
    /// distance and the vertical gap: d² = d_xy² + d_z².
    pub fn min_distance(&self, other: &OrientedBox) -> f32 {
        let dz =
            ((self.center.z - other.center.z).abs() - self.half_extents.z - other.half_extents.z)
                .max(0.0);
        let dxy = convex_polygon_distance(&self.footprint(), &other.footprint());
        (dxy * dxy + dz * dz).sqrt()
    }

    /// Largest distance between a corner of this box and a corner of the other.
    pub fn max_corner_distance(&self, other: &OrientedBox) -> f32 {
        let theirs = other.corners();
        self.corners()
            .iter()
            .flat_map(|p| theirs.iter().map(move |q| p.distance(*q)))
            .fold(0.0, f32::max)
    }

    /// True when centre, extents and yaw are finite and the extents are not negative.
    pub fn is_valid(&self) -> bool {
        self.center.is_finite()
            && self.half_extents.is_finite()
            && self.half_extents.cmpge(Vec3::ZERO).all()
            && self.yaw.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f32::consts::PI;

    /// Monte Carlo estimate of the intersection volume: sample the first box uniformly.
    fn brute_force_intersection(
        a: &OrientedBox,
        b: &OrientedBox,
        samples: usize,
        rng: &mut ChaCha8Rng,
    ) -> f32 {
        let (ax, ay) = a.axes_2d();
        let mut inside = 0usize;
        for _ in 0..samples {
            let u: Vec3 = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * a.half_extents;
            let p = a.center + (ax * u.x + ay * u.y).extend(u.z);
            if b.contains(p) {
                inside += 1;
            }
        }
        a.volume() * inside as f32 / samples as f32
    }

    #[test]
    fn iou_with_itself_is_one() {
        let b = OrientedBox::new(Vec3::new(1.0, 2.0, 0.5), Vec3::new(2.0, 1.0, 1.0), 0.7);
        assert!((b.iou(&b) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn disjoint_boxes_have_zero_iou() {
        let a = OrientedBox::new(Vec3::ZERO, Vec3::ONE, 0.3);
        let b = OrientedBox::new(Vec3::new(5.0, 0.0, 0.0), Vec3::ONE, -0.4);
        let c = OrientedBox::new(Vec3::new(0.0, 0.0, 3.0), Vec3::ONE, 0.3);
        assert_eq!(a.iou(&b), 0.0);
        assert_eq!(a.iou(&c), 0.0);
    }

    #[test]
    fn rotated_intersections_match_brute_force_volume() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..40 {
            let a = OrientedBox::new(
                Vec3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(0.0..0.5),
                ),
                Vec3::new(
                    rng.random_range(0.3..2.0),
                    rng.random_range(0.3..2.0),
                    rng.random_range(0.3..1.5),
                ),
                rng.random_range(-PI..PI),
            );
            let b = OrientedBox::new(
                Vec3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(0.0..0.5),
                ),
                Vec3::new(
                    rng.random_range(0.3..2.0),
                    rng.random_range(0.3..2.0),
                    rng.random_range(0.3..1.5),
                ),
                rng.random_range(-PI..PI),
            );
            let exact = a.intersection_volume(&b);
            let estimate = brute_force_intersection(&a, &b, 200_000, &mut rng);
            // Standard error of a Bernoulli fraction at 200k samples is under 0.0012 of the volume.
            assert!(
                (exact - estimate).abs() < 0.006 * a.volume() + 1e-4,
                "exact {exact} vs estimate {estimate}"
            );
        }
    }

    #[test]
    fn rotated_by_45_degrees_against_axis_aligned() {
        // A unit square rotated 45° over another centred unit square: the overlap is the
        // regular octagon of area 2(√2 − 1).
        let a = OrientedBox::new(Vec3::ZERO, Vec3::ONE, 0.0);
        let b = OrientedBox::new(Vec3::ZERO, Vec3::ONE, PI / 4.0);
        let octagon = 2.0 * (2f32.sqrt() - 1.0);
        assert!((a.intersection_volume(&b) - octagon).abs() < 1e-5);
        assert!((a.iou(&b) - octagon / (2.0 - octagon)).abs() < 1e-5);
    }

    #[test]
    fn min_distance_combines_ground_and_height_gaps() {
        let a = OrientedBox::new(Vec3::ZERO, Vec3::ONE, 0.0);
        let b = OrientedBox::new(Vec3::new(4.0, 0.0, 5.0), Vec3::ONE, 0.0);
        // ground gap 3, vertical gap 4
        assert!((a.min_distance(&b) - 5.0).abs() < 1e-5);
        let overlapping = OrientedBox::new(Vec3::new(0.5, 0.5, 0.0), Vec3::ONE, 1.0);
        assert_eq!(a.min_distance(&overlapping), 0.0);
    }

    #[test]
    fn aabb_in_rotated_frame_grows() {
        let b = OrientedBox::new(Vec3::ZERO, Vec3::new(2.0, 2.0, 1.0), PI / 4.0);
        let e = b.aabb();
        assert!((e.size().x - 2.0 * 2f32.sqrt()).abs() < 1e-5);
        assert!((e.size().z - 1.0).abs() < 1e-6);
    }

    #[test]
    fn transformed_turns_yaw() {
        let b = OrientedBox::new(Vec3::new(1.0, 0.0, 0.0), Vec3::ONE, 0.2);
        let t = RigidTransform::from_yaw_translation(PI / 2.0, Vec3::new(0.0, 0.0, 1.0));
        let moved = b.transformed(&t);
        assert!((moved.yaw - (0.2 + PI / 2.0)).abs() < 1e-5);
        assert!(moved.center.distance(Vec3::new(0.0, 1.0, 1.0)) < 1e-5);
        assert!((moved.iou(&b.transformed(&t)) - 1.0).abs() < 1e-5);
    }
}
