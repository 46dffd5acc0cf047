//! 2D proposals: the detector's boxes after rescaling, the score threshold and class-wise
//! non-maximum suppression. A low threshold keeps recall high, because a proposal that is
//! dropped here can never become a 3D box.

use garvey_core::taxonomy::ObjectClassId;
use serde::{Deserialize, Serialize};

/// One 2D detection in original image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Proposal2d {
    /// x1 y1 x2 y2, pixels, x1 <= x2 and y1 <= y2.
    pub bbox: [f32; 4],
    /// Class in the taxonomy.
    pub class: ObjectClassId,
    /// Score in 0..1.
    pub score: f32,
}

impl Proposal2d {
    /// Width times height, pixels².
    pub fn area(&self) -> f32 {
        box_area(&self.bbox)
    }
}

/// Area of an x1 y1 x2 y2 box; 0 for an empty one.
pub fn box_area(b: &[f32; 4]) -> f32 {
    (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0)
}

/// Intersection over union of two x1 y1 x2 y2 boxes.
pub fn iou_2d(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let union = box_area(a) + box_area(b) - inter;
    if union <= 0.0 { 0.0 } else { inter / union }
}

/// Score threshold, NMS overlap and a cap on how many proposals survive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProposalFilter {
    /// Proposals below this score are dropped.
    pub score_threshold: f32,
    /// Within one class, a box overlapping a better one by more than this is dropped.
    pub nms_iou: f32,
    /// At most this many proposals per frame, best first.
    pub max_proposals: usize,
    /// Boxes smaller than this many pixels on a side are dropped (too few depth points).
    pub min_side_px: f32,
}

impl Default for ProposalFilter {
    fn default() -> Self {
        Self {
            score_threshold: 0.05,
            nms_iou: 0.5,
            max_proposals: 32,
            min_side_px: 2.0,
        }
    }
}

impl ProposalFilter {
    /// Applies the filter: non-finite and tiny boxes and low scores go, then class-wise
    /// greedy NMS, best score first (ties broken by class then position, so the output
    /// does not depend on the input order).
    pub fn apply(&self, mut proposals: Vec<Proposal2d>) -> Vec<Proposal2d> {
        proposals.retain(|p| {
            p.score.is_finite()
                && p.bbox.iter().all(|v| v.is_finite())
                && p.score >= self.score_threshold
                && p.bbox[2] - p.bbox[0] >= self.min_side_px
                && p.bbox[3] - p.bbox[1] >= self.min_side_px
        });
        proposals.sort_by(|a, b| {
            b.score
                .total_cmp(&a.score)
                .then(a.class.cmp(&b.class))
                .then(a.bbox[0].total_cmp(&b.bbox[0]))
                .then(a.bbox[1].total_cmp(&b.bbox[1]))
        });
        let mut kept: Vec<Proposal2d> = Vec::with_capacity(proposals.len().min(self.max_proposals));
        for p in proposals {
            if kept.len() >= self.max_proposals {
                break;
            }
            let suppressed = kept
                .iter()
                .any(|k| k.class == p.class && iou_2d(&k.bbox, &p.bbox) > self.nms_iou);
            if !suppressed {
                kept.push(p);
            }
        }
        kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(b: [f32; 4], class: u16, score: f32) -> Proposal2d {
        Proposal2d {
            bbox: b,
            class: ObjectClassId(class),
            score,
        }
    }

    #[test]
    fn iou_of_half_overlapping_boxes() {
        let a = [0.0, 0.0, 2.0, 2.0];
        let b = [1.0, 0.0, 3.0, 2.0];
        assert!((iou_2d(&a, &b) - 2.0 / 6.0).abs() < 1e-6);
        assert_eq!(iou_2d(&a, &[5.0, 5.0, 6.0, 6.0]), 0.0);
        assert_eq!(iou_2d(&a, &a), 1.0);
    }

    #[test]
    fn nms_is_class_wise_and_keeps_the_best() {
        let f = ProposalFilter::default();
        let out = f.apply(vec![
            p([0.0, 0.0, 10.0, 10.0], 1, 0.6),
            p([1.0, 0.0, 11.0, 10.0], 1, 0.9), // overlaps the first, better
            p([1.0, 0.0, 11.0, 10.0], 2, 0.5), // same place, other class: kept
            p([50.0, 50.0, 60.0, 60.0], 1, 0.3),
            p([50.0, 50.0, 60.0, 60.0], 1, 0.01), // below threshold
            p([70.0, 70.0, 71.0, 90.0], 1, 0.9),  // 1 px wide
            p([f32::NAN, 0.0, 5.0, 5.0], 1, 0.9),
        ]);
        let got: Vec<(u16, f32)> = out.iter().map(|p| (p.class.0, p.score)).collect();
        assert_eq!(got, vec![(1, 0.9), (2, 0.5), (1, 0.3)]);
    }

    #[test]
    fn output_does_not_depend_on_input_order_and_respects_the_cap() {
        let mut v: Vec<Proposal2d> = (0..40)
            .map(|i| p([i as f32 * 20.0, 0.0, i as f32 * 20.0 + 10.0, 10.0], 3, 0.5))
            .collect();
        let f = ProposalFilter::default();
        let a = f.apply(v.clone());
        v.reverse();
        assert_eq!(a, f.apply(v));
        assert_eq!(a.len(), 32);
    }
}
