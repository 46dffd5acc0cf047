//! Coordinate frames and the rigid transforms between them.
//!
//! Conventions (REP-103/105, SUN RGB-D):
//! - **map**, **base_link**, **camera_link**: x forward, y left, z up.
//! - **camera optical**: x right, y down, z forward (pinhole projection frame).
//! - **upright depth** (SUN RGB-D): gravity-aligned at the camera, x right, y forward
//!   (the camera's heading projected onto the ground), z up.
//! - **upright camera**: the same axes as upright depth, reordered to x right, y down,
//!   z forward: (x, y, z) -> (x, -z, y).
//! - **depth camera** (SUN RGB-D, before Rtilt): x right, y along the optical axis, z up
//!   of the camera body; `Rtilt` rotates it into upright depth.
//!
//! The pan-tilt unit turns the camera about base_link's z (pan, positive = left) and then
//! about its own y (tilt, positive = looking up). Every conversion in garvey lives here so
//! that one set of round-trip tests covers them.

use glam::{Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_PI_2;

/// A rotation followed by a translation: `p' = rotation * p + translation`.
///
/// Named `a_from_b`, a transform maps points given in frame b into frame a.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidTransform {
    /// Rotation part (unit quaternion).
    pub rotation: Quat,
    /// Translation part, in metres.
    pub translation: Vec3,
}

impl Default for RigidTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl RigidTransform {
    /// The transform that changes nothing.
    pub const IDENTITY: Self = Self {
        rotation: Quat::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// From a rotation and a translation.
    pub fn new(rotation: Quat, translation: Vec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A turn of `yaw` radians about z, then a translation.
    pub fn from_yaw_translation(yaw: f32, translation: Vec3) -> Self {
        Self {
            rotation: Quat::from_rotation_z(yaw),
            translation,
        }
    }

    /// From a rotation matrix whose columns are the moved frame's axes, and a translation.
    pub fn from_axes(x: Vec3, y: Vec3, z: Vec3, translation: Vec3) -> Self {
        Self {
            rotation: Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize(),
            translation,
        }
    }

    /// Maps a point.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }

    /// Maps a direction (rotation only).
    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation * v
    }

    /// The transform that undoes this one.
    pub fn inverse(&self) -> Self {
        let r = self.rotation.inverse();
        Self {
            rotation: r,
            translation: -(r * self.translation),
        }
    }

    /// `self * other`: first `other`, then `self` (a_from_b * b_from_c = a_from_c).
    pub fn then_from(&self, other: &RigidTransform) -> Self {
        Self {
            rotation: (self.rotation * other.rotation).normalize(),
            translation: self.transform_point(other.translation),
        }
    }

    /// The rotation as a 3x3 matrix.
    pub fn matrix(&self) -> Mat3 {
        Mat3::from_quat(self.rotation)
    }

    /// Heading of this frame's x axis in the parent's ground plane, radians.
    pub fn yaw(&self) -> f32 {
        let x = self.transform_vector(Vec3::X);
        x.y.atan2(x.x)
    }
}

impl std::ops::Mul for RigidTransform {
    type Output = RigidTransform;
    fn mul(self, rhs: RigidTransform) -> RigidTransform {
        self.then_from(&rhs)
    }
}

/// Upright depth (x right, y forward, z up) to upright camera (x right, y down, z forward).
pub fn upright_depth_to_upright_camera(p: Vec3) -> Vec3 {
    Vec3::new(p.x, -p.z, p.y)
}

/// Upright camera back to upright depth.
pub fn upright_camera_to_upright_depth(p: Vec3) -> Vec3 {
    Vec3::new(p.x, p.z, -p.y)
}

/// Camera optical (x right, y down, z forward) to camera_link (x forward, y left, z up).
pub fn optical_to_camera_link(p: Vec3) -> Vec3 {
    Vec3::new(p.z, -p.x, -p.y)
}

/// camera_link back to camera optical.
pub fn camera_link_to_optical(p: Vec3) -> Vec3 {
    Vec3::new(-p.y, -p.z, p.x)
}

/// Camera optical to SUN RGB-D's depth camera frame (x right, y forward, z up), before Rtilt.
pub fn optical_to_depth_camera(p: Vec3) -> Vec3 {
    Vec3::new(p.x, p.z, -p.y)
}

/// SUN RGB-D's depth camera frame back to camera optical.
pub fn depth_camera_to_optical(p: Vec3) -> Vec3 {
    Vec3::new(p.x, -p.z, p.y)
}

/// A planar robot pose in the map: position of base_link and heading.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x in the map, metres.
    pub x: f32,
    /// y in the map, metres.
    pub y: f32,
    /// Heading of base_link's x axis, radians, counter-clockwise from map x.
    pub yaw: f32,
}

impl Pose2 {
    /// A pose from its parts.
    pub fn new(x: f32, y: f32, yaw: f32) -> Self {
        Self { x, y, yaw }
    }

    /// map_from_base_link.
    pub fn to_transform(&self) -> RigidTransform {
        RigidTransform::from_yaw_translation(self.yaw, Vec3::new(self.x, self.y, 0.0))
    }

    /// True when all three numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }
}

/// Where the pan-tilt unit holds the camera on the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraMount {
    /// Position of the pan-tilt centre in base_link, metres (about 1.2 m high on the wheelchair).
    pub position: Vec3,
}

impl Default for CameraMount {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.3, 0.0, 1.2),
        }
    }
}

impl CameraMount {
    /// base_link_from_camera_link at the given pan and tilt (radians).
    pub fn base_from_camera_link(&self, pan_rad: f32, tilt_rad: f32) -> RigidTransform {
        // Rotation about y by -tilt tips the x axis upwards for a positive tilt.
        RigidTransform::new(
            Quat::from_rotation_z(pan_rad) * Quat::from_rotation_y(-tilt_rad),
            self.position,
        )
    }
}

/// All frames of one camera pose, computed once per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFrames {
    /// map_from_base_link.
    pub map_from_base: RigidTransform,
    /// map_from_camera_link.
    pub map_from_camera_link: RigidTransform,
}

impl CameraFrames {
    /// Frames of a camera on `mount` at `pan`/`tilt` on a robot at `pose`.
    pub fn new(pose: Pose2, mount: &CameraMount, pan_rad: f32, tilt_rad: f32) -> Self {
        let map_from_base = pose.to_transform();
        Self {
            map_from_base,
            map_from_camera_link: map_from_base * mount.base_from_camera_link(pan_rad, tilt_rad),
        }
    }

    /// From a camera_link pose in the map directly (e.g. from TF on the real robot).
    pub fn from_camera_link(
        map_from_base: RigidTransform,
        map_from_camera_link: RigidTransform,
    ) -> Self {
        Self {
            map_from_base,
            map_from_camera_link,
        }
    }

    /// map_from_optical.
    pub fn map_from_optical(&self) -> RigidTransform {
        // Columns: optical x (right) = -link y, optical y (down) = -link z, optical z = link x.
        self.map_from_camera_link
            * RigidTransform::from_axes(-Vec3::Y, -Vec3::Z, Vec3::X, Vec3::ZERO)
    }

    /// map_from_upright_depth: gravity-aligned at the camera, y along the camera heading.
    pub fn map_from_upright_depth(&self) -> RigidTransform {
        let heading = self.map_from_camera_link.yaw();
        RigidTransform::from_yaw_translation(
            heading - FRAC_PI_2,
            self.map_from_camera_link.translation,
        )
    }

    /// SUN RGB-D's `Rtilt`: rotates depth-camera coordinates into upright depth.
    pub fn rtilt(&self) -> Mat3 {
        let upright_from_optical =
            self.map_from_upright_depth().inverse() * self.map_from_optical();
        // depth camera axes in optical terms: x = optical x, y = optical z, z = -optical y.
        let optical_from_depth_cam = Mat3::from_cols(Vec3::X, Vec3::Z, -Vec3::Y);
        upright_from_optical.matrix() * optical_from_depth_cam
    }
}

/// Wraps an angle to -π..π.
pub fn wrap_angle(a: f32) -> f32 {
    let t = (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU);
    t - std::f32::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vec3> {
        (-50.0f32..50.0, -50.0f32..50.0, -50.0f32..50.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    fn transform() -> impl Strategy<Value = RigidTransform> {
        (vec3(), -3.2f32..3.2, -1.5f32..1.5, -3.2f32..3.2).prop_map(|(t, a, b, c)| {
            RigidTransform::new(Quat::from_euler(glam::EulerRot::ZYX, a, b, c), t)
        })
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        a.distance(b) <= 1e-3 * (1.0 + a.length().max(b.length()))
    }

    proptest! {
        #[test]
        fn rigid_inverse_round_trip(t in transform(), p in vec3()) {
            prop_assert!(close(t.inverse().transform_point(t.transform_point(p)), p));
        }

        #[test]
        fn composition_matches_sequential_application(a in transform(), b in transform(), p in vec3()) {
            prop_assert!(close((a * b).transform_point(p), a.transform_point(b.transform_point(p))));
        }

        #[test]
        fn axis_permutations_round_trip(p in vec3()) {
            prop_assert_eq!(upright_camera_to_upright_depth(upright_depth_to_upright_camera(p)), p);
            prop_assert_eq!(camera_link_to_optical(optical_to_camera_link(p)), p);
            prop_assert_eq!(depth_camera_to_optical(optical_to_depth_camera(p)), p);
        }

        #[test]
        fn camera_frames_round_trip(x in -20.0f32..20.0, y in -20.0f32..20.0, yaw in -3.2f32..3.2,
                                    pan in -2.5f32..2.5, tilt in -0.7f32..0.7, p in vec3()) {
            let f = CameraFrames::new(Pose2::new(x, y, yaw), &CameraMount::default(), pan, tilt);
            // map -> optical -> map
            let opt = f.map_from_optical();
            prop_assert!(close(opt.transform_point(opt.inverse().transform_point(p)), p));
            // map -> upright depth -> upright camera -> upright depth -> map
            let up = f.map_from_upright_depth();
            let q = upright_depth_to_upright_camera(up.inverse().transform_point(p));
            prop_assert!(close(up.transform_point(upright_camera_to_upright_depth(q)), p));
            // optical -> depth camera -> Rtilt -> upright agrees with the direct path
            let p_opt = opt.inverse().transform_point(p);
            let via_rtilt = f.rtilt() * optical_to_depth_camera(p_opt);
            prop_assert!(close(via_rtilt, up.inverse().transform_point(p)));
        }
    }

    #[test]
    fn level_camera_looks_along_heading() {
        let f = CameraFrames::new(
            Pose2::new(1.0, 2.0, FRAC_PI_2),
            &CameraMount::default(),
            0.0,
            0.0,
        );
        // optical z (forward) is map +y when the robot faces +y
        let fwd = f.map_from_optical().transform_vector(Vec3::Z);
        assert!(fwd.distance(Vec3::Y) < 1e-5);
        // a level camera has Rtilt = identity
        assert!(f.rtilt().abs_diff_eq(Mat3::IDENTITY, 1e-5));
        // the camera sits 1.2 m up, 0.3 m ahead of base_link
        assert!(
            f.map_from_camera_link
                .translation
                .distance(Vec3::new(1.0, 2.3, 1.2))
                < 1e-5
        );
    }

    #[test]
    fn tilt_up_raises_the_optical_axis() {
        let f = CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, 0.3);
        let fwd = f.map_from_optical().transform_vector(Vec3::Z);
        assert!((fwd.z - 0.3f32.sin()).abs() < 1e-5);
        let left = CameraFrames::new(Pose2::default(), &CameraMount::default(), FRAC_PI_2, 0.0);
        assert!(
            left.map_from_optical()
                .transform_vector(Vec3::Z)
                .distance(Vec3::Y)
                < 1e-5
        );
    }
}
