//! Messages between stages. Large payloads (images) stay in resources; messages carry
//! what happened and when.

use super::mission_state::MissionOutcome;
use super::rooms::RoomId;
use crate::frames::Pose2;
use crate::geometry::OrientedBox;
use crate::taxonomy::ObjectClassId;
use bevy_ecs::prelude::Message;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A new frame is in [`super::LatestFrame`].
#[derive(Debug, Clone, Copy, PartialEq, Message)]
pub struct FrameCaptured {
    /// Exposure time, mission seconds.
    pub stamp_s: f64,
}

/// One object detected in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Class in the taxonomy.
    pub class: ObjectClassId,
    /// Score in 0..1.
    pub score: f32,
    /// 3D box in the map frame.
    pub bbox_map: OrientedBox,
    /// 2D box in the image, x1 y1 x2 y2 pixels, when the detector has one.
    pub bbox_2d: Option<[f32; 4]>,
}

/// The detections of one frame.
#[derive(Debug, Clone, PartialEq, Message)]
pub struct ObjectsObserved {
    /// Exposure time of the frame, mission seconds.
    pub stamp_s: f64,
    /// What was seen.
    pub detections: Vec<Detection>,
}

/// A scene classification of one room from one frame.
#[derive(Debug, Clone, PartialEq, Message)]
pub struct SceneObserved {
    /// The room the objects are in.
    pub room: RoomId,
    /// Mission seconds.
    pub stamp_s: f64,
    /// Probability per scene class, taxonomy order.
    pub probabilities: Vec<f32>,
    /// How many objects went into it.
    pub objects: usize,
}

/// Where the camera should point next.
#[derive(Debug, Clone, Copy, PartialEq, Message)]
pub struct ViewRequest {
    /// Pan, radians, positive = left.
    pub pan_rad: f32,
    /// Tilt, radians, positive = up.
    pub tilt_rad: f32,
}

/// Where the base should go next.
#[derive(Debug, Clone, PartialEq, Message)]
pub struct NavigationGoal {
    /// Goal pose in the map.
    pub pose: Pose2,
    /// Why, for logs and reports ("vantage of room 3", "inspect table 12").
    pub reason: String,
}

/// The target was seen with enough confidence.
#[derive(Debug, Clone, Copy, PartialEq, Message)]
pub struct TargetFound {
    /// Mission seconds.
    pub stamp_s: f64,
    /// Where, map frame.
    pub position: Vec3,
    /// Detection confidence.
    pub confidence: f32,
}

/// The mission is over.
#[derive(Debug, Clone, PartialEq, Message)]
pub struct MissionEnded {
    /// How.
    pub outcome: MissionOutcome,
}
