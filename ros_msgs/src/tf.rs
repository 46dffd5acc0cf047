//! The latest transform of every frame to its parent, from `/tf`, and lookups along the
//! chain, in 2D (x, y, yaw). AMCL publishes `map -> odom`, the base driver `odom ->
//! base_link`; the pose in the map is the two composed, and it jumps when AMCL corrects.

use crate::msgs::TFMessage;
use garvey_core::frames::Pose2;
use std::collections::HashMap;

/// Frames above this many links are not followed (a loop in a broken TF tree).
const MAX_DEPTH: usize = 16;

/// Each child frame's latest parent and pose in it.
#[derive(Debug, Clone, Default)]
pub struct TfTree {
    parents: HashMap<String, (String, Pose2)>,
}

/// Frame names as TF writes them, with or without a leading slash.
fn frame(name: &str) -> &str {
    name.trim_start_matches('/')
}

/// `a` then `b`: the pose `b` (given in frame A's child) in A's parent.
fn compose(a: Pose2, b: Pose2) -> Pose2 {
    let (s, c) = a.yaw.sin_cos();
    let yaw = (a.yaw + b.yaw + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
        - std::f32::consts::PI;
    Pose2::new(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, yaw)
}

impl TfTree {
    /// Records `child`'s pose in `parent`; a non-finite pose is dropped (`false`).
    pub fn insert(&mut self, parent: &str, child: &str, pose: Pose2) -> bool {
        if !pose.is_finite() || frame(parent) == frame(child) {
            return false;
        }
        self.parents
            .insert(frame(child).to_string(), (frame(parent).to_string(), pose));
        true
    }

    /// Records every transform of a `/tf` message; returns how many were dropped.
    pub fn insert_message(&mut self, tf: &TFMessage) -> usize {
        let mut dropped = 0;
        for t in &tf.transforms {
            let tr = &t.transform;
            let pose = Pose2::new(
                tr.translation.x as f32,
                tr.translation.y as f32,
                tr.rotation.yaw() as f32,
            );
            if !self.insert(&t.header.frame_id, &t.child_frame_id, pose) {
                dropped += 1;
            }
        }
        dropped
    }

    /// `child`'s pose in `parent`, composed along the chain; `None` while the chain does
    /// not connect them.
    pub fn lookup(&self, parent: &str, child: &str) -> Option<Pose2> {
        let (parent, mut at) = (frame(parent), frame(child));
        let mut pose = Pose2::new(0.0, 0.0, 0.0);
        for _ in 0..MAX_DEPTH {
            if at == parent {
                return Some(pose);
            }
            let (up, link) = self.parents.get(at)?;
            pose = compose(*link, pose);
            at = up;
        }
        None
    }

    /// Whether any transform has been seen.
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Pose2, b: Pose2) -> bool {
        (a.x - b.x).abs() < 1e-4 && (a.y - b.y).abs() < 1e-4 && (a.yaw - b.yaw).abs() < 1e-4
    }

    #[test]
    fn map_odom_base_link_composes_and_follows_an_amcl_jump() {
        let mut tf = TfTree::default();
        tf.insert("odom", "base_link", Pose2::new(1.0, 0.0, 0.0));
        assert!(
            tf.lookup("map", "base_link").is_none(),
            "no map -> odom yet"
        );
        tf.insert(
            "/map",
            "odom",
            Pose2::new(2.0, 3.0, std::f32::consts::FRAC_PI_2),
        );
        let p = tf.lookup("map", "base_link").unwrap();
        assert!(
            close(p, Pose2::new(2.0, 4.0, std::f32::consts::FRAC_PI_2)),
            "{p:?}"
        );
        // AMCL corrects: map -> odom jumps, the map pose jumps with it.
        tf.insert(
            "map",
            "odom",
            Pose2::new(2.5, 3.0, std::f32::consts::FRAC_PI_2),
        );
        let p = tf.lookup("map", "base_link").unwrap();
        assert!(
            close(p, Pose2::new(2.5, 4.0, std::f32::consts::FRAC_PI_2)),
            "{p:?}"
        );
        assert!(close(
            tf.lookup("odom", "base_link").unwrap(),
            Pose2::new(1.0, 0.0, 0.0)
        ));
    }

    #[test]
    fn loops_and_bad_poses_give_no_pose() {
        let mut tf = TfTree::default();
        tf.insert("a", "b", Pose2::new(0.0, 0.0, 0.0));
        tf.insert("b", "a", Pose2::new(0.0, 0.0, 0.0));
        assert!(tf.lookup("map", "a").is_none());
        assert!(!tf.insert("map", "odom", Pose2::new(f32::NAN, 0.0, 0.0)));
        assert!(!tf.insert("map", "/map", Pose2::new(0.0, 0.0, 0.0)));
    }
}
