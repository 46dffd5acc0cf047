//! Rooms and what the robot believes about them.

use crate::taxonomy::SceneClassId;
use bevy_ecs::prelude::Component;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Index of a room in the floor map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RoomId(pub u16);

/// A room entity: where it is. Its class is what the robot has to find out.
#[derive(Debug, Clone, PartialEq, Component, Serialize, Deserialize)]
pub struct Room {
    /// Index in the floor map.
    pub id: RoomId,
    /// Footprint polygon in the map frame, counter-clockwise.
    pub polygon: Vec<Vec2>,
}

/// The robot's belief about a room's scene class: a full distribution plus how much
/// evidence went into it.
#[derive(Debug, Clone, PartialEq, Component, Serialize, Deserialize)]
pub struct SceneBelief {
    /// Probability per scene class, in taxonomy order; sums to 1.
    pub probabilities: Vec<f32>,
    /// Total evidence weight fused so far (0 = the prior).
    pub evidence: f32,
    /// Frames fused.
    pub frames: u32,
}

impl SceneBelief {
    /// The uniform belief over `num_scenes` classes.
    pub fn uniform(num_scenes: usize) -> Self {
        Self {
            probabilities: vec![1.0 / num_scenes as f32; num_scenes],
            evidence: 0.0,
            frames: 0,
        }
    }

    /// The most probable class and its probability.
    pub fn top(&self) -> (SceneClassId, f32) {
        self.top_k(1)[0]
    }

    /// The `k` most probable classes, best first.
    pub fn top_k(&self, k: usize) -> Vec<(SceneClassId, f32)> {
        let mut v: Vec<(SceneClassId, f32)> = self
            .probabilities
            .iter()
            .enumerate()
            .map(|(i, p)| (SceneClassId(i as u16), *p))
            .collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        v.truncate(k);
        v
    }

    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f32 {
        self.probabilities
            .iter()
            .filter(|p| **p > 0.0)
            .map(|p| -p * p.ln())
            .sum()
    }
}

/// How well a room has been looked at.
#[derive(Debug, Clone, PartialEq, Component, Default, Serialize, Deserialize)]
pub struct InspectionState {
    /// The robot has been inside.
    pub visited: bool,
    /// Fraction of the room's free area seen by the camera, 0..1.
    pub coverage: f32,
    /// Mission time of the last look, seconds.
    pub last_seen_s: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_k_and_entropy() {
        let b = SceneBelief {
            probabilities: vec![0.1, 0.6, 0.3],
            evidence: 1.0,
            frames: 1,
        };
        assert_eq!(b.top().0, SceneClassId(1));
        assert_eq!(b.top_k(2)[1].0, SceneClassId(2));
        assert!(SceneBelief::uniform(4).entropy() > b.entropy());
    }
}
