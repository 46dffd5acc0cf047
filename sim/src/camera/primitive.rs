//! The primitives the ray caster intersects: cuboids and upright-or-tilted cylinders, each
//! stored with its local_from_map rotation so a ray is moved into the shape's own frame
//! once and tested there. Plain `Copy` data, no allocation in the hot path.

use crate::world::{Part, PartShape};
use garvey_core::frames::RigidTransform;
use glam::{Mat3A, Vec3, Vec3A};

/// Rays start hits only beyond this distance (along the unnormalised ray parameter), so a
/// surface the ray starts on is not hit again.
pub(crate) const T_EPSILON: f32 = 1e-4;

/// A shape in the map frame, ready for ray tests.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Primitive {
    /// local_from_map rotation (the transpose of the part's rotation).
    pub local_from_map: Mat3A,
    /// Centre of the shape in the map.
    pub center: Vec3A,
    /// Cuboid: half-extents. Cylinder: (radius, radius, half-height).
    pub half: Vec3A,
    /// Which shape.
    pub is_cylinder: bool,
}

impl Primitive {
    /// From a part of an object.
    pub fn from_part(part: &Part) -> Self {
        let (half, is_cylinder) = match part.shape {
            PartShape::Cuboid { half_extents } => (half_extents, false),
            PartShape::Cylinder {
                radius,
                half_height,
            } => (Vec3::new(radius, radius, half_height), true),
        };
        Self::new(&part.pose, half, is_cylinder)
    }

    /// A cuboid or cylinder at `map_from_local`.
    pub fn new(map_from_local: &RigidTransform, half: Vec3, is_cylinder: bool) -> Self {
        Self {
            local_from_map: Mat3A::from_quat(map_from_local.rotation.inverse()),
            center: map_from_local.translation.into(),
            half: half.abs().into(),
            is_cylinder,
        }
    }

    /// The map-frame axis-aligned bounds (min, max).
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        // |R| * h is the exact half-size of a rotated box; it bounds the cylinder too.
        let map_from_local = self.local_from_map.transpose();
        let abs = Mat3A::from_cols(
            map_from_local.x_axis.abs(),
            map_from_local.y_axis.abs(),
            map_from_local.z_axis.abs(),
        );
        let e = abs * self.half;
        (self.center - e, self.center + e)
    }

    /// The entry distance of the ray `o + t d` (t > [`T_EPSILON`]) if it hits before `t_max`.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3A, d: Vec3A, t_max: f32) -> Option<f32> {
        let lo = self.local_from_map * (o - self.center);
        let ld = self.local_from_map * d;
        let h = self.half;
        if !self.is_cylinder {
            let inv = ld.recip();
            let t1 = (-h - lo) * inv;
            let t2 = (h - lo) * inv;
            let t_near = t1.min(t2).max_element();
            let t_far = t1.max(t2).min_element();
            return (t_near <= t_far && t_near > T_EPSILON && t_near < t_max).then_some(t_near);
        }
        // A cylinder is the intersection of an infinite round tube and a z slab.
        let a = ld.x * ld.x + ld.y * ld.y;
        let b = lo.x * ld.x + lo.y * ld.y;
        let c = lo.x * lo.x + lo.y * lo.y - h.x * h.x;
        let (mut t_near, mut t_far) = if a > 1e-12 {
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let s = disc.sqrt();
            ((-b - s) / a, (-b + s) / a)
        } else if c <= 0.0 {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            return None;
        };
        if ld.z.abs() > 1e-12 {
            let inv = 1.0 / ld.z;
            let z1 = (-h.z - lo.z) * inv;
            let z2 = (h.z - lo.z) * inv;
            t_near = t_near.max(z1.min(z2));
            t_far = t_far.min(z1.max(z2));
        } else if lo.z.abs() > h.z {
            return None;
        }
        (t_near <= t_far && t_near > T_EPSILON && t_near < t_max).then_some(t_near)
    }

    /// The point in the shape's own frame, and the outward normal there in the map frame.
    pub fn local_point_and_normal(&self, p_map: Vec3A) -> (Vec3A, Vec3A) {
        let lp = self.local_from_map * (p_map - self.center);
        let h = self.half.max(Vec3A::splat(1e-6));
        let n_local = if self.is_cylinder {
            let radial = (lp.x * lp.x + lp.y * lp.y).sqrt() / h.x;
            if (lp.z.abs() / h.z) > radial {
                Vec3A::new(0.0, 0.0, lp.z.signum())
            } else {
                Vec3A::new(lp.x, lp.y, 0.0).normalize_or(Vec3A::X)
            }
        } else {
            let r = (lp / h).abs();
            if r.x >= r.y && r.x >= r.z {
                Vec3A::new(lp.x.signum(), 0.0, 0.0)
            } else if r.y >= r.z {
                Vec3A::new(0.0, lp.y.signum(), 0.0)
            } else {
                Vec3A::new(0.0, 0.0, lp.z.signum())
            }
        };
        (lp, self.local_from_map.transpose() * n_local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn cuboid_and_cylinder_hits() {
        let cube = Primitive::new(
            &RigidTransform::new(Quat::from_rotation_z(0.5), Vec3::new(5.0, 0.0, 1.0)),
            Vec3::splat(0.5),
            false,
        );
        // Ray along +x at the centre height: a turned cube still presents its nearest face
        // at 5 - 0.5 / cos(0.5) ... only for the face normal; check via bounds instead.
        let t = cube
            .intersect(Vec3A::new(0.0, 0.0, 1.0), Vec3A::X, 100.0)
            .unwrap();
        let expected = 5.0 - 0.5 / 0.5f32.cos();
        assert!((t - expected).abs() < 1e-4, "{t} vs {expected}");
        let cyl = Primitive::new(
            &RigidTransform::from_yaw_translation(0.0, Vec3::new(0.0, 3.0, 0.5)),
            Vec3::new(0.25, 0.25, 0.5),
            true,
        );
        let t = cyl
            .intersect(Vec3A::new(0.0, 0.0, 0.5), Vec3A::Y, 100.0)
            .unwrap();
        assert!((t - 2.75).abs() < 1e-5);
        // From above onto the cap.
        let t = cyl
            .intersect(Vec3A::new(0.0, 3.0, 2.0), -Vec3A::Z, 100.0)
            .unwrap();
        assert!((t - 1.0).abs() < 1e-5);
        let (_, n) = cyl.local_point_and_normal(Vec3A::new(0.0, 3.0, 1.0));
        assert!((n - Vec3A::Z).length() < 1e-5);
        // Misses.
        assert!(
            cyl.intersect(Vec3A::new(1.0, 0.0, 0.5), Vec3A::Y, 100.0)
                .is_none()
        );
        assert!(
            cyl.intersect(Vec3A::new(0.0, 0.0, 0.5), Vec3A::Y, 2.0)
                .is_none()
        );
    }
}
