//! The search-target detector: a small fully-convolutional CenterNet
//! (`assets/models/target_detector.onnx`, trained by `training/targets/`) run at the
//! camera's native resolution, so a key ring 2 m away keeps its 15-30 pixels instead of
//! the few it has at the furniture detector's 320x240.
//!
//! Per frame: the whole frame, zero-padded to the model's multiple of 16, goes through
//! one session run; [`decode_peaks`] keeps the local maxima of each class heatmap above
//! a low threshold, and the verifier ([`crate::target_verifier`]) keeps those it
//! confirms on a closer crop, one per object; [`lift_target`] puts each box
//! into the map from the median valid depth inside it. The 3D detections then go through
//! the same fusion as furniture, and a target counts as found only once fusion has
//! confirmed it over frames (see `docs/DESIGN.md`, "Finding the target").

use crate::detector::Detection3d;
use crate::error::PerceptionError;
use crate::target_verifier::TargetVerifier;
use garvey_core::ecs::RgbdFrame;
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::{ObjectClassId, ObjectKind, Taxonomy};
use garvey_onnx::ort::value::Tensor;
use garvey_onnx::{ModelSession, output_tensor};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Settings of the target detector (`perception = { use = "onnx", targets = { ... } }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetDetectorConfig {
    /// The model; relative paths are tried from the working directory, then from the
    /// garvey source tree.
    pub model: PathBuf,
    /// Score threshold of a hit (the verifier's probability when there is a verifier, else
    /// the peak's); `None` takes the sidecar's per class (chosen on validation looks for at
    /// most 1 false target of the class per 100 looks).
    pub score_threshold: Option<f32>,
    /// The second stage that looks again at each low-threshold peak
    /// ([`crate::target_verifier`]); `None` runs the first stage alone at its own
    /// thresholds. Relative paths resolve as `model` does.
    pub verifier: Option<PathBuf>,
    /// Depth beyond this is not used to place a target, metres.
    pub max_depth_m: f32,
    /// Threads inside one ONNX operator.
    pub intra_threads: usize,
    /// The detector runs on at most this many frames a second and skips the rest (`None`:
    /// every frame). Its 25-35 ms a frame on 2 cores, on every frame of a 15 Hz camera,
    /// pushed the robot's tick past the frame period and frames queued up; 5 Hz is the
    /// simulated camera's rate, and a close look holds the camera still for seconds.
    pub max_rate_hz: Option<f32>,
}

impl Default for TargetDetectorConfig {
    fn default() -> Self {
        Self {
            model: PathBuf::from("assets/models/target_detector.onnx"),
            score_threshold: None,
            verifier: Some(PathBuf::from("assets/models/target_verifier.onnx")),
            max_depth_m: 6.0,
            intra_threads: 2,
            max_rate_hz: Some(5.0),
        }
    }
}

/// Whether a rate-limited stage runs on a frame at `now_s`, having last run at `last_s`:
/// at least 0.8 of the period since (so a camera at exactly the rate, with jitter, keeps
/// every frame, and a 15 Hz one gives every third to a 5 Hz stage). A clock that went
/// back (a replay started again) runs it.
pub fn rate_limit_due(last_s: Option<f64>, now_s: f64, max_rate_hz: Option<f32>) -> bool {
    match (last_s, max_rate_hz) {
        (Some(last), Some(rate)) => now_s < last || now_s - last >= 0.8 / rate as f64,
        _ => true,
    }
}

/// One target found in the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetHit {
    /// Index into the model's classes.
    pub class_index: usize,
    /// Heatmap peak, 0..1.
    pub score: f32,
    /// x1 y1 x2 y2, pixels of the full frame.
    pub bbox: [f32; 4],
}

/// What a model's heatmap layout is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadShape {
    /// Classes (heatmap channels).
    pub classes: usize,
    /// Output rows.
    pub rows: usize,
    /// Output columns.
    pub cols: usize,
    /// Input pixels per output cell.
    pub stride: f32,
}

/// Local maxima (3x3, per class) of the heatmap at or above the class's threshold
/// (`thresholds[class]`, the last one for classes beyond), with their boxes in input
/// pixels. `heat` is `[classes, rows, cols]`, `size` and `offset` `[2, rows, cols]`
/// (width/height in pixels; x/y sub-cell offsets).
pub fn decode_peaks(
    heat: &[f32],
    size: &[f32],
    offset: &[f32],
    shape: HeadShape,
    thresholds: &[f32],
) -> Vec<TargetHit> {
    let HeadShape {
        classes,
        rows,
        cols,
        stride,
    } = shape;
    let plane = rows * cols;
    let mut hits = Vec::new();
    if heat.len() < classes * plane || size.len() < 2 * plane || offset.len() < 2 * plane {
        return hits;
    }
    for c in 0..classes {
        let Some(&threshold) = thresholds.get(c).or(thresholds.last()) else {
            return hits;
        };
        let h = &heat[c * plane..(c + 1) * plane];
        for y in 0..rows {
            for x in 0..cols {
                let v = h[y * cols + x];
                // NaN scores fail this too.
                if v.is_nan() || v < threshold {
                    continue;
                }
                let is_peak = (y.saturating_sub(1)..(y + 2).min(rows)).all(|ny| {
                    (x.saturating_sub(1)..(x + 2).min(cols)).all(|nx| h[ny * cols + nx] <= v)
                });
                if !is_peak {
                    continue;
                }
                let i = y * cols + x;
                let cx = (x as f32 + offset[i]) * stride;
                let cy = (y as f32 + offset[plane + i]) * stride;
                let (w, hh) = (size[i].max(1.0), size[plane + i].max(1.0));
                hits.push(TargetHit {
                    class_index: c,
                    score: v,
                    bbox: [cx - w * 0.5, cy - hh * 0.5, cx + w * 0.5, cy + hh * 0.5],
                });
            }
        }
    }
    hits
}

/// The map box of a target seen at `bbox`: the median valid depth of the box's central
/// half, back-projected at the box centre, with `size` (length, width, height). `None`
/// when the box is outside the image or holds no valid depth nearer than `max_depth_m`.
pub fn lift_target(
    frame: &RgbdFrame,
    bbox: [f32; 4],
    size: Vec3,
    max_depth_m: f32,
) -> Option<(OrientedBox, OrientedBox)> {
    let k = &frame.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    if frame.depth_m.len() != w * h || !bbox.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (cx, cy) = ((bbox[0] + bbox[2]) * 0.5, (bbox[1] + bbox[3]) * 0.5);
    let (hw, hh) = (
        ((bbox[2] - bbox[0]) * 0.25).max(1.0),
        ((bbox[3] - bbox[1]) * 0.25).max(1.0),
    );
    let clamp = |v: f32, n: usize| (v.floor().max(0.0) as usize).min(n);
    let (x0, x1) = (clamp(cx - hw, w), clamp(cx + hw + 1.0, w));
    let (y0, y1) = (clamp(cy - hh, h), clamp(cy + hh + 1.0, h));
    let mut depths: Vec<f32> = (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .map(|(x, y)| frame.depth_m[y * w + x])
        .filter(|d| d.is_finite() && *d > 0.05 && *d <= max_depth_m)
        .collect();
    if depths.is_empty() {
        return None;
    }
    let mid = depths.len() / 2;
    let (_, &mut d, _) = depths.select_nth_unstable_by(mid, f32::total_cmp);
    let optical = Vec3::new((cx - k.cx) * d / k.fx, (cy - k.cy) * d / k.fy, d);
    let map_from_optical = frame.frames.map_from_optical();
    let centre_map = map_from_optical.transform_point(optical);
    let box_map = OrientedBox::new(centre_map, size, 0.0);
    let upright = frame.frames.map_from_upright_depth().inverse();
    Some((box_map.transformed(&upright), box_map))
}

/// RGB8 `width` x `height` into `buf` as CHW floats 0..1, zero-padded right and below to
/// multiples of `multiple`; returns the padded (width, height).
pub fn padded_chw(
    rgb: &[u8],
    width: usize,
    height: usize,
    multiple: usize,
    buf: &mut Vec<f32>,
) -> (usize, usize) {
    let (cw, ch) = (
        width.div_ceil(multiple) * multiple,
        height.div_ceil(multiple) * multiple,
    );
    buf.clear();
    buf.resize(3 * cw * ch, 0.0);
    let plane = cw * ch;
    for (y, row) in rgb.chunks_exact(width * 3).take(height).enumerate() {
        for (x, px) in row.chunks_exact(3).enumerate() {
            for (c, v) in px.iter().enumerate() {
                buf[c * plane + y * cw + x] = *v as f32 * (1.0 / 255.0);
            }
        }
    }
    (cw, ch)
}

/// The loaded model with its checked sidecar.
pub struct TargetDetector {
    model: ModelSession,
    classes: Vec<ObjectClassId>,
    sizes: Vec<Vec3>,
    stride: usize,
    multiple: usize,
    /// Final score threshold per class.
    thresholds: Vec<f32>,
    /// The second stage, with the first stage's peak threshold for it.
    verifier: Option<TargetVerifier>,
    config: TargetDetectorConfig,
    buffer: Vec<f32>,
    /// A frame size already refused (said once, then skipped quietly).
    refused: Option<(u32, u32)>,
    /// The stamp of the last frame the detector ran on (`max_rate_hz`).
    last_run_s: Option<f64>,
}

/// A sidecar's `[metrics.recall_by_class]`, the entries that are recalls (0..=1).
pub fn recall_by_class(metrics: &toml::Table) -> BTreeMap<String, f32> {
    let Some(table) = metrics.get("recall_by_class").and_then(|t| t.as_table()) else {
        return BTreeMap::new();
    };
    table
        .iter()
        .filter_map(|(class, v)| {
            let r = crate::pipeline::toml_number(v)?;
            (0.0..=1.0).contains(&r).then(|| (class.clone(), r as f32))
        })
        .collect()
}

pub(crate) fn model_error(path: &Path, message: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Model {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Typical size (length, width, height) of each target class, metres: the box fusion
/// gets, since a few pixels of a key ring say nothing about its extent.
fn target_size(name: &str) -> Vec3 {
    match name {
        "keys" => Vec3::new(0.08, 0.05, 0.02),
        "phone" => Vec3::new(0.15, 0.075, 0.01),
        "wallet" => Vec3::new(0.11, 0.09, 0.02),
        "remote" => Vec3::new(0.19, 0.05, 0.02),
        "glasses" => Vec3::new(0.14, 0.1, 0.04),
        "mug" => Vec3::new(0.11, 0.09, 0.1),
        _ => Vec3::splat(0.1),
    }
}

impl TargetDetector {
    /// The outputs the peak decoding reads.
    const OUTPUTS: &'static [&'static str] = &["heatmap", "size", "offset"];

    /// Loads the model; refuses a sidecar class that is not a target of the taxonomy,
    /// naming the model and the class.
    pub fn load(
        config: &TargetDetectorConfig,
        taxonomy: &Taxonomy,
    ) -> Result<Self, PerceptionError> {
        let path = crate::pipeline::resolve_model_path(&config.model);
        if let Some(rate) = config.max_rate_hz
            && !(rate.is_finite() && rate > 0.0)
        {
            return Err(model_error(
                &path,
                format!(
                    "targets.max_rate_hz must be a positive number of frames a second, not {rate}"
                ),
            ));
        }
        let model = crate::pipeline::load_model(&path, config.intra_threads, Self::OUTPUTS)?;
        let mut classes = Vec::new();
        let mut sizes = Vec::new();
        for name in &model.sidecar.classes {
            let id = taxonomy.object_id(name).map_err(|e| {
                model_error(
                    &path,
                    format!("sidecar class `{name}` is not in the taxonomy: {e}"),
                )
            })?;
            if taxonomy.object(id).kind != ObjectKind::Target {
                return Err(model_error(
                    &path,
                    format!("sidecar class `{name}` is not a search target in the taxonomy"),
                ));
            }
            classes.push(id);
            sizes.push(target_size(name));
        }
        if classes.is_empty() {
            return Err(model_error(&path, "sidecar lists no classes"));
        }
        let get = |key: &str| crate::pipeline::config_f64(&model.sidecar, key);
        let stride = get("stride").unwrap_or(4.0) as usize;
        let multiple = get("crop_multiple").unwrap_or(16.0) as usize;
        if stride == 0 || multiple == 0 || !multiple.is_multiple_of(stride) {
            return Err(model_error(
                &path,
                format!("sidecar [config] stride {stride} and crop_multiple {multiple} do not fit"),
            ));
        }
        let verifier = match &config.verifier {
            Some(p) => Some(TargetVerifier::load(
                p,
                &model.sidecar.classes,
                config.intra_threads,
            )?),
            None => None,
        };
        // One threshold from the mission file, else the verifier's per class, else the
        // detector sidecar's per class, else its one.
        let single = model
            .sidecar
            .threshold_f64("score_threshold")
            .map(|v| v as f32)
            .unwrap_or(0.5);
        let thresholds: Vec<f32> = match (
            config.score_threshold,
            model.sidecar.threshold_list("class_thresholds"),
        ) {
            (Some(t), _) => vec![t; classes.len()],
            (None, _) if verifier.is_some() => verifier
                .as_ref()
                .map(|v| v.class_thresholds.clone())
                .unwrap_or_default(),
            (None, Some(list)) if list.len() == classes.len() => {
                list.iter().map(|v| *v as f32).collect()
            }
            (None, Some(list)) => {
                return Err(model_error(
                    &path,
                    format!(
                        "sidecar [thresholds] class_thresholds has {} values for {} classes",
                        list.len(),
                        classes.len()
                    ),
                ));
            }
            (None, None) => vec![single; classes.len()],
        };
        Ok(Self {
            model,
            classes,
            sizes,
            stride,
            multiple,
            thresholds,
            verifier,
            config: config.clone(),
            buffer: Vec::new(),
            refused: None,
            last_run_s: None,
        })
    }

    /// Whether the detector runs on the frame stamped `stamp_s` (`max_rate_hz`); a `true`
    /// counts as a run.
    pub fn due(&mut self, stamp_s: f64) -> bool {
        let due = rate_limit_due(self.last_run_s, stamp_s, self.config.max_rate_hz);
        if due {
            self.last_run_s = Some(stamp_s);
        }
        due
    }

    /// The model's file name.
    pub fn model_name(&self) -> String {
        self.model
            .model_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The measured per-look recall by class that the detector's last stage reports (the
    /// verifier's sidecar `[metrics.recall_by_class]` when it has one, else the first
    /// stage's); values that are not numbers in 0..=1 are left out.
    pub fn measured_recall(&self) -> BTreeMap<String, f32> {
        let metrics = match &self.verifier {
            Some(v) => v.metrics(),
            None => &self.model.sidecar.metrics,
        };
        recall_by_class(metrics)
    }

    /// The classes the model detects.
    pub fn classes(&self) -> &[ObjectClassId] {
        &self.classes
    }

    /// The peak thresholds in use, per class.
    pub fn thresholds(&self) -> &[f32] {
        &self.thresholds
    }

    /// 2D hits in a frame (full-frame pixels) and the session time in ms.
    pub fn detect_2d(
        &mut self,
        frame: &RgbdFrame,
    ) -> Result<(Vec<TargetHit>, f64), PerceptionError> {
        let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
        if (w as usize) < self.multiple || (h as usize) < self.multiple || w > 4096 || h > 4096 {
            let path = self.model.model_path.clone();
            if self.refused == Some((w, h)) {
                return Ok((Vec::new(), 0.0));
            }
            self.refused = Some((w, h));
            return Err(model_error(
                &path,
                format!(
                    "cannot take {w}x{h} frames: each side must be {}..=4096 pixels",
                    self.multiple
                ),
            ));
        }
        crate::image_prep::validate_frame(frame)?;
        let (cw, ch) = padded_chw(
            &frame.rgb,
            w as usize,
            h as usize,
            self.multiple,
            &mut self.buffer,
        );
        let started = Instant::now();
        let path = self.model.model_path.clone();
        let tensor = Tensor::from_array(([1usize, 3, ch, cw], std::mem::take(&mut self.buffer)))
            .map_err(|e| model_error(&path, e))?;
        let outputs = self
            .model
            .session
            .run(garvey_onnx::ort::inputs!["image" => tensor])
            .map_err(|e| model_error(&path, e))?;
        let (_, heat) =
            output_tensor::<f32>(&outputs, "heatmap", &path).map_err(|e| model_error(&path, e))?;
        let (_, size) =
            output_tensor::<f32>(&outputs, "size", &path).map_err(|e| model_error(&path, e))?;
        let (_, offset) =
            output_tensor::<f32>(&outputs, "offset", &path).map_err(|e| model_error(&path, e))?;
        let shape = HeadShape {
            classes: self.classes.len(),
            rows: ch / self.stride,
            cols: cw / self.stride,
            stride: self.stride as f32,
        };
        if heat.len() != shape.classes * shape.rows * shape.cols {
            return Err(PerceptionError::ModelOutput {
                name: "heatmap".into(),
                message: format!(
                    "{} values for {} classes at {}x{}",
                    heat.len(),
                    shape.classes,
                    shape.cols,
                    shape.rows
                ),
            });
        }
        let peak_thresholds = match &self.verifier {
            Some(v) => vec![v.proposal_threshold; shape.classes],
            None => self.thresholds.clone(),
        };
        let mut hits = decode_peaks(heat, size, offset, shape, &peak_thresholds);
        drop(outputs);
        // Peaks in the padding are dropped.
        hits.retain(|hit| {
            let (cx, cy) = (
                (hit.bbox[0] + hit.bbox[2]) * 0.5,
                (hit.bbox[1] + hit.bbox[3]) * 0.5,
            );
            cx < w as f32 && cy < h as f32
        });
        if let Some(verifier) = &mut self.verifier {
            hits = verifier.verify(frame, hits, &self.thresholds)?;
        }
        let ms = started.elapsed().as_secs_f64() * 1e3;
        Ok((hits, ms))
    }

    /// 3D target detections of a frame; hits without valid depth are dropped and counted.
    pub fn detect(
        &mut self,
        frame: &RgbdFrame,
    ) -> Result<(Vec<Detection3d>, usize, f64), PerceptionError> {
        let (hits, ms) = self.detect_2d(frame)?;
        let mut out = Vec::with_capacity(hits.len());
        let mut no_depth = 0;
        for hit in hits {
            let size = self.sizes[hit.class_index];
            match lift_target(frame, hit.bbox, size, self.config.max_depth_m) {
                Some((upright, map)) => out.push(Detection3d {
                    class: self.classes[hit.class_index],
                    score: hit.score,
                    bbox_2d: Some(hit.bbox),
                    box_upright_depth: upright,
                    box_map: map,
                }),
                None => no_depth += 1,
            }
        }
        Ok((out, no_depth, ms))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};

    fn shape(rows: usize, cols: usize) -> HeadShape {
        HeadShape {
            classes: 2,
            rows,
            cols,
            stride: 4.0,
        }
    }

    #[test]
    fn the_measured_recall_is_the_sidecars_recalls_by_class() {
        let metrics: toml::Table = toml::from_str(
            "recall = 0.5\n[recall_by_class]\nkeys = 0.31\nphone = 1\nmug = 1.5\nwallet = \"high\"",
        )
        .unwrap();
        let recall = recall_by_class(&metrics);
        assert_eq!(recall.len(), 2, "{recall:?}");
        assert_eq!(recall["keys"], 0.31);
        assert_eq!(recall["phone"], 1.0);
        assert!(recall_by_class(&toml::Table::new()).is_empty());
    }

    #[test]
    fn a_rate_limited_detector_takes_every_frame_at_its_rate_and_every_third_at_three_times_it() {
        let taken = |camera_hz: f64, limit: Option<f32>| {
            let mut last = None;
            (0..30)
                .filter(|i| {
                    // Stamps with a little jitter, as a real camera's.
                    let t = *i as f64 / camera_hz + if i % 2 == 0 { 0.003 } else { -0.003 };
                    let due = rate_limit_due(last, t, limit);
                    if due {
                        last = Some(t);
                    }
                    due
                })
                .count()
        };
        assert_eq!(taken(5.0, Some(5.0)), 30);
        assert_eq!(taken(15.0, Some(5.0)), 10);
        assert_eq!(taken(15.0, None), 30);
        // A clock that went back (a replay started again) runs it at once.
        assert!(rate_limit_due(Some(10.0), 2.0, Some(5.0)));
        assert!(rate_limit_due(None, 0.0, Some(5.0)));
    }

    #[test]
    fn peaks_are_local_maxima_above_the_threshold_with_their_boxes() {
        let (rows, cols) = (4, 5);
        let plane = rows * cols;
        let mut heat = vec![0.0; 2 * plane];
        heat[cols + 1] = 0.9; // class 0 at (1, 1)
        heat[cols + 2] = 0.8; // its neighbour: not a peak
        heat[plane + 3 * cols + 4] = 0.6; // class 1 at (4, 3), on the edge
        heat[plane] = 0.3; // below the threshold
        let mut size = vec![8.0; 2 * plane];
        size[plane + cols + 1] = 4.0;
        let mut offset = vec![0.5; 2 * plane];
        offset[cols + 1] = 0.25;
        let hits = decode_peaks(&heat, &size, &offset, shape(rows, cols), &[0.5]);
        assert_eq!(hits.len(), 2, "{hits:?}");
        assert_eq!(hits[0].class_index, 0);
        assert_eq!(hits[0].bbox, [1.0, 4.0, 9.0, 8.0]);
        assert_eq!(hits[1].class_index, 1);
        assert_eq!(hits[1].score, 0.6);
    }

    #[test]
    fn a_frame_is_padded_to_the_multiple_in_chw_order() {
        let rgb: Vec<u8> = (0..3 * 2 * 3).map(|i| i as u8).collect(); // 3 x 2 pixels
        let mut buf = Vec::new();
        assert_eq!(padded_chw(&rgb, 3, 2, 4, &mut buf), (4, 4));
        assert_eq!(buf.len(), 3 * 16);
        // Pixel (x 1, y 1) is bytes 12..15; green lands in plane 1, row 1, column 1.
        assert!((buf[16 + 4 + 1] - 13.0 / 255.0).abs() < 1e-6, "{}", buf[21]);
        assert_eq!(buf[3], 0.0, "padding is zero");
    }

    #[test]
    fn short_outputs_give_no_peaks_and_no_panic() {
        assert!(decode_peaks(&[1.0], &[], &[], shape(4, 4), &[0.1]).is_empty());
    }

    fn frame(depth: f32) -> RgbdFrame {
        let k = CameraIntrinsics::zed2_like(64, 48);
        RgbdFrame {
            stamp_s: 0.0,
            intrinsics: k,
            frames: CameraFrames::new(Pose2::new(1.0, 2.0, 0.0), &CameraMount::default(), 0.0, 0.0),
            rgb: vec![0; 64 * 48 * 3],
            depth_m: vec![depth; 64 * 48],
        }
    }

    #[test]
    fn a_box_is_lifted_along_its_ray_to_the_median_depth() {
        let f = frame(2.0);
        let k = f.intrinsics;
        let b = [k.cx - 2.0, k.cy - 2.0, k.cx + 2.0, k.cy + 2.0];
        let (_, map) = lift_target(&f, b, Vec3::splat(0.1), 6.0).unwrap();
        // Straight ahead of a level camera at x = 1.3, 1.2 m up.
        assert!(
            (map.center - Vec3::new(3.3, 2.0, 1.2)).length() < 0.02,
            "{map:?}"
        );
    }

    #[test]
    fn no_valid_depth_or_a_box_outside_the_image_gives_no_detection() {
        let f = frame(f32::NAN);
        assert!(lift_target(&f, [10.0, 10.0, 14.0, 14.0], Vec3::splat(0.1), 6.0).is_none());
        let g = frame(2.0);
        assert!(lift_target(&g, [500.0, 500.0, 510.0, 510.0], Vec3::splat(0.1), 6.0).is_none());
        assert!(lift_target(&g, [f32::NAN, 0.0, 1.0, 1.0], Vec3::splat(0.1), 6.0).is_none());
        // Beyond the depth limit.
        assert!(lift_target(&g, [10.0, 10.0, 14.0, 14.0], Vec3::splat(0.1), 1.5).is_none());
    }
}
