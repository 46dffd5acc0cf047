//! Persistent objects in the world, fused from detections over frames.

use super::rooms::RoomId;
use crate::geometry::OrientedBox;
use crate::taxonomy::ObjectClassId;
use bevy_ecs::prelude::{Component, Resource};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Stable id of a fused object (entity ids are not stable across runs; these are).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ObjectId(pub u32);

/// An object the robot believes is in the world.
#[derive(Debug, Clone, PartialEq, Component, Serialize, Deserialize)]
pub struct DetectedObject {
    /// Stable id.
    pub id: ObjectId,
    /// Class in the taxonomy.
    pub class: ObjectClassId,
    /// Box in the map frame.
    pub bbox: OrientedBox,
    /// Accumulated confidence in 0..1.
    pub confidence: f32,
    /// Frames that saw it.
    pub observations: u32,
    /// Mission time of the last observation, seconds.
    pub last_seen_s: f64,
    /// The room it stands in, once known.
    pub room: Option<RoomId>,
}

/// What reports the search target, in words for reports ("target detector
/// (target_detector.onnx)", "simulator truth (target_oracle)"), and whether it is the
/// simulator's truth. The perception plugin inserts it.
#[derive(Debug, Clone, PartialEq, Resource, Serialize, Deserialize)]
pub struct TargetOrigin {
    /// In words.
    pub description: String,
    /// The simulator reports the target: an ablation, named as such wherever results are
    /// shown.
    pub simulator_truth: bool,
    /// The detector's measured per-look recall by target class name (its sidecar's
    /// `[metrics.recall_by_class]`): what the planner's detection model is calibrated to.
    /// Empty for the simulator's truth or a detector that measured none.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub measured_recall: BTreeMap<String, f32>,
}
