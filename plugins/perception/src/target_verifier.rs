//! The target detector's second stage (`assets/models/target_verifier.onnx`, trained by
//! `training/targets/verifier.py`): a small CNN that looks again at each peak the
//! first stage found at a low threshold, in a 48 x 48 crop cut around the peak's box,
//! and says which of the targets it is, or that it is background.
//!
//! Why: the first stage keeps nearly every target at a low peak threshold, but then fires
//! on coins, pens and books many times a frame; raised until it rarely fires, it misses
//! most targets. The verifier sees each candidate large, with its surroundings.
//!
//! Per frame: the first stage's best `max_proposals` peaks at `proposal_threshold` ->
//! [`cut_crop`] each, once per test view (the sidecar's `[config] views`: a crop side
//! factor and whether the crop is mirrored) -> one batched session run ->
//! [`average_views`] -> [`reclass`] (best target class and its probability) ->
//! [`suppress_duplicates`] (one hit per object) -> the class's threshold.

use crate::error::PerceptionError;
use crate::target_detector::{TargetHit, model_error};
use crate::target_eval::iou;
use garvey_core::ecs::RgbdFrame;
use garvey_onnx::ort::value::Tensor;
use garvey_onnx::{ModelSession, output_tensor};
use std::path::Path;

/// How a crop is cut around a box (the sidecar's `[config]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropRule {
    /// Crop side in model pixels.
    pub crop: usize,
    /// The crop's side in frame pixels is this times the box's longer side...
    pub side_factor: f32,
    /// ...but at least this...
    pub side_min: f32,
    /// ...and at most this.
    pub side_max: f32,
}

impl Default for CropRule {
    fn default() -> Self {
        Self {
            crop: 48,
            side_factor: 2.5,
            side_min: 32.0,
            side_max: 320.0,
        }
    }
}

impl CropRule {
    /// (x0, y0, side) of the square window around `bbox`, frame pixels.
    pub fn window(&self, bbox: [f32; 4]) -> (f32, f32, f32) {
        let longer = (bbox[2] - bbox[0]).max(bbox[3] - bbox[1]);
        let side = (self.side_factor * longer).clamp(self.side_min, self.side_max);
        let (cx, cy) = ((bbox[0] + bbox[2]) * 0.5, (bbox[1] + bbox[3]) * 0.5);
        (cx - side * 0.5, cy - side * 0.5, side)
    }
}

/// One look the verifier takes at each proposal: the crop cut with this side factor,
/// mirrored left to right or not. Several views' probabilities are averaged: on the
/// tuning looks a tighter crop and its mirror image each kept more targets at the same
/// false rate than the training crop alone (docs/DESIGN.md, target detection).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestView {
    /// Replaces the crop rule's `side_factor`.
    pub side_factor: f32,
    /// Columns reversed after cutting.
    pub mirror: bool,
}

/// At most this many views: each costs one more crop per proposal.
pub const MAX_VIEWS: usize = 8;

/// The sidecar's `[config] views` (`[{ side_factor = 2.0, mirror = true }, ...]`), or
/// the one view of `rule` when absent.
pub fn views_from_config(config: &toml::Table, rule: &CropRule) -> Result<Vec<TestView>, String> {
    let Some(value) = config.get("views") else {
        return Ok(vec![TestView {
            side_factor: rule.side_factor,
            mirror: false,
        }]);
    };
    let list = value
        .as_array()
        .ok_or("sidecar [config] views is not an array of { side_factor, mirror } tables")?;
    if list.is_empty() || list.len() > MAX_VIEWS {
        return Err(format!(
            "sidecar [config] views has {} entries, not 1..={MAX_VIEWS}",
            list.len()
        ));
    }
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            let t = v.as_table().ok_or(format!(
                "sidecar [config] views[{i}] is not a {{ side_factor, mirror }} table"
            ))?;
            let side_factor = t
                .get("side_factor")
                .and_then(crate::pipeline::toml_number)
                .filter(|f| f.is_finite() && *f > 0.0)
                .ok_or(format!(
                    "sidecar [config] views[{i}].side_factor is not a positive number"
                ))? as f32;
            let mirror = match t.get("mirror") {
                None => false,
                Some(m) => m.as_bool().ok_or(format!(
                    "sidecar [config] views[{i}].mirror is not true or false"
                ))?,
            };
            Ok(TestView {
                side_factor,
                mirror,
            })
        })
        .collect()
}

/// Reverses each row of a CHW crop (`crop` x `crop` per channel) in place.
pub fn mirror_crop(out: &mut [f32], crop: usize) {
    for row in out.chunks_exact_mut(crop) {
        row.reverse();
    }
}

/// The mean over views of each proposal's probabilities: `probs` is
/// `[views, proposals, width]` (each view's crops one after another), the result
/// `[proposals, width]`.
pub fn average_views(probs: &[f32], views: usize, proposals: usize, width: usize) -> Vec<f32> {
    let per_view = proposals * width;
    let mut mean = vec![0.0f32; per_view];
    for view in probs.chunks_exact(per_view).take(views) {
        for (m, p) in mean.iter_mut().zip(view) {
            *m += p;
        }
    }
    let k = 1.0 / views.max(1) as f32;
    mean.iter_mut().for_each(|m| *m *= k);
    mean
}

/// Cuts the crop around `bbox` from an RGB8 frame into `out` (CHW floats 0..1, `3 *
/// crop * crop` values): bilinear samples at `x0 + (u + 0.5) * side / crop - 0.5`, black
/// outside the frame, rounded to 8 bits as the training crops were.
pub fn cut_crop(
    rgb: &[u8],
    width: usize,
    height: usize,
    bbox: [f32; 4],
    rule: &CropRule,
    out: &mut [f32],
) {
    let n = rule.crop;
    let (x0, y0, side) = rule.window(bbox);
    let step = side / n as f32;
    // Per column (and per row): the two neighbours, each `None` outside the frame, and
    // the weight of the second; the same for every row, so worked out once.
    let taps = |origin: f32, limit: usize| -> Vec<(Option<usize>, Option<usize>, f32)> {
        (0..n)
            .map(|i| {
                let at = origin + (i as f32 + 0.5) * step - 0.5;
                let first = at.floor();
                let inside = |p: f32| (p >= 0.0 && p < limit as f32).then_some(p as usize);
                (inside(first), inside(first + 1.0), at - first)
            })
            .collect()
    };
    let (columns, rows) = (taps(x0, width), taps(y0, height));
    if rgb.len() < width * height * 3 {
        out.iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    let pixel = |x: Option<usize>, y: Option<usize>, c: usize| -> f32 {
        match (x, y) {
            (Some(x), Some(y)) => rgb[(y * width + x) * 3 + c] as f32,
            _ => 0.0,
        }
    };
    for (v, &(y_a, y_b, ay)) in rows.iter().enumerate() {
        for (u, &(x_a, x_b, ax)) in columns.iter().enumerate() {
            for c in 0..3 {
                let top = pixel(x_a, y_a, c) * (1.0 - ax) + pixel(x_b, y_a, c) * ax;
                let bottom = pixel(x_a, y_b, c) * (1.0 - ax) + pixel(x_b, y_b, c) * ax;
                let value = (top * (1.0 - ay) + bottom * ay).round_ties_even();
                out[c * n * n + v * n + u] = value.clamp(0.0, 255.0) * (1.0 / 255.0);
            }
        }
    }
}

/// Each proposal re-classed by the verifier: its most likely target class (background,
/// the last of `classes + 1` probabilities, is never picked) scored by that probability
/// times the proposal's own (first-stage) score to `power`: the first stage saw the
/// whole frame, the verifier the crop, and on the validation looks the product kept more
/// targets at the same false rate than the verifier's probability alone (0 leaves it
/// out). `probs` is `[hits.len(), classes + 1]`.
pub fn reclass(hits: &[TargetHit], probs: &[f32], classes: usize, power: f32) -> Vec<TargetHit> {
    let row = classes + 1;
    hits.iter()
        .zip(probs.chunks_exact(row))
        .map(|(hit, p)| {
            let (class_index, score) = p[..classes].iter().copied().enumerate().fold(
                (0, f32::NEG_INFINITY),
                |best, (i, v)| {
                    if v > best.1 { (i, v) } else { best }
                },
            );
            let first = if power == 0.0 {
                1.0
            } else {
                hit.score.clamp(0.0, 1.0).powf(power)
            };
            let score = score * first;
            TargetHit {
                class_index,
                score: if score.is_nan() { 0.0 } else { score },
                bbox: hit.bbox,
            }
        })
        .collect()
}

/// One hit per object whatever its class: best score first, a hit whose centre lies in a
/// kept hit's box, or that overlaps one at IoU >= 0.3, is dropped. (The first stage has a
/// heatmap per class, so a phone also peaks in the remote's.)
pub fn suppress_duplicates(mut hits: Vec<TargetHit>) -> Vec<TargetHit> {
    hits.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<TargetHit> = Vec::with_capacity(hits.len());
    for hit in hits {
        let b = hit.bbox;
        let (cx, cy) = ((b[0] + b[2]) * 0.5, (b[1] + b[3]) * 0.5);
        let duplicate = kept.iter().any(|k| {
            let a = k.bbox;
            (a[0] <= cx && cx <= a[2] && a[1] <= cy && cy <= a[3]) || iou(&a, &b) >= 0.3
        });
        if !duplicate {
            kept.push(hit);
        }
    }
    kept
}

/// The loaded verifier with its checked sidecar.
pub struct TargetVerifier {
    model: ModelSession,
    rule: CropRule,
    /// The looks at each proposal whose probabilities are averaged (one, the crop rule's,
    /// when the sidecar names none).
    pub views: Vec<TestView>,
    classes: usize,
    /// First-stage peak threshold of its proposals.
    pub proposal_threshold: f32,
    /// At most this many proposals per frame, best first.
    pub max_proposals: usize,
    /// A hit's score is the verifier's probability times its proposal's score to this
    /// power (sidecar `[thresholds] proposal_score_power`; 0, the verifier's alone, when
    /// absent).
    pub proposal_score_power: f32,
    /// Final score threshold per class, from the sidecar.
    pub class_thresholds: Vec<f32>,
    buffer: Vec<f32>,
}

impl TargetVerifier {
    const OUTPUTS: &'static [&'static str] = &["probs"];

    /// Loads the verifier at `path`; its sidecar's classes must be `detector_classes`
    /// in order, then `background`.
    pub fn load(
        path: &Path,
        detector_classes: &[String],
        intra_threads: usize,
    ) -> Result<Self, PerceptionError> {
        let path = crate::pipeline::resolve_model_path(path);
        let model = crate::pipeline::load_model(&path, intra_threads, Self::OUTPUTS)?;
        let mut expected = detector_classes.to_vec();
        expected.push("background".into());
        if model.sidecar.classes != expected {
            return Err(model_error(
                &path,
                format!(
                    "sidecar classes {:?} are not the target detector's {:?} and `background`",
                    model.sidecar.classes, detector_classes
                ),
            ));
        }
        let get = |key: &str| crate::pipeline::config_f64(&model.sidecar, key);
        let base = CropRule::default();
        let rule = CropRule {
            crop: get("crop").map_or(base.crop, |v| v as usize),
            side_factor: get("side_factor").map_or(base.side_factor, |v| v as f32),
            side_min: get("side_min").map_or(base.side_min, |v| v as f32),
            side_max: get("side_max").map_or(base.side_max, |v| v as f32),
        };
        let usable =
            (4..=256).contains(&rule.crop) && rule.side_min > 0.0 && rule.side_max >= rule.side_min;
        if !usable {
            return Err(model_error(
                &path,
                format!("sidecar [config] crop rule {rule:?} is not usable"),
            ));
        }
        let views =
            views_from_config(&model.sidecar.config, &rule).map_err(|m| model_error(&path, m))?;
        let classes = detector_classes.len();
        let class_thresholds: Vec<f32> = match model.sidecar.threshold_list("class_thresholds") {
            Some(list) if list.len() == classes => list.iter().map(|v| *v as f32).collect(),
            Some(list) => {
                return Err(model_error(
                    &path,
                    format!(
                        "sidecar [thresholds] class_thresholds has {} values for {classes} classes",
                        list.len()
                    ),
                ));
            }
            None => vec![0.5; classes],
        };
        let proposal_threshold = model
            .sidecar
            .threshold_f64("proposal_threshold")
            .unwrap_or(0.12) as f32;
        let max_proposals = model
            .sidecar
            .threshold_f64("max_proposals")
            .unwrap_or(24.0)
            .clamp(1.0, 256.0) as usize;
        let proposal_score_power = model
            .sidecar
            .threshold_f64("proposal_score_power")
            .unwrap_or(0.0) as f32;
        if !(0.0..=4.0).contains(&proposal_score_power) {
            return Err(model_error(
                &path,
                format!(
                    "sidecar [thresholds] proposal_score_power {proposal_score_power} is not within 0..=4"
                ),
            ));
        }
        Ok(Self {
            model,
            rule,
            views,
            classes,
            proposal_threshold,
            max_proposals,
            proposal_score_power,
            class_thresholds,
            buffer: Vec::new(),
        })
    }

    /// The sidecar's `[metrics]`: what the verifier achieved where its thresholds were
    /// chosen.
    pub fn metrics(&self) -> &toml::Table {
        &self.model.sidecar.metrics
    }

    /// The best `max_proposals` of the first stage's peaks, re-classed, one per object,
    /// with each class's `thresholds` applied.
    pub fn verify(
        &mut self,
        frame: &RgbdFrame,
        mut proposals: Vec<TargetHit>,
        thresholds: &[f32],
    ) -> Result<Vec<TargetHit>, PerceptionError> {
        // Stable: equal scores keep the first stage's order (class, then row-major).
        proposals.sort_by(|a, b| b.score.total_cmp(&a.score));
        proposals.truncate(self.max_proposals);
        if proposals.is_empty() {
            return Ok(proposals);
        }
        let (w, h) = (
            frame.intrinsics.width as usize,
            frame.intrinsics.height as usize,
        );
        let n = proposals.len();
        let per = 3 * self.rule.crop * self.rule.crop;
        self.buffer.clear();
        self.buffer.resize(per * n * self.views.len(), 0.0);
        let mut crops = self.buffer.chunks_exact_mut(per);
        for view in &self.views {
            let rule = CropRule {
                side_factor: view.side_factor,
                ..self.rule
            };
            for (hit, out) in proposals.iter().zip(crops.by_ref()) {
                cut_crop(&frame.rgb, w, h, hit.bbox, &rule, out);
                if view.mirror {
                    mirror_crop(out, rule.crop);
                }
            }
        }
        let path = self.model.model_path.clone();
        let shape = [n * self.views.len(), 3, self.rule.crop, self.rule.crop];
        let tensor = Tensor::from_array((shape, std::mem::take(&mut self.buffer)))
            .map_err(|e| model_error(&path, e))?;
        let outputs = self
            .model
            .session
            .run(garvey_onnx::ort::inputs!["crops" => tensor])
            .map_err(|e| model_error(&path, e))?;
        let (_, probs) =
            output_tensor::<f32>(&outputs, "probs", &path).map_err(|e| model_error(&path, e))?;
        let width = self.classes + 1;
        if probs.len() != n * self.views.len() * width {
            return Err(PerceptionError::ModelOutput {
                name: "probs".into(),
                message: format!(
                    "{} values for {} crops of {} classes and background",
                    probs.len(),
                    n * self.views.len(),
                    self.classes
                ),
            });
        }
        let probs = average_views(probs, self.views.len(), n, width);
        let hits = suppress_duplicates(reclass(
            &proposals,
            &probs,
            self.classes,
            self.proposal_score_power,
        ));
        Ok(hits
            .into_iter()
            .filter(|hit| {
                let t = thresholds.get(hit.class_index).or(thresholds.last());
                t.is_some_and(|t| hit.score >= *t)
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(class_index: usize, score: f32, bbox: [f32; 4]) -> TargetHit {
        TargetHit {
            class_index,
            score,
            bbox,
        }
    }

    #[test]
    fn the_window_is_the_box_longer_side_times_the_factor_within_its_bounds() {
        let rule = CropRule::default();
        assert_eq!(
            rule.window([100.0, 100.0, 120.0, 110.0]),
            (85.0, 80.0, 50.0)
        );
        // Tiny boxes get the minimum, huge ones the maximum.
        assert_eq!(rule.window([10.0, 10.0, 12.0, 12.0]).2, 32.0);
        assert_eq!(rule.window([0.0, 0.0, 400.0, 100.0]).2, 320.0);
    }

    #[test]
    fn a_crop_samples_the_frame_and_is_black_outside_it() {
        // A 4x4 frame: the left half red, the right half green.
        let (w, h) = (4usize, 4usize);
        let mut rgb = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                rgb[(y * w + x) * 3 + if x < 2 { 0 } else { 1 }] = 200;
            }
        }
        // A window of exactly the frame: 4 model pixels over 4 frame pixels.
        let rule = CropRule {
            crop: 4,
            side_factor: 1.0,
            side_min: 4.0,
            side_max: 4.0,
        };
        let mut out = vec![0.0; 3 * 16];
        cut_crop(&rgb, w, h, [0.0, 0.0, 4.0, 4.0], &rule, &mut out);
        let red = &out[..16];
        let green = &out[16..32];
        assert!((red[0] - 200.0 / 255.0).abs() < 1e-6 && red[3] == 0.0);
        assert!(green[0] == 0.0 && (green[3] - 200.0 / 255.0).abs() < 1e-6);
        // A window mostly off the frame's left edge is black there, with no panic.
        cut_crop(&rgb, w, h, [-10.0, -10.0, -6.0, -6.0], &rule, &mut out);
        assert!(out.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn views_come_from_the_sidecar_or_are_the_crop_rule_alone() {
        let rule = CropRule::default();
        let none = toml::Table::new();
        assert_eq!(
            views_from_config(&none, &rule).unwrap(),
            vec![TestView {
                side_factor: 2.5,
                mirror: false
            }]
        );
        let two: toml::Table =
            toml::from_str("views = [{ side_factor = 2 }, { side_factor = 2.0, mirror = true }]")
                .unwrap();
        let views = views_from_config(&two, &rule).unwrap();
        assert_eq!(views.len(), 2);
        assert!(!views[0].mirror && views[1].mirror && views[0].side_factor == 2.0);
        for (bad, says) in [
            ("views = []", "views has 0 entries"),
            ("views = [2.0]", "views[0] is not a"),
            ("views = [{ side_factor = -1.0 }]", "views[0].side_factor"),
            (
                "views = [{ side_factor = 2.0, mirror = 1 }]",
                "views[0].mirror",
            ),
        ] {
            let table: toml::Table = toml::from_str(bad).unwrap();
            let e = views_from_config(&table, &rule).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn a_mirrored_crop_is_the_crop_reversed_left_to_right() {
        // A 2x2 crop: rows [1, 2] and [3, 4] in each of its three channels.
        let mut out: Vec<f32> = (0..3).flat_map(|_| [1.0, 2.0, 3.0, 4.0]).collect();
        mirror_crop(&mut out, 2);
        assert_eq!(&out[..4], &[2.0, 1.0, 4.0, 3.0]);
        assert_eq!(&out[8..], &[2.0, 1.0, 4.0, 3.0]);
    }

    #[test]
    fn the_views_probabilities_are_averaged_per_proposal() {
        // Two views of two proposals, three probabilities each.
        let probs = [
            0.2, 0.2, 0.6, 1.0, 0.0, 0.0, // view 1
            0.4, 0.4, 0.2, 0.0, 1.0, 0.0, // view 2
        ];
        let mean = average_views(&probs, 2, 2, 3);
        let want = [0.3, 0.3, 0.4, 0.5, 0.5, 0.0];
        assert!(
            mean.iter().zip(want).all(|(m, w)| (m - w).abs() < 1e-6),
            "{mean:?}"
        );
        assert_eq!(average_views(&probs[..6], 1, 2, 3), probs[..6].to_vec());
    }

    #[test]
    fn reclass_takes_the_best_target_never_background() {
        let hits = [hit(3, 0.2, [0.0, 0.0, 4.0, 4.0])];
        // Background most likely, then class 1.
        let probs = [0.05, 0.3, 0.05, 0.0, 0.0, 0.0, 0.6];
        let out = reclass(&hits, &probs, 6, 0.0);
        assert_eq!(out[0].class_index, 1);
        assert_eq!(out[0].score, 0.3);
        assert_eq!(out[0].bbox, hits[0].bbox);
    }

    /// With a power, the proposal's own score weighs in: 0.3 * 0.0625^0.5 = 0.075.
    #[test]
    fn reclass_weighs_in_the_first_stage_score_to_the_power() {
        let hits = [hit(3, 0.0625, [0.0, 0.0, 4.0, 4.0])];
        let probs = [0.05, 0.3, 0.05, 0.0, 0.0, 0.0, 0.6];
        let out = reclass(&hits, &probs, 6, 0.5);
        assert_eq!(out[0].class_index, 1);
        assert!((out[0].score - 0.075).abs() < 1e-6);
        assert_eq!(reclass(&hits, &probs, 6, 0.0)[0].score, 0.3);
    }

    #[test]
    fn one_hit_survives_per_object_whatever_its_class() {
        let hits = vec![
            hit(1, 0.6, [10.0, 10.0, 30.0, 20.0]),
            // The same phone seen by the remote's heatmap, centre inside the first box.
            hit(3, 0.9, [12.0, 11.0, 28.0, 19.0]),
            // Another object beside it.
            hit(1, 0.7, [50.0, 10.0, 70.0, 20.0]),
        ];
        let kept = suppress_duplicates(hits);
        assert_eq!(kept.len(), 2);
        assert_eq!(kept[0].score, 0.9);
        assert_eq!(kept[1].bbox[0], 50.0);
    }
}
