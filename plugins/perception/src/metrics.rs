//! Detection metrics as Frustum PointNets and VOC compute them: per-class average
//! precision (all-point interpolation) over frames, with greedy matching of detections,
//! best score first, to unmatched ground truth at an IoU threshold; recall at the lowest
//! score kept.

use std::collections::BTreeMap;

/// One detection of one class in one frame, with any box type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoredBox<B> {
    /// Frame it belongs to.
    pub frame: u32,
    /// Score.
    pub score: f32,
    /// The box.
    pub bbox: B,
}

/// AP and recall of one class.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClassScore {
    /// Average precision, 0..1.
    pub ap: f32,
    /// Fraction of ground truth matched by any detection, 0..1.
    pub recall: f32,
    /// Ground-truth boxes.
    pub positives: usize,
    /// Detections.
    pub detections: usize,
}

/// VOC all-point interpolated AP from cumulative recall and precision.
pub fn voc_ap(recall: &[f32], precision: &[f32]) -> f32 {
    let mut mrec = vec![0.0];
    mrec.extend_from_slice(recall);
    mrec.push(1.0);
    let mut mpre = vec![0.0];
    mpre.extend_from_slice(precision);
    mpre.push(0.0);
    for i in (0..mpre.len() - 1).rev() {
        mpre[i] = mpre[i].max(mpre[i + 1]);
    }
    (1..mrec.len())
        .map(|i| (mrec[i] - mrec[i - 1]) * mpre[i])
        .sum()
}

/// AP of one class: `detections` against `truth` (frame -> boxes), matched at `threshold`.
pub fn class_ap<B>(
    detections: &[ScoredBox<B>],
    truth: &BTreeMap<u32, Vec<B>>,
    threshold: f32,
    iou: impl Fn(&B, &B) -> f32,
) -> ClassScore {
    class_ap_matched(detections, truth, threshold, iou).0
}

/// [`class_ap`], also returning which ground-truth boxes were matched (frame -> one flag
/// per box, in `truth`'s order), for recall over a subset of the truth.
pub fn class_ap_matched<B>(
    detections: &[ScoredBox<B>],
    truth: &BTreeMap<u32, Vec<B>>,
    threshold: f32,
    iou: impl Fn(&B, &B) -> f32,
) -> (ClassScore, BTreeMap<u32, Vec<bool>>) {
    let positives: usize = truth.values().map(Vec::len).sum();
    let mut order: Vec<&ScoredBox<B>> = detections.iter().collect();
    order.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.frame.cmp(&b.frame)));
    let mut used: BTreeMap<u32, Vec<bool>> = truth
        .iter()
        .map(|(f, v)| (*f, vec![false; v.len()]))
        .collect();
    let (mut tp, mut fp) = (0usize, 0usize);
    let (mut rec, mut prec) = (Vec::new(), Vec::new());
    for d in order {
        let mut best = (-1.0f32, usize::MAX);
        if let Some(g) = truth.get(&d.frame) {
            for (j, t) in g.iter().enumerate() {
                let o = iou(&d.bbox, t);
                if o > best.0 {
                    best = (o, j);
                }
            }
        }
        let hit = best.0 >= threshold && used.get(&d.frame).is_some_and(|u| !u[best.1]);
        if hit {
            used.get_mut(&d.frame).expect("frame has truth")[best.1] = true;
            tp += 1;
        } else {
            fp += 1;
        }
        rec.push(if positives > 0 {
            tp as f32 / positives as f32
        } else {
            0.0
        });
        prec.push(tp as f32 / (tp + fp) as f32);
    }
    let score = ClassScore {
        ap: if positives > 0 {
            voc_ap(&rec, &prec)
        } else {
            0.0
        },
        recall: rec.last().copied().unwrap_or(0.0),
        positives,
        detections: detections.len(),
    };
    (score, used)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proposals::iou_2d;

    fn sb(frame: u32, score: f32, b: [f32; 4]) -> ScoredBox<[f32; 4]> {
        ScoredBox {
            frame,
            score,
            bbox: b,
        }
    }

    #[test]
    fn perfect_detections_have_ap_one() {
        let truth = BTreeMap::from([
            (1, vec![[0.0, 0.0, 10.0, 10.0]]),
            (2, vec![[5.0, 5.0, 9.0, 9.0]]),
        ]);
        let d = vec![
            sb(1, 0.9, [0.0, 0.0, 10.0, 10.0]),
            sb(2, 0.8, [5.0, 5.0, 9.0, 9.0]),
        ];
        let s = class_ap(&d, &truth, 0.5, iou_2d);
        assert!((s.ap - 1.0).abs() < 1e-6 && s.recall == 1.0 && s.positives == 2);
    }

    #[test]
    fn duplicates_and_misses_lower_ap_as_voc_does() {
        let truth = BTreeMap::from([(1, vec![[0.0, 0.0, 10.0, 10.0], [20.0, 0.0, 30.0, 10.0]])]);
        // best-scored detection is a duplicate-free hit, then a false positive, then the
        // duplicate of the first (false), the second object is never found.
        let d = vec![
            sb(1, 0.9, [0.0, 0.0, 10.0, 10.0]),
            sb(1, 0.8, [50.0, 50.0, 60.0, 60.0]),
            sb(1, 0.7, [0.0, 0.0, 10.0, 10.0]),
        ];
        let s = class_ap(&d, &truth, 0.5, iou_2d);
        // precision 1 up to recall 0.5, then nothing: AP = 0.5
        assert!((s.ap - 0.5).abs() < 1e-6, "{s:?}");
        assert_eq!(s.recall, 0.5);
        // a later second hit at precision 2/4 adds 0.5 * 0.5
        let mut d2 = d.clone();
        d2.push(sb(1, 0.6, [20.0, 0.0, 30.0, 10.0]));
        let s2 = class_ap(&d2, &truth, 0.5, iou_2d);
        assert!((s2.ap - 0.75).abs() < 1e-6, "{s2:?}");
    }

    #[test]
    fn no_detections_or_no_truth() {
        let truth = BTreeMap::from([(1, vec![[0.0, 0.0, 1.0, 1.0]])]);
        assert_eq!(class_ap(&[], &truth, 0.5, iou_2d).ap, 0.0);
        let empty: BTreeMap<u32, Vec<[f32; 4]>> = BTreeMap::new();
        let s = class_ap(&[sb(1, 0.5, [0.0, 0.0, 1.0, 1.0])], &empty, 0.5, iou_2d);
        assert_eq!((s.ap, s.positives), (0.0, 0));
    }
}
