//! `garvey perception eval`: the ONNX pipeline over a SUN RGB-D-layout test split, scored
//! as Frustum PointNets scores SUN RGB-D: 2D AP@0.5 and recall per class, 3D AP@0.25 per
//! class (VOC all-point), mAP over the 10 Frustum PointNets classes, mean 3D IoU (for each
//! labelled object of those classes, the best IoU of a same-class detection in its frame,
//! 0 when none), and mean per-frame latency split by stage.
//!
//! Also reported: 2D recall pooled by taxonomy kind (the "furniture-sized" goal is the
//! `furniture` kind), the same split by KITTI-style difficulty ([`DIFFICULTIES`]: how tall
//! and how visible a labelled object is; a 5-pixel sliver of a chair behind a desk counts
//! in `all` but not in `moderate`), the detection rate the per-frame latency allows, and the Rust
//! overhead (everything outside the two ONNX Runtime `Session::run` calls) as a fraction of
//! the session time, measured in the same process on the same frames.
//!
//! With [`EvalOptions::write_labels`], the detections (3D boxes at the score threshold)
//! are also written as a labels-only SUN RGB-D-layout dataset (calib, scene, meta and the
//! split list copied), so any label reader — `garvey soor eval` — can run on detected
//! boxes instead of ground truth.
//!
//! Labels are read through the class alias table (raw SUN RGB-D names such as
//! `nightstand` score as `night_stand`); labels of classes the taxonomy still lacks, label
//! lines and depth rows that do not parse are left out and counted in
//! [`EvalReport::skipped`], never an error.
//!
//! [`ProposalSource::GroundTruth`] feeds the labelled 2D boxes to the 3D stage instead of
//! the detector's proposals: the box network's own quality (what the training script's
//! `miou3d` measures), separated from the detector's misses.

use crate::dataset_frames::{LabelledFrame, read_labelled_frame};
use crate::detector::{Detector, FrameDetections, FrameInput, FrameWarnings, StageLatency};
use crate::error::PerceptionError;
use crate::metrics::{ScoredBox, class_ap, class_ap_matched};
use crate::pipeline::OnnxPipeline;
use crate::proposals::{Proposal2d, iou_2d};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::{FRUSTUM_POINTNET_CLASSES, ObjectKind, Taxonomy};
use garvey_dataset::ObjectLabel;
use garvey_dataset::label::labels_to_text;
use garvey_dataset::{ClassAliases, ClassMapper, DatasetReader, SkipReport, Split};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Difficulty levels for 2D recall, after KITTI's (easy, moderate, hard: minimum box
/// heights 40, 25 and 25 px of 375 rows; fully, partly and largely occluded allowed):
/// name, minimum box height as a fraction of the image height, minimum visible fraction
/// (the exporter's `label_visibility`: occlusion and truncation together). Each level
/// includes the easier ones. Labels without visibility (real SUN RGB-D) count as visible.
pub const DIFFICULTIES: [(&str, f32, f32); 3] = [
    ("easy", 40.0 / 375.0, 0.7),
    ("moderate", 25.0 / 375.0, 0.4),
    ("hard", 25.0 / 375.0, 0.1),
];

/// Recall over the labelled objects of one difficulty level.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LevelRecall {
    /// Fraction matched, 0..1.
    pub recall: f32,
    /// Labelled objects at this level.
    pub positives: usize,
}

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
    /// Where the 3D stage's 2D boxes came from: `detector` or `ground_truth`.
    pub proposals: String,
    /// 2D recall pooled over all labelled objects of each taxonomy kind (`furniture`,
    /// `fixture`, `appliance`, `clutter`, `target`), at the score threshold.
    pub recall2d_by_kind: BTreeMap<String, f32>,
    /// `recall2d_by_kind` by difficulty: kind -> level ([`DIFFICULTIES`], plus `all`).
    pub recall2d_by_difficulty: BTreeMap<String, BTreeMap<String, LevelRecall>>,
    /// Frames per second the mean total latency allows (`1000 / latency_ms.total`).
    pub rate_hz: f64,
    /// Rust time (pre- and post-processing, frustums, decoding) over ONNX Runtime session
    /// time, both per frame in this process; the goal is at most 0.10.
    pub rust_overhead_ratio: f64,
    /// Mean 2D proposals per frame that went on to the 3D stage.
    pub proposals_per_frame: f64,
    /// Labels of unknown classes, label lines and depth rows left out, with where.
    pub skipped: SkipReport,
}

/// Which 2D boxes the 3D stage is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProposalSource {
    /// The 2D detector's proposals (the deployed pipeline).
    #[default]
    Detector,
    /// The labelled 2D boxes, score 1 (isolates the box network).
    GroundTruth,
}

impl ProposalSource {
    /// The name used on the command line and in the report.
    pub fn name(self) -> &'static str {
        match self {
            ProposalSource::Detector => "detector",
            ProposalSource::GroundTruth => "ground_truth",
        }
    }
}

fn kind_name(kind: ObjectKind) -> &'static str {
    match kind {
        ObjectKind::Furniture => "furniture",
        ObjectKind::Fixture => "fixture",
        ObjectKind::Appliance => "appliance",
        ObjectKind::Clutter => "clutter",
        ObjectKind::Target => "target",
    }
}

/// What `evaluate_pipeline` evaluates and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Which split.
    pub split: Split,
    /// At most this many frames (in split order).
    pub limit: Option<usize>,
    /// Where the 3D stage's 2D boxes come from.
    pub source: ProposalSource,
    /// Also write the 3D detections as a labels-only dataset in this folder.
    pub write_labels: Option<PathBuf>,
    /// How raw class names of the labels read as taxonomy classes.
    pub class_aliases: ClassAliases,
    /// Only detections scoring at least this are written as labels (the proposal
    /// threshold is tuned for recall; a scene classifier wants fewer false positives).
    pub labels_min_score: f32,
}

/// Evaluates the ONNX pipeline as `options` say.
pub fn evaluate_pipeline(
    pipeline: &mut OnnxPipeline,
    data: &Path,
    taxonomy: &Taxonomy,
    options: &EvalOptions,
) -> Result<EvalReport, PerceptionError> {
    let mut writer = match &options.write_labels {
        Some(dir) => Some(LabelWriter::create(dir, data, options.labels_min_score)?),
        None => None,
    };
    let (split, limit) = (options.split, options.limit);
    let mapper = ClassMapper::new(taxonomy).with_aliases(&options.class_aliases);
    let mut report = match options.source {
        ProposalSource::Detector => {
            evaluate_frames(data, split, limit, &mapper, writer.as_mut(), |lf| {
                pipeline.detect(&FrameInput {
                    frame: &lf.frame,
                    truth: None,
                })
            })?
        }
        ProposalSource::GroundTruth => {
            evaluate_frames(data, split, limit, &mapper, writer.as_mut(), |lf| {
                let proposals: Vec<Proposal2d> = lf
                    .labels
                    .iter()
                    .filter_map(|(name, b2, _)| {
                        let class = taxonomy.object_id(name).ok()?;
                        pipeline.box_class_index(class)?;
                        Some(Proposal2d {
                            bbox: *b2,
                            class,
                            score: 1.0,
                        })
                    })
                    .collect();
                let mut out = FrameDetections::default();
                pipeline.lift(&lf.frame, &proposals, &mut out)?;
                out.proposals = proposals;
                Ok(out)
            })?
        }
    };
    if let Some(w) = writer {
        w.finish(split)?;
    }
    report.proposals = options.source.name().into();
    Ok(report)
}

/// Writes detections as a labels-only SUN RGB-D-layout dataset beside the scoring loop.
struct LabelWriter {
    out: PathBuf,
    data: PathBuf,
    ids: Vec<u32>,
    min_score: f32,
}

impl LabelWriter {
    fn create(out: &Path, data: &Path, min_score: f32) -> Result<Self, PerceptionError> {
        if out
            .canonicalize()
            .ok()
            .is_some_and(|o| data.canonicalize().ok() == Some(o))
        {
            return Err(PerceptionError::Config {
                origin: "--write-labels".into(),
                message: format!("{} is the evaluated dataset itself", out.display()),
            });
        }
        for sub in ["label_dimension", "calib", "scene", "meta"] {
            let d = out.join(sub);
            std::fs::create_dir_all(&d).map_err(|e| PerceptionError::io(&d, e))?;
        }
        Ok(Self {
            out: out.to_path_buf(),
            data: data.to_path_buf(),
            ids: Vec::new(),
            min_score,
        })
    }

    fn frame(
        &mut self,
        id: u32,
        out: &FrameDetections,
        taxonomy: &Taxonomy,
    ) -> Result<(), PerceptionError> {
        let labels: Vec<ObjectLabel> = out
            .detections
            .iter()
            .filter(|d| d.score >= self.min_score)
            .map(|d| {
                ObjectLabel::from_oriented_box(
                    taxonomy.object_name(d.class),
                    d.bbox_2d.map_or([1.0, 1.0, 1.0, 1.0], |b| {
                        // 0-based pixel edges -> the file's 1-based x y w h.
                        [b[0] + 1.0, b[1] + 1.0, b[2] - b[0], b[3] - b[1]]
                    }),
                    &d.box_upright_depth,
                )
            })
            .collect();
        let name = format!("{id:06}.txt");
        let path = self.out.join("label_dimension").join(&name);
        std::fs::write(&path, labels_to_text(&labels))
            .map_err(|e| PerceptionError::io(&path, e))?;
        for sub in ["calib", "scene", "meta"] {
            let from = self.data.join(sub).join(&name);
            if from.exists() {
                let to = self.out.join(sub).join(&name);
                std::fs::copy(&from, &to).map_err(|e| PerceptionError::io(&from, e))?;
            }
        }
        self.ids.push(id);
        Ok(())
    }

    fn finish(self, split: Split) -> Result<(), PerceptionError> {
        // The other splits' lists are kept when present, so one folder can collect the
        // detections of every split (one `--split` run each), as scene-classifier
        // training on detected boxes needs.
        for s in Split::ALL {
            let path = self.out.join(format!("{}.txt", s.name()));
            if s == split {
                let text: String = self.ids.iter().map(|i| format!("{i}\n")).collect();
                std::fs::write(&path, text).map_err(|e| PerceptionError::io(&path, e))?;
            } else if !path.exists() {
                std::fs::write(&path, "").map_err(|e| PerceptionError::io(&path, e))?;
            }
        }
        let readme = self.out.join("README.txt");
        let line = format!(
            "{} split: the 3D detections of the perception pipeline on its {} frames in {}, \
             one label line per box scoring {} or more (calib, scene and meta copied from \
             there).\n",
            split.name(),
            self.ids.len(),
            self.data.display(),
            self.min_score
        );
        let mut text = std::fs::read_to_string(&readme).unwrap_or_else(|_| {
            "Labels-only dataset written by `garvey perception eval --write-labels`.\n".into()
        });
        // One line per split, the latest run's.
        let prefix = format!("{} split:", split.name());
        text = text
            .lines()
            .filter(|l| !l.starts_with(&prefix))
            .map(|l| format!("{l}\n"))
            .collect();
        text.push_str(&line);
        std::fs::write(&readme, text).map_err(|e| PerceptionError::io(&readme, e))
    }
}

/// Evaluates a detector on up to `limit` frames of `split`.
pub fn evaluate(
    detector: &mut dyn Detector,
    data: &Path,
    split: Split,
    limit: Option<usize>,
    taxonomy: &Taxonomy,
) -> Result<EvalReport, PerceptionError> {
    let mapper = ClassMapper::new(taxonomy).with_aliases(&ClassAliases::embedded());
    let mut report = evaluate_frames(data, split, limit, &mapper, None, |lf| {
        detector.detect(&FrameInput {
            frame: &lf.frame,
            truth: None,
        })
    })?;
    report.proposals = ProposalSource::Detector.name().into();
    Ok(report)
}

/// The scoring loop: `detect` runs on each labelled frame, whose class names `mapper`
/// reads.
fn evaluate_frames(
    data: &Path,
    split: Split,
    limit: Option<usize>,
    mapper: &ClassMapper<'_>,
    mut writer: Option<&mut LabelWriter>,
    mut detect: impl FnMut(&LabelledFrame) -> Result<FrameDetections, PerceptionError>,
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
    // Per 2D label, in gt2's order: (box height / image height, visible fraction).
    let mut gt2_size: BTreeMap<String, BTreeMap<u32, Vec<(f32, f32)>>> = BTreeMap::new();
    let mut gt3: BTreeMap<String, BTreeMap<u32, Vec<OrientedBox>>> = BTreeMap::new();
    let mut latency = StageLatency::default();
    let mut warnings = FrameWarnings::default();
    let mut ious = Vec::new();
    let mut proposals = 0usize;
    let taxonomy = mapper.taxonomy();
    let mut skipped = SkipReport::default();
    for id in &ids {
        let lf = read_labelled_frame(&reader, *id, mapper, &mut skipped)?;
        let out = detect(&lf)?;
        proposals += out.proposals.len();
        if let Some(w) = writer.as_deref_mut() {
            w.frame(*id, &out, taxonomy)?;
        }
        let labels = &lf.labels;
        latency.accumulate(&out.latency);
        warnings.accumulate(&out.warnings);
        let image_h = lf.frame.intrinsics.height.max(1) as f32;
        for (k, (name, b2, b3)) in labels.iter().enumerate() {
            gt2.entry(name.clone())
                .or_default()
                .entry(*id)
                .or_default()
                .push(*b2);
            let visible = lf.visibility.as_ref().map_or(1.0, |v| v[k]);
            gt2_size
                .entry(name.clone())
                .or_default()
                .entry(*id)
                .or_default()
                .push(((b2[3] - b2[1]) / image_h, visible));
            gt3.entry(name.clone())
                .or_default()
                .entry(*id)
                .or_default()
                .push(*b3);
            if FRUSTUM_POINTNET_CLASSES.contains(&name.as_str()) {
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
        skipped,
        ..Default::default()
    };
    let mut by_kind: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    // kind -> level -> (matched, positives)
    let mut by_level: BTreeMap<String, BTreeMap<String, (usize, usize)>> = BTreeMap::new();
    for (name, truth) in &gt2 {
        let (s, matched) = class_ap_matched(
            det2.get(name).map_or(&[][..], Vec::as_slice),
            truth,
            0.5,
            iou_2d,
        );
        if let Ok(id) = taxonomy.object_id(name) {
            let levels = by_level
                .entry(kind_name(taxonomy.object(id).kind).to_string())
                .or_default();
            for (frame, flags) in &matched {
                let sizes = &gt2_size[name][frame];
                for (hit, &(height, visible)) in flags.iter().zip(sizes) {
                    let all = levels.entry("all".into()).or_default();
                    all.0 += usize::from(*hit);
                    all.1 += 1;
                    for (level, min_h, min_v) in DIFFICULTIES {
                        if height >= min_h && visible >= min_v {
                            let e = levels.entry(level.into()).or_default();
                            e.0 += usize::from(*hit);
                            e.1 += 1;
                        }
                    }
                }
            }
        }
        report.ap2d.insert(name.clone(), s.ap);
        report.recall2d.insert(name.clone(), s.recall);
        report.positives.insert(name.clone(), s.positives);
        if let Ok(id) = taxonomy.object_id(name) {
            let e = by_kind
                .entry(kind_name(taxonomy.object(id).kind).to_string())
                .or_default();
            e.0 += f64::from(s.recall) * s.positives as f64;
            e.1 += s.positives;
        }
    }
    for (kind, levels) in by_level {
        report.recall2d_by_difficulty.insert(
            kind,
            levels
                .into_iter()
                .map(|(level, (hit, n))| {
                    let recall = if n > 0 { hit as f32 / n as f32 } else { 0.0 };
                    (
                        level,
                        LevelRecall {
                            recall,
                            positives: n,
                        },
                    )
                })
                .collect(),
        );
    }
    for (kind, (matched, n)) in by_kind {
        if n > 0 {
            report
                .recall2d_by_kind
                .insert(kind, (matched / n as f64) as f32);
        }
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
        if FRUSTUM_POINTNET_CLASSES.contains(&name.as_str()) {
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
    report.proposals_per_frame = proposals as f64 / ids.len().max(1) as f64;
    report.rate_hz = if l.total_ms() > 0.0 {
        1e3 / l.total_ms()
    } else {
        0.0
    };
    report.rust_overhead_ratio = if l.session_ms() > 0.0 {
        (l.total_ms() - l.session_ms()) / l.session_ms()
    } else {
        0.0
    };
    Ok(report)
}

/// Loads the ONNX pipeline with default settings (models under `assets/models/`).
pub fn default_pipeline(taxonomy: &Taxonomy) -> Result<OnnxPipeline, PerceptionError> {
    OnnxPipeline::load(&Default::default(), taxonomy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_dataset::{
        Calib, DatasetWriter, DepthPoint, FrameMeta, FrameRecord, ImageEncoding, RgbImage, Splits,
        WriterOptions,
    };
    use glam::{Mat3, Vec2, Vec3};

    struct NoDetections;

    impl Detector for NoDetections {
        fn name(&self) -> &str {
            "none"
        }
        fn detect(&mut self, _: &FrameInput<'_>) -> Result<FrameDetections, PerceptionError> {
            Ok(FrameDetections::default())
        }
    }

    fn label(name: &str) -> ObjectLabel {
        ObjectLabel {
            classname: name.into(),
            bbox_2d: [2.0, 2.0, 4.0, 4.0],
            centroid: Vec3::new(0.0, 2.0, 0.0),
            half_extents: Vec3::splat(0.3),
            orientation: Vec2::X,
            basis: None,
        }
    }

    fn frame(id: u32, names: &[&str], visibility: Vec<f32>) -> FrameRecord {
        FrameRecord {
            id,
            calib: Calib::from_pinhole(Mat3::IDENTITY, 10.0, 10.0, 4.5, 4.5),
            labels: names.iter().map(|n| label(n)).collect(),
            scene: None,
            depth: Some(vec![DepthPoint {
                position: Vec3::new(0.0, 2.0, 0.0),
                rgb: Vec3::ZERO,
            }]),
            image: Some(RgbImage::new(8, 8)),
            meta: Some(FrameMeta {
                label_visibility: visibility,
                ..Default::default()
            }),
        }
    }

    /// Issue #23: raw SUN RGB-D names, a malformed 17-token line and NaN depth rows.
    #[test]
    fn unknown_classes_malformed_lines_and_nan_depth_are_counted_not_fatal() {
        let dir = std::env::temp_dir().join(format!("garvey-eval-lenient-{}", std::process::id()));
        let options = WriterOptions {
            image: ImageEncoding::Png,
            overwrite: true,
        };
        let w = DatasetWriter::create_with(&dir, options).unwrap();
        w.write_frame(&frame(
            1,
            &["bed", "door", "nightstand"],
            vec![0.9, 0.5, 0.2],
        ))
        .unwrap();
        w.write_frame(&frame(2, &["bed"], Vec::new())).unwrap();
        w.write_splits(&Splits {
            test: vec![1, 2],
            ..Default::default()
        })
        .unwrap();
        let append = |file: &str, text: &str| {
            let path = dir.join(file);
            let old = std::fs::read_to_string(&path).unwrap();
            std::fs::write(&path, old + text).unwrap();
        };
        append(
            "label_dimension/000002.txt",
            "chair 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 0.2 x 0.4 0.6 -0.8\n",
        );
        append("depth/000002.txt", "NaN NaN NaN 0 0 0\n");

        let taxonomy = Taxonomy::embedded();
        let reader = DatasetReader::open(&dir).unwrap();
        let mapper = ClassMapper::new(&taxonomy).with_aliases(&ClassAliases::embedded());
        let mut skips = SkipReport::default();
        let lf = read_labelled_frame(&reader, 1, &mapper, &mut skips).unwrap();
        let names: Vec<&str> = lf.labels.iter().map(|l| l.0.as_str()).collect();
        assert_eq!(names, ["bed", "night_stand"]);
        assert_eq!(
            lf.visibility,
            Some(vec![0.9, 0.2]),
            "kept in step with the labels"
        );

        let report = evaluate(&mut NoDetections, &dir, Split::Test, None, &taxonomy).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(report.frames, 2);
        assert_eq!(report.positives["bed"], 2);
        assert_eq!(report.positives["night_stand"], 1);
        let s = &report.skipped;
        assert_eq!(s.unknown_classes["door"].count, 1);
        assert!(
            s.unknown_classes["door"]
                .first
                .ends_with("label_dimension/000001.txt:2"),
            "{s:?}"
        );
        assert_eq!(s.malformed_labels.count, 1);
        assert!(
            s.malformed_labels.first.contains("000002.txt:2: token 14"),
            "{s:?}"
        );
        assert_eq!(s.bad_depth_rows.count, 1);
        assert!(
            s.bad_depth_rows.first.contains("depth/000002.txt:2"),
            "{s:?}"
        );
    }
}
