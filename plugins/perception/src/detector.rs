//! The detector interface the plugin runs each frame: the ONNX pipeline and the oracle
//! both turn one RGB-D frame (plus, for the oracle, the simulator's truth) into 3D
//! detections with the stage timings and the warnings of that frame.

use crate::error::PerceptionError;
use garvey_core::ecs::{Detection, RgbdFrame, VisibleObject};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::ObjectClassId;
use serde::{Deserialize, Serialize};

/// What a detector is given for one frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameInput<'a> {
    /// The frame.
    pub frame: &'a RgbdFrame,
    /// The simulator's truth for it (core's [`VisibleObject`]s), when there is a simulator.
    pub truth: Option<&'a [VisibleObject]>,
}

/// One 3D detection in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection3d {
    /// Class.
    pub class: ObjectClassId,
    /// Score, 0..1.
    pub score: f32,
    /// The 2D proposal it came from, x1 y1 x2 y2 pixels.
    pub bbox_2d: Option<[f32; 4]>,
    /// Box in the camera's upright depth frame.
    pub box_upright_depth: OrientedBox,
    /// Box in the map.
    pub box_map: OrientedBox,
}

impl Detection3d {
    /// What fusion takes of it: class, score and the map box.
    pub fn fusion_input(&self) -> crate::fusion::FusionInput {
        crate::fusion::FusionInput {
            class: self.class,
            score: self.score,
            bbox: self.box_map,
        }
    }

    /// The world message form.
    pub fn to_message(&self) -> Detection {
        Detection {
            class: self.class,
            score: self.score,
            bbox_map: self.box_map,
            bbox_2d: self.bbox_2d,
        }
    }
}

/// Time spent per stage of one frame, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StageLatency {
    /// Image resize and normalisation.
    pub preprocess_ms: f64,
    /// 2D detector session.
    pub detector_ms: f64,
    /// Score threshold, NMS, rescaling.
    pub proposals_ms: f64,
    /// Frustum extraction and packing the box network's input batch.
    pub frustum_ms: f64,
    /// Frustum PointNet session.
    pub box_net_ms: f64,
    /// Box decoding and frame transforms.
    pub decode_ms: f64,
    /// The search-target detector (session, peaks and 3D).
    #[serde(default)]
    pub target_ms: f64,
}

impl StageLatency {
    /// Sum of all stages.
    pub fn total_ms(&self) -> f64 {
        self.preprocess_ms
            + self.detector_ms
            + self.proposals_ms
            + self.frustum_ms
            + self.box_net_ms
            + self.decode_ms
            + self.target_ms
    }

    /// Time inside ONNX Runtime sessions.
    pub fn session_ms(&self) -> f64 {
        self.detector_ms + self.box_net_ms + self.target_ms
    }

    /// Adds another frame's timings (for averages).
    pub fn accumulate(&mut self, o: &StageLatency) {
        self.preprocess_ms += o.preprocess_ms;
        self.detector_ms += o.detector_ms;
        self.proposals_ms += o.proposals_ms;
        self.frustum_ms += o.frustum_ms;
        self.box_net_ms += o.box_net_ms;
        self.decode_ms += o.decode_ms;
        self.target_ms += o.target_ms;
    }

    /// Every stage divided by `n`.
    pub fn scaled(&self, n: f64) -> StageLatency {
        let d = if n > 0.0 { 1.0 / n } else { 0.0 };
        StageLatency {
            preprocess_ms: self.preprocess_ms * d,
            detector_ms: self.detector_ms * d,
            proposals_ms: self.proposals_ms * d,
            frustum_ms: self.frustum_ms * d,
            box_net_ms: self.box_net_ms * d,
            decode_ms: self.decode_ms * d,
            target_ms: self.target_ms * d,
        }
    }
}

/// Things that went wrong in a frame without failing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FrameWarnings {
    /// Proposals whose frustum had too few valid depth points: no 3D box.
    pub empty_frustums: u32,
    /// Boxes the network decoded to non-finite values: dropped.
    pub invalid_boxes: u32,
    /// Proposals of a class the box network does not know: no 3D box.
    pub unknown_classes: u32,
    /// Target detections with no valid depth inside their box: not placed in the map.
    #[serde(default)]
    pub targets_without_depth: u32,
}

impl FrameWarnings {
    /// Adds another frame's counts.
    pub fn accumulate(&mut self, o: &FrameWarnings) {
        self.empty_frustums += o.empty_frustums;
        self.invalid_boxes += o.invalid_boxes;
        self.unknown_classes += o.unknown_classes;
        self.targets_without_depth += o.targets_without_depth;
    }

    /// Total warnings.
    pub fn total(&self) -> u32 {
        self.empty_frustums + self.invalid_boxes + self.unknown_classes + self.targets_without_depth
    }
}

/// Everything a detector says about one frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameDetections {
    /// The 2D proposals after filtering (before 3D), original pixels.
    pub proposals: Vec<crate::proposals::Proposal2d>,
    /// 3D detections.
    pub detections: Vec<Detection3d>,
    /// Timings.
    pub latency: StageLatency,
    /// Warnings.
    pub warnings: FrameWarnings,
    /// Classes this frame was not searched for (a stage skipped for its rate, such as the
    /// target detector's `max_rate_hz`): fusion counts no miss for their objects.
    pub not_looked_for: Vec<ObjectClassId>,
}

/// A 2D + 3D detector.
pub trait Detector: Send + Sync {
    /// Short name for logs ("oracle", "onnx").
    fn name(&self) -> &str;
    /// Detects in one frame.
    fn detect(&mut self, input: &FrameInput<'_>) -> Result<FrameDetections, PerceptionError>;
    /// What reports the search target, for reports: by default this detector itself.
    fn target_origin(&self) -> garvey_core::ecs::TargetOrigin {
        garvey_core::ecs::TargetOrigin {
            description: format!("detector `{}`", self.name()),
            simulator_truth: false,
            measured_recall: Default::default(),
        }
    }
}
