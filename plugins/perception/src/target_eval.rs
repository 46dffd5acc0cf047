//! The target-detection benchmark (`garvey perception eval --targets`): the target
//! detector on the frames of a `garvey sim export-targets` directory, matched against
//! the visible boxes of the targets in view.
//!
//! A detection matches an unmatched target of its class when IoU >= 0.3 or the centres
//! are within max(6 px, half the target's box diagonal), best score first (the rule of
//! `training/targets/evaluate.py`). A detection of a target too small to count is not a
//! false positive; every other unmatched detection is one. Each frame is one look at a
//! surface, so false positives per 100 frames are false targets per 100 surface looks.
//!
//! Recall is reported on the targets the search counts on (at most `max_distance_m`
//! away, at or below the camera, at least `min_pixels` visible pixels), per class, and
//! for all targets by pixel size and by distance.

use crate::error::PerceptionError;
use crate::target_detector::{TargetDetector, TargetHit};
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::Taxonomy;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One labelled target of a frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct LabelledTarget {
    /// Class name.
    pub class: String,
    /// x1 y1 x2 y2, pixels.
    pub bbox: [f32; 4],
    /// Visible pixels.
    pub pixels: u32,
    /// From the camera, metres.
    pub distance_m: f32,
    /// Whether it lies at or below the camera.
    pub below_camera: bool,
}

/// One line of `labels.jsonl` (the fields the benchmark reads).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct LabelledLook {
    /// Image, relative to the export.
    pub frame: String,
    /// train, val or test.
    pub split: String,
    /// Targets in view.
    pub targets: Vec<LabelledTarget>,
}

/// Which targets the headline recall counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetEvalRule {
    /// At least this many visible pixels.
    pub min_pixels: u32,
    /// At most this far from the camera, metres.
    pub max_distance_m: f32,
    /// Targets smaller than this are neither counted nor false positives when detected.
    pub ignore_below_pixels: u32,
}

impl Default for TargetEvalRule {
    fn default() -> Self {
        Self {
            min_pixels: 16,
            max_distance_m: 2.5,
            ignore_below_pixels: 4,
        }
    }
}

/// Recall over a set of targets.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Recall {
    /// Targets in the set.
    pub targets: usize,
    /// Of them, detected.
    pub found: usize,
    /// found / targets (None for an empty set).
    pub recall: Option<f64>,
}

impl Recall {
    fn add(&mut self, hit: bool) {
        self.targets += 1;
        self.found += hit as usize;
        self.recall = Some(self.found as f64 / self.targets as f64);
    }
}

/// Recall over one bin (pixels or metres).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BinRecall {
    /// The bin, as "lo-hi" or "lo+".
    pub bin: String,
    /// Its recall.
    #[serde(flatten)]
    pub recall: Recall,
}

fn bins<T>(b: &[(T, T, &str)]) -> Vec<BinRecall> {
    b.iter()
        .map(|(_, _, name)| BinRecall {
            bin: name.to_string(),
            recall: Recall::default(),
        })
        .collect()
}

/// The benchmark's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetEvalReport {
    /// The export evaluated.
    pub data: PathBuf,
    /// The split (or "all").
    pub split: String,
    /// Frames (surface looks) evaluated.
    pub frames: usize,
    /// The peak thresholds used, per class.
    pub score_thresholds: BTreeMap<String, f32>,
    /// Which targets the headline counts.
    pub rule: TargetEvalRule,
    /// The headline: targets within the rule.
    pub recall: Recall,
    /// The same per class.
    pub recall_by_class: BTreeMap<String, Recall>,
    /// Every target of at least `ignore_below_pixels`, by visible pixels.
    pub recall_by_pixels: Vec<BinRecall>,
    /// Targets at or below the camera with at least `min_pixels`, by distance.
    pub recall_by_distance: Vec<BinRecall>,
    /// Detections.
    pub detections: usize,
    /// Detections that matched no target.
    pub false_positives: usize,
    /// The same by the class detected: what a search for that class would stop at, per
    /// 100 surface looks.
    pub false_per_100_looks_by_class: BTreeMap<String, f64>,
    /// Matched detections over all (ignored ones left out).
    pub precision: Option<f64>,
    /// False positives per 100 frames, i.e. per 100 surface looks.
    pub false_per_100_looks: f64,
    /// Mean detector time per frame, ms.
    pub mean_ms: f64,
}

const PIXEL_BINS: [(u32, u32, &str); 4] = [
    (4, 16, "4-16"),
    (16, 64, "16-64"),
    (64, 256, "64-256"),
    (256, u32::MAX, "256+"),
];
const DISTANCE_BINS: [(f32, f32, &str); 5] = [
    (0.0, 1.0, "0-1"),
    (1.0, 1.5, "1-1.5"),
    (1.5, 2.0, "1.5-2"),
    (2.0, 2.5, "2-2.5"),
    (2.5, f32::INFINITY, "2.5+"),
];

/// Intersection over union of two x1 y1 x2 y2 boxes.
pub(crate) fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: &[f32; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    inter / (area(a) + area(b) - inter).max(1e-9)
}

fn centre(b: &[f32; 4]) -> (f32, f32) {
    ((b[0] + b[2]) * 0.5, (b[1] + b[3]) * 0.5)
}

/// Matches one frame's hits (classes as names) to its targets: which targets were
/// found, and for each hit the target it matched.
pub fn match_frame(
    hits: &[(String, TargetHit)],
    targets: &[LabelledTarget],
) -> (Vec<bool>, Vec<Option<usize>>) {
    let mut found = vec![false; targets.len()];
    let mut matched = vec![None; hits.len()];
    let mut order: Vec<usize> = (0..hits.len()).collect();
    order.sort_by(|&a, &b| hits[b].1.score.total_cmp(&hits[a].1.score));
    for k in order {
        let (class, hit) = &hits[k];
        let (hx, hy) = centre(&hit.bbox);
        let best = targets
            .iter()
            .enumerate()
            .filter(|(i, t)| !found[*i] && t.class == *class)
            .filter_map(|(i, t)| {
                let o = iou(&hit.bbox, &t.bbox);
                let (tx, ty) = centre(&t.bbox);
                let d = (tx - hx).hypot(ty - hy);
                let radius = (0.5 * (t.bbox[2] - t.bbox[0]).hypot(t.bbox[3] - t.bbox[1])).max(6.0);
                (o >= 0.3 || d <= radius).then_some((i, o, d))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.2.total_cmp(&a.2)));
        if let Some((i, _, _)) = best {
            found[i] = true;
            matched[k] = Some(i);
        }
    }
    (found, matched)
}

/// Reads `labels.jsonl`, keeping the frames of `split` ("all" keeps every frame).
pub fn read_looks(data: &Path, split: &str) -> Result<Vec<LabelledLook>, PerceptionError> {
    let path = data.join("labels.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| PerceptionError::Data {
        path: path.clone(),
        message: format!("{e} (is it a `garvey sim export-targets` directory?)"),
    })?;
    let mut looks = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let look: LabelledLook = serde_json::from_str(line).map_err(|e| PerceptionError::Data {
            path: path.clone(),
            message: format!("line {}: {e}", n + 1),
        })?;
        if split == "all" || look.split == split {
            looks.push(look);
        }
    }
    Ok(looks)
}

/// A frame of an export as the detector takes it: the PNG, no depth.
fn load_frame(data: &Path, look: &LabelledLook) -> Result<RgbdFrame, PerceptionError> {
    let path = data.join(&look.frame);
    let img = image::open(&path)
        .map_err(|e| PerceptionError::Data {
            path: path.clone(),
            message: e.to_string(),
        })?
        .to_rgb8();
    let (w, h) = img.dimensions();
    Ok(RgbdFrame {
        stamp_s: 0.0,
        intrinsics: CameraIntrinsics::zed2_like(w, h),
        frames: CameraFrames::new(
            Pose2::new(0.0, 0.0, 0.0),
            &CameraMount::default(),
            0.0,
            -0.3,
        ),
        rgb: img.into_raw(),
        depth_m: vec![f32::NAN; (w * h) as usize],
    })
}

/// Runs the benchmark; `progress` is called once per frame.
pub fn evaluate_targets(
    detector: &mut TargetDetector,
    taxonomy: &Taxonomy,
    data: &Path,
    split: &str,
    limit: Option<usize>,
    rule: TargetEvalRule,
    progress: &dyn Fn(),
) -> Result<TargetEvalReport, PerceptionError> {
    let mut looks = read_looks(data, split)?;
    if let Some(n) = limit {
        looks.truncate(n);
    }
    let names: Vec<String> = detector
        .classes()
        .iter()
        .map(|c| taxonomy.object_name(*c).to_string())
        .collect();
    let mut report = TargetEvalReport {
        data: data.to_path_buf(),
        split: split.to_string(),
        frames: looks.len(),
        score_thresholds: names
            .iter()
            .cloned()
            .zip(detector.thresholds().iter().copied())
            .collect(),
        rule,
        recall: Recall::default(),
        recall_by_class: names
            .iter()
            .map(|n| (n.clone(), Recall::default()))
            .collect(),
        recall_by_pixels: bins(&PIXEL_BINS),
        recall_by_distance: bins(&DISTANCE_BINS),
        detections: 0,
        false_positives: 0,
        false_per_100_looks_by_class: names.iter().map(|n| (n.clone(), 0.0)).collect(),
        precision: None,
        false_per_100_looks: 0.0,
        mean_ms: 0.0,
    };
    let mut ms = 0.0;
    let mut true_hits = 0usize;
    for look in &looks {
        let frame = load_frame(data, look)?;
        let (hits, t) = detector.detect_2d(&frame)?;
        ms += t;
        let named: Vec<(String, TargetHit)> = hits
            .into_iter()
            .map(|h| (names[h.class_index].clone(), h))
            .collect();
        let (found, matched) = match_frame(&named, &look.targets);
        for (t, hit) in look.targets.iter().zip(&found) {
            tally(&mut report, rule, t, *hit);
        }
        for (m, (class, _)) in matched.iter().zip(&named) {
            if m.is_none() {
                *report
                    .false_per_100_looks_by_class
                    .entry(class.clone())
                    .or_default() += 1.0;
            }
            match m {
                // A detection of a target too small to count is left out.
                Some(i) if look.targets[*i].pixels < rule.ignore_below_pixels => {}
                Some(_) => {
                    true_hits += 1;
                    report.detections += 1;
                }
                None => {
                    report.detections += 1;
                    report.false_positives += 1;
                }
            }
        }
        progress();
    }
    report.precision = (report.detections > 0).then(|| true_hits as f64 / report.detections as f64);
    let looks_n = looks.len().max(1) as f64;
    report.false_per_100_looks = 100.0 * report.false_positives as f64 / looks_n;
    for v in report.false_per_100_looks_by_class.values_mut() {
        *v *= 100.0 / looks_n;
    }
    report.mean_ms = ms / looks.len().max(1) as f64;
    Ok(report)
}

fn tally(report: &mut TargetEvalReport, rule: TargetEvalRule, t: &LabelledTarget, hit: bool) {
    if t.pixels < rule.ignore_below_pixels {
        return;
    }
    if let Some(i) = PIXEL_BINS
        .iter()
        .position(|(lo, hi, _)| t.pixels >= *lo && t.pixels < *hi)
    {
        report.recall_by_pixels[i].recall.add(hit);
    }
    if t.pixels < rule.min_pixels || !t.below_camera {
        return;
    }
    if let Some(i) = DISTANCE_BINS
        .iter()
        .position(|(lo, hi, _)| t.distance_m >= *lo && t.distance_m < *hi)
    {
        report.recall_by_distance[i].recall.add(hit);
    }
    if t.distance_m <= rule.max_distance_m {
        report.recall.add(hit);
        report
            .recall_by_class
            .entry(t.class.clone())
            .or_default()
            .add(hit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(class: &str, bbox: [f32; 4]) -> LabelledTarget {
        LabelledTarget {
            class: class.into(),
            bbox,
            pixels: 50,
            distance_m: 1.0,
            below_camera: true,
        }
    }

    fn hit(score: f32, bbox: [f32; 4]) -> TargetHit {
        TargetHit {
            class_index: 0,
            score,
            bbox,
        }
    }

    #[test]
    fn a_target_is_matched_once_by_class_and_overlap_or_centre() {
        let targets = vec![target("keys", [10.0, 10.0, 20.0, 20.0])];
        let hits = vec![
            ("keys".to_string(), hit(0.9, [11.0, 11.0, 21.0, 21.0])),
            ("keys".to_string(), hit(0.8, [12.0, 12.0, 22.0, 22.0])), // a duplicate
            ("phone".to_string(), hit(0.9, [10.0, 10.0, 20.0, 20.0])), // the wrong class
            ("keys".to_string(), hit(0.9, [100.0, 100.0, 110.0, 110.0])), // elsewhere
        ];
        let (found, matched) = match_frame(&hits, &targets);
        assert_eq!(found, vec![true]);
        assert_eq!(matched, vec![Some(0), None, None, None]);
        // A tiny box found by its centre, not its overlap.
        let small = vec![target("keys", [50.0, 50.0, 52.0, 52.0])];
        let (found, _) = match_frame(
            &[("keys".to_string(), hit(0.5, [48.0, 49.0, 58.0, 59.0]))],
            &small,
        );
        assert_eq!(found, vec![true]);
    }

    #[test]
    fn malformed_labels_name_the_file_and_line() {
        let dir = std::env::temp_dir().join(format!("garvey-target-eval-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("labels.jsonl"),
            "{\"frame\":\"a.png\",\"split\":\"test\",\"targets\":[]}\n{\"frame\": 3}\n",
        )
        .unwrap();
        let err = read_looks(&dir, "all").unwrap_err().to_string();
        assert!(
            err.contains("labels.jsonl") && err.contains("line 2"),
            "{err}"
        );
        let missing = read_looks(&dir.join("nope"), "all")
            .unwrap_err()
            .to_string();
        assert!(missing.contains("export-targets"), "{missing}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
