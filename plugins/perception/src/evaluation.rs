//! `garvey perception eval`: the ONNX pipeline over a SUN RGB-D-layout test split, scored
//! as Frustum PointNets scores SUN RGB-D: 2D AP@0.5 and recall per class, 3D AP@0.25 per
//! class (VOC all-point), mAP over the 10 Frustum PointNets classes, mean 3D IoU (for each
//! labelled object of those classes, the best IoU of a same-class detection in its frame,
//! 0 when none), and mean per-frame latency split by stage.

use crate::dataset_frames::{LabelledFrame, read_labelled_frame};
use crate::detector::{Detector, FrameInput, FrameWarnings, StageLatency};
use crate::error::PerceptionError;
use crate::metrics::{ScoredBox, class_ap};
use crate::pipeline::OnnxPipeline;
use crate::proposals::iou_2d;
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::Taxonomy;
use garvey_dataset::{DatasetReader, Split};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The 10 classes Frustum PointNets evaluates on SUN RGB-D.
pub const FPN_CLASSES: [&str; 10] = [
    "bathtub",
    "bed",
    "bookshelf",
    "chair",
    "desk",
    "dresser",
    "night_stand",
    "sofa",
    "table",
    "toilet",
];

/// The evaluation report (`--json` prints it).
#[derive(Debug, Clone, Default, Serialize)]
pub struct EvalReport {
    /// Dataset folder.
    pub data: String,
    /// Split evaluated.
    pub split: String,
    /// Frames evaluated.
    pub frames: usize,
    /// 2D AP@0.5 per class (classes with labels).
    pub ap2d: BTreeMap<String, f32>,
    /// 2D recall per class at the pipeline's score threshold.
    pub recall2d: BTreeMap<String, f32>,
    /// 3D AP@0.25 per class.
    pub ap3d: BTreeMap<String, f32>,
    /// Mean of `ap3d` over the Frustum PointNets classes present in the labels.
    pub map3d: f32,
    /// Mean best 3D IoU per labelled object of the Frustum PointNets classes.
    pub miou3d: f32,
    /// Mean per-frame latency by stage, milliseconds (plus `total_ms`).
    pub latency_ms: BTreeMap<String, f64>,
    /// Labelled objects per class.
    pub positives: BTreeMap<String, usize>,
    /// Warnings summed over frames.
    pub warnings: FrameWarnings,
}

/// Evaluates a detector on up to `limit` frames of `split`.
pub fn evaluate(
    detector: &mut dyn Detector,
    data: &Path,
    split: Split,
    limit: Option<usize>,
    taxonomy: &Taxonomy,
) -> Result<EvalReport, PerceptionError> {
    let reader = DatasetReader::open(data).map_err(|e| PerceptionError::Config {
        origin: data.display().to_string(),
        message: e.to_string(),
    })?;
    let mut ids = reader.ids(split).map_err(|e| PerceptionError::Config {
        origin: data.display().to_string(),
        message: e.to_string(),
    })?;
    if let Some(n) = limit {
        ids.truncate(n);
    }
    let mut det2: BTreeMap<String, Vec<ScoredBox<[f32; 4]>>> = BTreeMap::new();
    let mut det3: BTreeMap<String, Vec<ScoredBox<OrientedBox>>> = BTreeMap::new();
    let mut gt2: BTreeMap<String, BTreeMap<u32, Vec<[f32; 4]>>> = BTreeMap::new();
    let mut gt3: BTreeMap<String, BTreeMap<u32, Vec<OrientedBox>>> = BTreeMap::new();
    let mut latency = StageLatency::default();
    let mut warnings = FrameWarnings::default();
    let mut ious = Vec::new();
    for id in &ids {
        let LabelledFrame { frame, labels, .. } = read_labelled_frame(&reader, *id)?;
        let out = detector.detect(&FrameInput {
            frame: &frame,
            truth: None,
        })?;
        latency.accumulate(&out.latency);
        warnings.accumulate(&out.warnings);
        for (name, b2, b3) in &labels {
            gt2.entry(name.clone())
                .or_default()
                .entry(*id)
                .or_default()
                .push(*b2);
            gt3.entry(name.clone())
                .or_default()
                .entry(*id)
                .or_default()
                .push(*b3);
            if FPN_CLASSES.contains(&name.as_str()) {
                let best = out
                    .detections
                    .iter()
                    .filter(|d| taxonomy.object_name(d.class) == name)
                    .map(|d| d.box_upright_depth.iou(b3))
                    .fold(0.0f32, f32::max);
                ious.push(best);
            }
        }
        for p in &out.proposals {
            det2.entry(taxonomy.object_name(p.class).to_string())
                .or_default()
                .push(ScoredBox {
                    frame: *id,
                    score: p.score,
                    bbox: p.bbox,
                });
        }
        for d in &out.detections {
            det3.entry(taxonomy.object_name(d.class).to_string())
                .or_default()
                .push(ScoredBox {
                    frame: *id,
                    score: d.score,
                    bbox: d.box_upright_depth,
                });
        }
    }
    let mut report = EvalReport {
        data: data.display().to_string(),
        split: split.name().to_string(),
        frames: ids.len(),
        warnings,
        ..Default::default()
    };
    for (name, truth) in &gt2 {
        let s = class_ap(
            det2.get(name).map_or(&[][..], Vec::as_slice),
            truth,
            0.5,
            iou_2d,
        );
        report.ap2d.insert(name.clone(), s.ap);
        report.recall2d.insert(name.clone(), s.recall);
        report.positives.insert(name.clone(), s.positives);
    }
    let mut fpn = Vec::new();
    for (name, truth) in &gt3 {
        let s = class_ap(
            det3.get(name).map_or(&[][..], Vec::as_slice),
            truth,
            0.25,
            |a, b| a.iou(b),
        );
        report.ap3d.insert(name.clone(), s.ap);
        if FPN_CLASSES.contains(&name.as_str()) {
            fpn.push(s.ap);
        }
    }
    report.map3d = if fpn.is_empty() {
        0.0
    } else {
        fpn.iter().sum::<f32>() / fpn.len() as f32
    };
    report.miou3d = if ious.is_empty() {
        0.0
    } else {
        ious.iter().sum::<f32>() / ious.len() as f32
    };
    let l = latency.scaled(ids.len() as f64);
    for (k, v) in [
        ("preprocess", l.preprocess_ms),
        ("detector", l.detector_ms),
        ("proposals", l.proposals_ms),
        ("frustum", l.frustum_ms),
        ("box_net", l.box_net_ms),
        ("decode", l.decode_ms),
        ("total", l.total_ms()),
    ] {
        report.latency_ms.insert(k.to_string(), v);
    }
    Ok(report)
}

/// Loads the ONNX pipeline with default settings (models under `assets/models/`).
pub fn default_pipeline(taxonomy: &Taxonomy) -> Result<OnnxPipeline, PerceptionError> {
    OnnxPipeline::load(&Default::default(), taxonomy)
}
