//! What the robot is looking for and where it believes the target is.

use super::objects::ObjectId;
use super::rooms::RoomId;
use crate::taxonomy::ObjectClassId;
use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The search target of the mission.
#[derive(Debug, Clone, PartialEq, Resource, Serialize, Deserialize)]
pub struct SearchGoal {
    /// Class of the lost thing.
    pub target: ObjectClassId,
    /// Detection confidence at which the target counts as found.
    pub confirm_confidence: f32,
}

/// Probability that the target lies on one support surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceBelief {
    /// The fused object that is the surface.
    pub surface: ObjectId,
    /// Its room.
    pub room: RoomId,
    /// Probability the target is there.
    pub probability: f32,
}

/// Where the target is believed to be: per room and per support surface.
#[derive(Debug, Clone, PartialEq, Resource, Default, Serialize, Deserialize)]
pub struct TargetBelief {
    /// Probability the target is in each room (sums to at most 1; the rest is "elsewhere").
    pub rooms: BTreeMap<RoomId, f32>,
    /// Probabilities on known surfaces.
    pub surfaces: Vec<SurfaceBelief>,
}

impl TargetBelief {
    /// The room with the highest probability.
    pub fn best_room(&self) -> Option<(RoomId, f32)> {
        self.rooms
            .iter()
            .map(|(r, p)| (*r, *p))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    }
}
