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
    /// The class the belief has settled on: it moves to another class only once that one
    /// leads it by a margin ([`settle`](Self::settle)), so two close classes trading
    /// places from frame to frame do not flip what the robot says the room is. None
    /// until a belief-maker settles it; [`class`](Self::class) is then the top class.
    #[serde(default)]
    pub settled: Option<SceneClassId>,
}

impl SceneBelief {
    /// The uniform belief over `num_scenes` classes.
    pub fn uniform(num_scenes: usize) -> Self {
        Self {
            probabilities: vec![1.0 / num_scenes as f32; num_scenes],
            evidence: 0.0,
            frames: 0,
            settled: None,
        }
    }

    /// Moves the settled class to the top class when there is none yet, or when the top
    /// class leads the settled one by more than `margin`.
    pub fn settle(&mut self, margin: f32) {
        let (top, p) = self.top();
        let held = self
            .settled
            .and_then(|c| self.probabilities.get(c.0 as usize).copied());
        if held.is_none_or(|q| p > q + margin) {
            self.settled = Some(top);
        }
    }

    /// What the robot says the room is: the settled class (else the top one) and its
    /// probability.
    pub fn class(&self) -> (SceneClassId, f32) {
        match self
            .settled
            .and_then(|c| Some((c, *self.probabilities.get(c.0 as usize)?)))
        {
            Some(held) => held,
            None => self.top(),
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
            settled: None,
        };
        assert_eq!(b.top().0, SceneClassId(1));
        assert_eq!(b.top_k(2)[1].0, SceneClassId(2));
        assert!(SceneBelief::uniform(4).entropy() > b.entropy());
    }

    #[test]
    fn the_settled_class_moves_only_when_another_leads_it_by_the_margin() {
        let mut b = SceneBelief::uniform(3);
        b.probabilities = vec![0.5, 0.45, 0.05];
        b.settle(0.05);
        assert_eq!(b.class().0, SceneClassId(0));
        // Class 1 edges ahead: not by the margin, so the room stays class 0.
        b.probabilities = vec![0.46, 0.5, 0.04];
        b.settle(0.05);
        assert_eq!(b.class(), (SceneClassId(0), 0.46));
        assert_eq!(b.top().0, SceneClassId(1));
        // Now it leads by more: the room is class 1.
        b.probabilities = vec![0.4, 0.56, 0.04];
        b.settle(0.05);
        assert_eq!(b.class().0, SceneClassId(1));
    }
}
