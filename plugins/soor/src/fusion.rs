//! Per-room fusion of frame-level scene distributions into a [`SceneBelief`].
//!
//! The rule (documented in SOOR.md): weighted log-linear pooling,
//! `log b'(c) = log b(c) + w * log max(p(c), floor)`, renormalised, with the frame's
//! evidence weight `w = evidence_weight * min(1, objects / reference_objects)`.
//! - Frames of one room are strongly correlated (the same objects seen again), so a
//!   weight below 1 keeps ten looks at the same table from counting as ten independent
//!   witnesses; frames that see few objects carry proportionally less evidence.
//! - The floor keeps one confidently wrong frame from zeroing a class forever.
//! - A frame with no objects carries no evidence and leaves the belief unchanged.

use garvey_core::ecs::SceneBelief;
use serde::{Deserialize, Serialize};

/// Parameters of the pooling rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusionRule {
    /// Weight of a frame that sees at least `reference_objects` objects.
    pub evidence_weight: f32,
    /// Objects at which a frame counts fully.
    pub reference_objects: f32,
    /// Smallest probability a frame may assign (before pooling).
    pub floor: f32,
}

impl Default for FusionRule {
    fn default() -> Self {
        Self {
            evidence_weight: 0.5,
            reference_objects: 4.0,
            floor: 1e-3,
        }
    }
}

impl FusionRule {
    /// The evidence weight of a frame that saw `objects` objects.
    pub fn frame_weight(&self, objects: usize) -> f32 {
        let share = if self.reference_objects > 0.0 {
            (objects as f32 / self.reference_objects).min(1.0)
        } else {
            1.0
        };
        self.evidence_weight * share
    }

    /// Fuses one frame's distribution (taxonomy order) into `belief`. Returns the weight
    /// used (0 when nothing changed).
    pub fn fuse(&self, belief: &mut SceneBelief, frame: &[f32], objects: usize) -> f32 {
        if objects == 0 || frame.len() != belief.probabilities.len() {
            return 0.0;
        }
        let w = self.frame_weight(objects);
        if w <= 0.0 {
            return 0.0;
        }
        let logs: Vec<f32> = belief
            .probabilities
            .iter()
            .zip(frame)
            .map(|(b, p)| b.max(1e-30).ln() + w * p.max(self.floor).ln())
            .collect();
        let m = logs.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let e: Vec<f32> = logs.iter().map(|l| (l - m).exp()).collect();
        let s: f32 = e.iter().sum();
        for (b, v) in belief.probabilities.iter_mut().zip(e) {
            *b = v / s;
        }
        belief.evidence += w;
        belief.frames += 1;
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_frames_leave_the_belief_unchanged() {
        let rule = FusionRule::default();
        let mut b = SceneBelief::uniform(3);
        let before = b.clone();
        assert_eq!(rule.fuse(&mut b, &[0.9, 0.05, 0.05], 0), 0.0);
        assert_eq!(b, before);
    }

    #[test]
    fn agreeing_frames_sharpen_and_a_wrong_frame_does_not_zero_a_class() {
        let rule = FusionRule::default();
        let mut b = SceneBelief::uniform(3);
        rule.fuse(&mut b, &[0.7, 0.2, 0.1], 6);
        let after_one = b.probabilities[0];
        rule.fuse(&mut b, &[0.7, 0.2, 0.1], 6);
        assert!(b.probabilities[0] > after_one);
        assert!((b.probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!((b.frames, b.evidence), (2, 1.0));
        rule.fuse(&mut b, &[0.0, 1.0, 0.0], 6);
        assert!(b.probabilities[0] > 0.0 && b.probabilities[2] > 0.0);
    }

    #[test]
    fn frames_with_few_objects_weigh_less() {
        let rule = FusionRule::default();
        assert_eq!(rule.frame_weight(1), 0.125);
        assert_eq!(rule.frame_weight(4), 0.5);
        assert_eq!(rule.frame_weight(40), 0.5);
    }
}
