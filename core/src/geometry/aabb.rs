//! Axis-aligned boxes: the form SOOR encodes, and the extent of an oriented box in a frame.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// An axis-aligned box given by its min and max corners, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Smallest x, y, z of the box.
    pub min: Vec3,
    /// Largest x, y, z of the box.
    pub max: Vec3,
}

impl Aabb {
    /// A box from two corners in any order.
    pub fn from_corners(a: Vec3, b: Vec3) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The smallest box holding every point; `None` when there are none.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)));
        Some(Self { min, max })
    }

    /// Full extents along x, y, z.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// The centre point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Volume in cubic metres (0 for a degenerate box).
    pub fn volume(&self) -> f32 {
        let s = self.size().max(Vec3::ZERO);
        s.x * s.y * s.z
    }

    /// The 8 corners; bit 0 of the index picks max x, bit 1 max y, bit 2 max z.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// Intersection volume with another box.
    pub fn intersection_volume(&self, other: &Aabb) -> f32 {
        let s = (self.max.min(other.max) - self.min.max(other.min)).max(Vec3::ZERO);
        s.x * s.y * s.z
    }

    /// Intersection over union of volumes; 0 when either box is empty.
    pub fn iou(&self, other: &Aabb) -> f32 {
        let inter = self.intersection_volume(other);
        let union = self.volume() + other.volume() - inter;
        if union <= 0.0 { 0.0 } else { inter / union }
    }

    /// Distance between centres.
    pub fn center_distance(&self, other: &Aabb) -> f32 {
        self.center().distance(other.center())
    }

    /// Smallest distance between any two points of the boxes; 0 when they touch or overlap.
    pub fn min_distance(&self, other: &Aabb) -> f32 {
        let gap = (other.min - self.max)
            .max(self.min - other.max)
            .max(Vec3::ZERO);
        gap.length()
    }

    /// Largest distance between a corner of one box and a corner of the other.
    ///
    /// Per axis the farthest pair of corners is one box's min against the other's max, so
    /// this is exact without enumerating the 64 pairs.
    pub fn max_corner_distance(&self, other: &Aabb) -> f32 {
        let d = (self.max - other.min)
            .abs()
            .max((other.max - self.min).abs());
        d.length()
    }

    /// True when all coordinates are finite and min <= max on every axis.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min.cmple(self.max).all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_of_separated_boxes() {
        let a = Aabb::from_corners(Vec3::ZERO, Vec3::ONE);
        let b = Aabb::from_corners(Vec3::new(3.0, 0.0, 0.0), Vec3::new(4.0, 1.0, 1.0));
        assert!((a.min_distance(&b) - 2.0).abs() < 1e-6);
        assert!((a.center_distance(&b) - 3.0).abs() < 1e-6);
        // farthest corners: (0,0,0) to (4,1,1)
        assert!((a.max_corner_distance(&b) - 18f32.sqrt()).abs() < 1e-6);
        assert_eq!(a.iou(&b), 0.0);
    }

    #[test]
    fn max_corner_distance_matches_brute_force() {
        let a = Aabb::from_corners(Vec3::new(-1.0, 0.5, 0.0), Vec3::new(0.3, 2.0, 0.7));
        let b = Aabb::from_corners(Vec3::new(0.0, -0.4, 0.2), Vec3::new(2.5, 0.1, 1.9));
        let brute = a
            .corners()
            .iter()
            .flat_map(|p| b.corners().map(|q| p.distance(q)))
            .fold(0.0f32, f32::max);
        assert!((a.max_corner_distance(&b) - brute).abs() < 1e-5);
    }

    #[test]
    fn overlapping_boxes_have_zero_min_distance() {
        let a = Aabb::from_corners(Vec3::ZERO, Vec3::ONE);
        let b = Aabb::from_corners(Vec3::splat(0.5), Vec3::splat(1.5));
        assert_eq!(a.min_distance(&b), 0.0);
        assert!((a.iou(&b) - 0.125 / 1.875).abs() < 1e-6);
    }
}
