//! The ONNX pipeline: Faster R-CNN proposals -> frustums -> Frustum PointNet -> 3D boxes,
//! each model loaded with its sidecar through `garvey-onnx` (which refuses a missing or
//! corrupt file, or a sidecar that does not match the graph, naming the file).
//!
//! The 2D detector is either garvey's own Faster R-CNN or a user's COCO-trained torchvision
//! export (training/coco/export_torchvision.py): both have torchvision's graph contract
//! (`image` in; `boxes`, `labels`, `scores` out), and the sidecar's `[model] kind` says
//! what the labels mean ([`crate::detector_labels`]). From the proposals on, both take the
//! same path: frustums, the Frustum PointNet, fusion.
//!
//! Per frame: resize + normalise ([`crate::image_prep`]), one detector session run,
//! rescale + threshold + class-wise NMS ([`crate::proposals`]), frustum extraction
//! ([`crate::frustum`]), one batched box-network run for all frustums, and decoding
//! ([`crate::box_decode`]). Each stage is timed.

use crate::box_decode::{BoxHeadLayout, FrustumNetRow, decode_box};
use crate::detector::{Detection3d, Detector, FrameDetections, FrameInput};
use crate::detector_labels::LabelMap;
use crate::error::PerceptionError;
use crate::frustum::{
    FrustumCamera, FrustumCloud, FrustumConfig, FrustumExtractor, FrustumScratch, POINT_CHANNELS,
};
use crate::image_prep::{InputSize, resize_to_chw, validate_frame};
use crate::oracle::{OracleConfig, OracleDetector};
use crate::proposals::{Proposal2d, ProposalFilter};
use crate::target_detector::{TargetDetector, TargetDetectorConfig};
use garvey_core::ecs::RgbdFrame;
use garvey_core::taxonomy::{ObjectClassId, ObjectKind, Taxonomy};
use garvey_onnx::ort::value::Tensor;
use garvey_onnx::session::SessionOptions;
use garvey_onnx::{ModelSession, ModelSidecar, output_tensor};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Settings of the ONNX pipeline (`perception = "onnx"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnnxPipelineConfig {
    /// The 2D detector; relative paths are tried from the working directory, then from the
    /// garvey source tree. Its sidecar's `[model] kind` is `faster_rcnn` (garvey's own) or
    /// `torchvision_coco` (a COCO-trained torchvision export made with
    /// training/coco/export_torchvision.py, its COCO classes mapped to the taxonomy by the
    /// sidecar's `[config.taxonomy]`).
    pub detector_model: PathBuf,
    /// The Frustum PointNet.
    pub box_model: PathBuf,
    /// Score threshold, NMS and proposal cap; `None` fields come from the sidecar.
    pub score_threshold: Option<f32>,
    /// Class-wise NMS overlap.
    pub nms_iou: f32,
    /// At most this many proposals per frame go on to 3D.
    pub max_proposals: usize,
    /// Depth beyond this is ignored in frustums, metres.
    pub max_depth_m: f32,
    /// Seed of frustum resampling.
    pub frustum_seed: u64,
    /// Threads inside one ONNX operator.
    pub intra_threads: usize,
    /// The search-target detector (keys, phone, ...) at the camera's native resolution:
    /// `targets = { model = "...", score_threshold = 0.5 }`. On by default.
    pub targets: TargetDetectorConfig,
    /// An ablation, simulation only: when this table is given, the simulator's truth
    /// reports the targets in view instead of the target detector (the mission summary,
    /// report.json and the batch JSON then say "target: simulator truth"):
    /// `perception = { use = "onnx", target_oracle = { miss_rate = 0.2 } }`.
    pub target_oracle: Option<OracleConfig>,
}

impl Default for OnnxPipelineConfig {
    fn default() -> Self {
        Self {
            detector_model: PathBuf::from("assets/models/detector2d.onnx"),
            box_model: PathBuf::from("assets/models/frustum_pointnet.onnx"),
            score_threshold: None,
            nms_iou: 0.5,
            max_proposals: 32,
            max_depth_m: 8.0,
            frustum_seed: 0,
            intra_threads: 2,
            targets: TargetDetectorConfig::default(),
            target_oracle: None,
        }
    }
}

/// Finds a model file: as given, else under the garvey source tree.
pub fn resolve_model_path(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    let tree = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path);
    if tree.exists() {
        tree
    } else {
        path.to_path_buf()
    }
}

/// The model at `path` with its sidecar beside it, on `intra_threads` threads (at least 1),
/// refused at load unless it has every output in `reads`.
pub(crate) fn load_model(
    path: &Path,
    intra_threads: usize,
    reads: &[&str],
) -> Result<ModelSession, PerceptionError> {
    let options = SessionOptions {
        intra_threads: intra_threads.max(1),
        ..SessionOptions::default()
    };
    ModelSession::load_with(path, &ModelSidecar::path_for(path), options, reads)
        .map_err(|e| model_error(path, e))
}

fn model_error(path: &Path, message: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Model {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// A number from a sidecar's `[config]`, integer or float.
pub(crate) fn config_f64(sidecar: &ModelSidecar, key: &str) -> Option<f64> {
    toml_number(sidecar.config.get(key)?)
}

/// A TOML value as a number, integer or float.
pub(crate) fn toml_number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The 2D detector half.
struct Detector2d {
    model: ModelSession,
    input: InputSize,
    /// What its labels mean (garvey's own classes or a COCO export's mapping).
    labels: LabelMap,
    filter: ProposalFilter,
    buffer: Vec<f32>,
}

impl Detector2d {
    /// The outputs the detector's decoding reads.
    const OUTPUTS: &'static [&'static str] = &["boxes", "labels", "scores"];
}

/// The 3D half.
struct BoxNet {
    model: ModelSession,
    class_index: HashMap<ObjectClassId, usize>,
    num_class: usize,
    layout: BoxHeadLayout,
    frustum: FrustumExtractor,
}

impl BoxNet {
    /// The outputs the box decoding reads.
    const OUTPUTS: &'static [&'static str] = &["seg_logits", "center_offset", "box_params"];
}

fn map_classes(
    sidecar: &ModelSidecar,
    path: &Path,
    taxonomy: &Taxonomy,
) -> Result<Vec<ObjectClassId>, PerceptionError> {
    sidecar
        .classes
        .iter()
        .map(|c| {
            taxonomy
                .object_id(c)
                .map_err(|e| model_error(path, format!("sidecar class list: {e}")))
        })
        .collect()
}

/// Faster R-CNN + Frustum PointNet behind the [`Detector`] interface.
pub struct OnnxPipeline {
    det: Detector2d,
    boxnet: BoxNet,
    scratch: FrustumScratch,
    /// The oracle for search targets and the target classes, when configured.
    target_oracle: Option<(OracleDetector, Vec<ObjectClassId>)>,
    /// The target detector, unless the oracle stands in for it.
    targets: Option<TargetDetector>,
}

impl OnnxPipeline {
    /// The target detector, when it runs (not when the simulator's truth stands in).
    pub fn target_detector(&mut self) -> Option<&mut TargetDetector> {
        self.targets.as_mut()
    }

    /// Loads both models and checks their sidecars.
    pub fn load(config: &OnnxPipelineConfig, taxonomy: &Taxonomy) -> Result<Self, PerceptionError> {
        let det_path = resolve_model_path(&config.detector_model);
        let det = load_model(&det_path, config.intra_threads, Detector2d::OUTPUTS)?;
        let shape = &det.sidecar.inputs[0].shape;
        let dims: Vec<i64> = shape
            .iter()
            .filter_map(|d| match d {
                garvey_onnx::Dim::Fixed(n) => Some(*n),
                garvey_onnx::Dim::Symbolic(_) => None,
            })
            .collect();
        if dims.len() != 3 || dims[0] != 3 {
            return Err(model_error(
                &det_path,
                format!("input must be fixed [3, H, W], the sidecar says {shape:?}"),
            ));
        }
        let input = InputSize {
            width: dims[2] as u32,
            height: dims[1] as u32,
        };
        let labels = LabelMap::from_sidecar(&det.sidecar, &det_path, taxonomy)?;
        let score_threshold = config
            .score_threshold
            .or_else(|| {
                det.sidecar
                    .threshold_f64("score_threshold")
                    .map(|v| v as f32)
            })
            .unwrap_or(0.05);

        let box_path = resolve_model_path(&config.box_model);
        let boxm = load_model(&box_path, config.intra_threads, BoxNet::OUTPUTS)?;
        let box_classes = map_classes(&boxm.sidecar, &box_path, taxonomy)?;
        let num_point = config_f64(&boxm.sidecar, "num_point")
            .ok_or_else(|| model_error(&box_path, "sidecar [config] has no num_point"))?
            as usize;
        let num_heading_bin = config_f64(&boxm.sidecar, "num_heading_bin").unwrap_or(12.0) as usize;
        let mean_sizes: Vec<Vec3> = boxm
            .sidecar
            .config
            .get("mean_sizes")
            .and_then(|v| v.as_array())
            .ok_or_else(|| model_error(&box_path, "sidecar [config] has no mean_sizes"))?
            .iter()
            .map(|row| {
                let r: Option<Vec<f32>> = row.as_array().map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                        .map(|x| x as f32)
                        .collect()
                });
                match r {
                    Some(v) if v.len() == 3 && v.iter().all(|x| *x > 0.0) => {
                        Ok(Vec3::new(v[0], v[1], v[2]))
                    }
                    _ => Err(model_error(
                        &box_path,
                        format!("mean_sizes row {row} is not 3 positive numbers"),
                    )),
                }
            })
            .collect::<Result<_, _>>()?;
        if mean_sizes.len() != box_classes.len() {
            return Err(model_error(
                &box_path,
                format!(
                    "{} mean sizes for {} classes",
                    mean_sizes.len(),
                    box_classes.len()
                ),
            ));
        }
        let min_points = boxm.sidecar.threshold_f64("min_points").unwrap_or(8.0) as usize;
        let target_oracle = match &config.target_oracle {
            Some(c) => Some((
                OracleDetector::new(c.clone(), taxonomy)?,
                taxonomy.objects_of_kind(ObjectKind::Target).collect(),
            )),
            None => None,
        };
        let targets = match target_oracle {
            Some(_) => None,
            None => Some(TargetDetector::load(&config.targets, taxonomy)?),
        };
        Ok(Self {
            target_oracle,
            targets,
            det: Detector2d {
                model: det,
                input,
                labels,
                filter: ProposalFilter {
                    score_threshold,
                    nms_iou: config.nms_iou,
                    max_proposals: config.max_proposals,
                    ..Default::default()
                },
                buffer: Vec::new(),
            },
            boxnet: BoxNet {
                model: boxm,
                class_index: box_classes
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (*c, i))
                    .collect(),
                num_class: box_classes.len(),
                layout: BoxHeadLayout {
                    num_heading_bin,
                    mean_sizes,
                },
                frustum: FrustumExtractor::new(FrustumConfig {
                    num_point,
                    min_points,
                    max_depth_m: config.max_depth_m,
                    seed: config.frustum_seed,
                }),
            },
            scratch: FrustumScratch::default(),
        })
    }

    /// The detector's fixed input size.
    pub fn input_size(&self) -> InputSize {
        self.det.input
    }

    /// What the 2D detector's labels mean.
    pub fn detector_labels(&self) -> &LabelMap {
        &self.det.labels
    }

    /// 2D proposals for a frame (resize, session, rescale, filter); also returns the
    /// preprocessing, session and filtering times in milliseconds.
    pub fn propose(
        &mut self,
        frame: &RgbdFrame,
    ) -> Result<(Vec<Proposal2d>, [f64; 3]), PerceptionError> {
        let k = &frame.intrinsics;
        let t0 = Instant::now();
        let scale = resize_to_chw(
            &frame.rgb,
            k.width,
            k.height,
            self.det.input,
            &mut self.det.buffer,
        )?;
        let t1 = Instant::now();
        let (h, w) = (
            self.det.input.height as usize,
            self.det.input.width as usize,
        );
        let path = self.det.model.model_path.clone();
        let tensor = Tensor::from_array(([3usize, h, w], std::mem::take(&mut self.det.buffer)))
            .map_err(|e| model_error(&path, e))?;
        let outputs = self
            .det
            .model
            .session
            .run(garvey_onnx::ort::inputs!["image" => tensor])
            .map_err(|e| model_error(&path, e))?;
        let (bshape, boxes) =
            output_tensor::<f32>(&outputs, "boxes", &path).map_err(|e| model_error(&path, e))?;
        let (_, labels) =
            output_tensor::<i64>(&outputs, "labels", &path).map_err(|e| model_error(&path, e))?;
        let (_, scores) =
            output_tensor::<f32>(&outputs, "scores", &path).map_err(|e| model_error(&path, e))?;
        let n = scores.len();
        if boxes.len() != 4 * n || labels.len() != n {
            return Err(PerceptionError::ModelOutput {
                name: "boxes".into(),
                message: format!(
                    "shape {bshape:?} for {n} scores and {} labels",
                    labels.len()
                ),
            });
        }
        let t2 = Instant::now();
        let mut proposals = Vec::with_capacity(n);
        for i in 0..n {
            // Background, out of range, or a COCO class the taxonomy has no counterpart of.
            let Some(class) = self.det.labels.class_of(labels[i]) else {
                continue;
            };
            let b = [
                boxes[4 * i],
                boxes[4 * i + 1],
                boxes[4 * i + 2],
                boxes[4 * i + 3],
            ];
            proposals.push(Proposal2d {
                bbox: scale.to_original(b),
                class,
                score: scores[i],
            });
        }
        let proposals = self.det.filter.apply(proposals);
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        Ok((proposals, [ms(t0, t1), ms(t1, t2), ms(t2, t3)]))
    }

    /// 3D boxes for given proposals (frustums from the frame's depth).
    pub fn lift(
        &mut self,
        frame: &RgbdFrame,
        proposals: &[Proposal2d],
        out: &mut FrameDetections,
    ) -> Result<(), PerceptionError> {
        let t0 = Instant::now();
        let camera = FrustumCamera::new(frame.intrinsics, &frame.frames);
        let mut clouds: Vec<(usize, FrustumCloud)> = Vec::new();
        for (i, p) in proposals.iter().enumerate() {
            let Some(&ci) = self.boxnet.class_index.get(&p.class) else {
                out.warnings.unknown_classes += 1;
                continue;
            };
            match self
                .boxnet
                .frustum
                .from_frame(frame, &camera, p, i, &mut self.scratch)
            {
                Ok(c) => clouds.push((ci, c)),
                Err(_) => out.warnings.empty_frustums += 1,
            }
        }
        let t1 = Instant::now();
        out.latency.frustum_ms += (t1 - t0).as_secs_f64() * 1e3;
        self.run_box_net(&clouds, &frame.frames, out)
    }

    /// Runs the box network on frustums (class model index, cloud) and decodes the boxes.
    pub fn run_box_net(
        &mut self,
        clouds: &[(usize, FrustumCloud)],
        frames: &garvey_core::frames::CameraFrames,
        out: &mut FrameDetections,
    ) -> Result<(), PerceptionError> {
        if clouds.is_empty() {
            return Ok(());
        }
        let t0 = Instant::now();
        let b = clouds.len();
        let np = self.boxnet.frustum.config.num_point;
        let nc = self.boxnet.num_class;
        let mut points = Vec::with_capacity(b * np * POINT_CHANNELS);
        let mut one_hot = vec![0f32; b * nc];
        for (k, (ci, c)) in clouds.iter().enumerate() {
            points.extend_from_slice(&c.points);
            one_hot[k * nc + ci] = 1.0;
        }
        let path = self.boxnet.model.model_path.clone();
        let pt = Tensor::from_array(([b, np, POINT_CHANNELS], points))
            .map_err(|e| model_error(&path, e))?;
        let oh = Tensor::from_array(([b, nc], one_hot)).map_err(|e| model_error(&path, e))?;
        // Packing the batch is Rust work: it counts with the frustums, not the session.
        let t_packed = Instant::now();
        let outputs = self
            .boxnet
            .model
            .session
            .run(garvey_onnx::ort::inputs!["points" => pt, "one_hot" => oh])
            .map_err(|e| model_error(&path, e))?;
        let (_, seg) = output_tensor::<f32>(&outputs, "seg_logits", &path)
            .map_err(|e| model_error(&path, e))?;
        let (_, off) = output_tensor::<f32>(&outputs, "center_offset", &path)
            .map_err(|e| model_error(&path, e))?;
        let (_, bp) = output_tensor::<f32>(&outputs, "box_params", &path)
            .map_err(|e| model_error(&path, e))?;
        let bl = self.boxnet.layout.len();
        if seg.len() != b * np * 2 || off.len() != b * 3 || bp.len() != b * bl {
            return Err(PerceptionError::ModelOutput {
                name: "box network".into(),
                message: format!(
                    "{} seg, {} offset, {} box values for a batch of {b}",
                    seg.len(),
                    off.len(),
                    bp.len()
                ),
            });
        }
        let t1 = Instant::now();
        let map_from_upright = frames.map_from_upright_depth();
        for (k, (_, c)) in clouds.iter().enumerate() {
            let row = FrustumNetRow {
                points: &c.points,
                seg_logits: &seg[k * np * 2..(k + 1) * np * 2],
                center_offset: [off[3 * k], off[3 * k + 1], off[3 * k + 2]],
                box_params: &bp[k * bl..(k + 1) * bl],
            };
            match decode_box(&row, &self.boxnet.layout, c.rot_angle)? {
                Some(d) => out.detections.push(Detection3d {
                    class: c.proposal.class,
                    score: c.proposal.score,
                    bbox_2d: Some(c.proposal.bbox),
                    box_upright_depth: d.upright_depth,
                    box_map: d.upright_depth.transformed(&map_from_upright),
                }),
                None => out.warnings.invalid_boxes += 1,
            }
        }
        let t2 = Instant::now();
        out.latency.frustum_ms += (t_packed - t0).as_secs_f64() * 1e3;
        out.latency.box_net_ms += (t1 - t_packed).as_secs_f64() * 1e3;
        out.latency.decode_ms += (t2 - t1).as_secs_f64() * 1e3;
        Ok(())
    }

    /// The frustum rules the box network was trained with.
    pub fn frustum_extractor(&self) -> &FrustumExtractor {
        &self.boxnet.frustum
    }

    /// The model index of a class for the box network, if it knows the class.
    pub fn box_class_index(&self, class: ObjectClassId) -> Option<usize> {
        self.boxnet.class_index.get(&class).copied()
    }
}

impl Detector for OnnxPipeline {
    fn name(&self) -> &str {
        "onnx"
    }

    fn target_origin(&self) -> garvey_core::ecs::TargetOrigin {
        match &self.targets {
            Some(t) => garvey_core::ecs::TargetOrigin {
                description: format!("target detector ({})", t.model_name()),
                simulator_truth: false,
                measured_recall: t.measured_recall(),
            },
            None => garvey_core::ecs::TargetOrigin {
                description: "simulator truth (target_oracle)".into(),
                simulator_truth: true,
                measured_recall: Default::default(),
            },
        }
    }

    fn detect(&mut self, input: &FrameInput<'_>) -> Result<FrameDetections, PerceptionError> {
        let frame = input.frame;
        validate_frame(frame)?;
        let (proposals, [pre, det, prop]) = self.propose(frame)?;
        let mut out = FrameDetections::default();
        out.latency.preprocess_ms = pre;
        out.latency.detector_ms = det;
        out.latency.proposals_ms = prop;
        self.lift(frame, &proposals, &mut out)?;
        out.proposals = proposals;
        let targets_due = self.targets.as_mut().map(|t| t.due(frame.stamp_s));
        if let (Some(targets), Some(false)) = (&self.targets, targets_due) {
            out.not_looked_for.extend_from_slice(targets.classes());
        } else if let Some(targets) = &mut self.targets {
            let (found, no_depth, ms) = targets.detect(frame)?;
            out.latency.target_ms += ms;
            out.warnings.targets_without_depth += no_depth as u32;
            out.proposals.extend(found.iter().map(|d| Proposal2d {
                bbox: d.bbox_2d.unwrap_or_default(),
                class: d.class,
                score: d.score,
            }));
            out.detections.extend(found);
        }
        if let (Some((oracle, targets)), Some(truth)) = (&mut self.target_oracle, input.truth) {
            let only_targets: Vec<_> = truth
                .iter()
                .filter(|t| targets.contains(&t.class))
                .cloned()
                .collect();
            let o = oracle.detect(&FrameInput {
                frame,
                truth: Some(&only_targets),
            })?;
            out.detections.extend(
                o.detections
                    .into_iter()
                    .filter(|d| targets.contains(&d.class)),
            );
            out.proposals.extend(
                o.proposals
                    .into_iter()
                    .filter(|p| targets.contains(&p.class)),
            );
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_models_and_sidecars_are_errors_naming_the_file() {
        let taxonomy = Taxonomy::embedded();
        let config = OnnxPipelineConfig {
            detector_model: PathBuf::from("/nonexistent/detector.onnx"),
            ..Default::default()
        };
        let err = OnnxPipeline::load(&config, &taxonomy)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("/nonexistent/detector.onnx"), "{err}");
        // A model file without its sidecar: the error names the sidecar.
        let dir =
            std::env::temp_dir().join(format!("garvey-perception-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = dir.join("det.onnx");
        std::fs::write(&model, b"not a model").unwrap();
        let config = OnnxPipelineConfig {
            detector_model: model.clone(),
            ..Default::default()
        };
        let err = OnnxPipeline::load(&config, &taxonomy)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("det.toml"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_detector_without_boxes_is_refused_at_load() {
        use garvey_onnx::sidecar::{Dim, ElementType};
        use garvey_onnx::test_model::{spec, unary_model};
        let dir = std::env::temp_dir().join(format!("garvey-no-boxes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let shape = [Dim::Fixed(3), Dim::Fixed(4), Dim::Fixed(4)];
        let image = spec("image", ElementType::Float32, &shape);
        let scores = spec("scores", ElementType::Float32, &shape);
        let model = dir.join("det.onnx");
        std::fs::write(&model, unary_model("Identity", &image, &scores)).unwrap();
        let tensor =
            |name: &str| format!("name = '{name}'\ndtype = 'float32'\nshape = [3, 4, 4]\n");
        let sidecar = format!(
            "format = 1\nclasses = ['chair']\n[model]\nname = 'd'\nkind = 'faster_rcnn'\n\
             [[inputs]]\n{}[[outputs]]\n{}[training]\ndescription = 'none'\n",
            tensor("image"),
            tensor("scores")
        );
        std::fs::write(dir.join("det.toml"), sidecar).unwrap();
        let config = OnnxPipelineConfig {
            detector_model: model,
            ..Default::default()
        };
        let err = OnnxPipeline::load(&config, &Taxonomy::embedded())
            .err()
            .unwrap()
            .to_string();
        std::fs::remove_dir_all(&dir).ok();
        assert!(err.contains("det.onnx"), "{err}");
        assert!(err.contains("no output `boxes`, `labels`"), "{err}");
        assert!(err.contains("its outputs: `scores`"), "{err}");
    }

    #[test]
    fn default_paths_resolve_into_the_source_tree() {
        let p = resolve_model_path(Path::new("assets/taxonomy.toml"));
        assert!(p.exists(), "{}", p.display());
        let q = resolve_model_path(Path::new("assets/no-such-model.onnx"));
        assert_eq!(q, Path::new("assets/no-such-model.onnx"));
    }
}
