//! The committed models (`assets/models/detector2d.onnx`, `frustum_pointnet.onnx`, with
//! their sidecars) on frames the simulator renders here, from a building none of the
//! training data came from: the 2D detector must find most furniture-sized objects and
//! the Frustum PointNet must turn them into finite, plausibly sized 3D boxes, a fair share
//! of them overlapping the true boxes.
//!
//! Skipped, with a message, only when the model files are absent (a checkout before the
//! models were trained); once they are committed the test always runs.

use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use garvey_dataset::{DatasetReader, ImageEncoding, Split};
use garvey_perception::dataset_frames::read_labelled_frame;
use garvey_perception::detector::{Detector, FrameInput};
use garvey_perception::evaluation::{EvalOptions, ProposalSource, evaluate_pipeline};
use garvey_perception::pipeline::{OnnxPipeline, OnnxPipelineConfig, resolve_model_path};
use garvey_perception::proposals::iou_2d;
use garvey_sim::export::{ExportSpec, ExportUnits, export_sunrgbd, split_of_unit};
use std::path::PathBuf;

/// A unit seed of the test split, far from the seeds the committed models saw (1000+).
fn held_out_seed() -> u64 {
    (50_000..)
        .find(|s| split_of_unit(*s) == Split::Test)
        .unwrap()
}

/// The committed pipeline and a fresh 8-frame export of a held-out building, or `None`
/// (with a message) when the model files are absent.
fn fixture(tag: &str) -> Option<(OnnxPipeline, PathBuf, usize)> {
    let config = OnnxPipelineConfig::default();
    let paths = [&config.detector_model, &config.box_model].map(|p| resolve_model_path(p));
    if let Some(missing) = paths.iter().find(|p| !p.exists()) {
        eprintln!(
            "SKIPPED committed_models: {} is absent (train it with training/detector2d/train.py \
             and training/frustum/train.py, see their headers)",
            missing.display()
        );
        return None;
    }
    let taxonomy = Taxonomy::embedded();
    let pipeline = OnnxPipeline::load(&config, &taxonomy).expect("committed models load");
    let dir = std::env::temp_dir().join(format!(
        "garvey-committed-models-{tag}-{}",
        std::process::id()
    ));
    let spec = ExportSpec {
        frames: 8,
        seed: held_out_seed(),
        units: ExportUnits::Mixed,
        width: 320,
        height: 240,
        depth_points: 12_000,
        image: ImageEncoding::Png,
        overwrite: true,
        ..ExportSpec::default()
    };
    export_sunrgbd(&spec, &taxonomy, &dir, &|| {}).expect("export frames");
    Some((pipeline, dir, spec.frames))
}

#[test]
fn committed_models_detect_furniture_in_a_rendered_frame() {
    let Some((mut pipeline, dir, frames)) = fixture("detect") else {
        return;
    };
    let taxonomy = Taxonomy::embedded();
    let reader = DatasetReader::open(&dir).unwrap();
    let mapper = garvey_dataset::ClassMapper::new(&taxonomy)
        .with_aliases(&garvey_dataset::ClassAliases::embedded());

    let (mut big, mut found) = (0usize, 0usize);
    let (mut boxes, mut found_3d) = (0usize, 0usize);
    for id in 1..=frames as u32 {
        let mut skips = garvey_dataset::SkipReport::default();
        let lf = read_labelled_frame(&reader, id, &mapper, &mut skips).unwrap();
        assert!(skips.is_empty(), "{skips:?}");
        let out = pipeline
            .detect(&FrameInput {
                frame: &lf.frame,
                truth: None,
            })
            .unwrap();
        for (name, b2, b3) in &lf.labels {
            let kind = taxonomy.object(taxonomy.object_id(name).unwrap()).kind;
            // Furniture-sized: furniture and fixtures at least 40 x 40 pixels.
            let large = b2[2] - b2[0] >= 40.0 && b2[3] - b2[1] >= 40.0;
            if matches!(kind, ObjectKind::Furniture | ObjectKind::Fixture) && large {
                big += 1;
                if out
                    .proposals
                    .iter()
                    .any(|p| taxonomy.object_name(p.class) == name && iou_2d(&p.bbox, b2) >= 0.5)
                {
                    found += 1;
                }
                if out.detections.iter().any(|d| {
                    taxonomy.object_name(d.class) == name && d.box_upright_depth.iou(b3) >= 0.25
                }) {
                    found_3d += 1;
                }
            }
        }
        for d in &out.detections {
            let b = d.box_upright_depth;
            let size = b.size();
            assert!(
                b.center.is_finite() && size.is_finite() && b.yaw.is_finite(),
                "{d:?}"
            );
            assert!(
                size.min_element() > 0.0 && size.max_element() < 6.0,
                "implausible size {size} for {}",
                taxonomy.object_name(d.class)
            );
            // In front of the camera (upright depth: y forward), within the depth range.
            assert!(
                b.center.y > 0.0 && b.center.y < 10.0,
                "centre {} behind or far",
                b.center
            );
            boxes += 1;
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(big >= 4, "only {big} furniture-sized objects in the frames");
    let recall = found as f32 / big as f32;
    assert!(
        recall >= 0.6, // 0.78 when committed
        "2D recall {recall:.2} ({found} of {big} furniture-sized objects)"
    );
    assert!(boxes > 0, "no 3D boxes");
    // The committed models reach 3D IoU >= 0.25 for about half of these objects (0.56 when
    // committed); a broken frustum or decoding convention gives next to none.
    let recall_3d = found_3d as f32 / big as f32;
    eprintln!(
        "2D recall {recall:.2}, 3D recall@0.25 {recall_3d:.2} of {big} objects, {boxes} boxes"
    );
    assert!(
        recall_3d >= 0.3,
        "3D recall@0.25 {recall_3d:.2} ({found_3d} of {big} furniture-sized objects)"
    );
}

#[test]
fn eval_on_ground_truth_boxes_writes_a_dataset_of_detected_labels() {
    let Some((mut pipeline, dir, frames)) = fixture("eval") else {
        return;
    };
    let taxonomy = Taxonomy::embedded();
    let out = dir.with_extension("labels");
    let options = EvalOptions {
        split: Split::Test,
        limit: None,
        source: ProposalSource::GroundTruth,
        write_labels: Some(out.clone()),
        labels_min_score: 0.0,
        class_aliases: garvey_dataset::ClassAliases::embedded(),
    };
    let report = evaluate_pipeline(&mut pipeline, &dir, &taxonomy, &options).unwrap();
    let original = DatasetReader::open(&dir).unwrap();
    let test_frames = original.ids(Split::Test).unwrap().len();
    assert!(test_frames > 0 && test_frames <= frames);
    assert_eq!(report.frames, test_frames);
    assert_eq!(report.proposals, "ground_truth");
    // Every labelled box was a proposal: 2D recall is 1 for every class the nets know.
    for (name, r) in &report.recall2d {
        let known = taxonomy
            .object_id(name)
            .ok()
            .and_then(|c| pipeline.box_class_index(c))
            .is_some();
        if known {
            assert!((r - 1.0).abs() < 1e-6, "{name}: recall {r}");
        }
    }
    assert!(report.miou3d > 0.0 && report.miou3d <= 1.0, "{report:?}");
    assert!(report.latency_ms["box_net"] > 0.0);
    // Difficulty levels nest (easy within moderate within hard within all), and `all`
    // is the kind's pooled recall over all its labels.
    let furniture = &report.recall2d_by_difficulty["furniture"];
    let n = |l: &str| furniture.get(l).map_or(0, |r| r.positives);
    assert!(n("easy") <= n("moderate") && n("moderate") <= n("hard") && n("hard") <= n("all"));
    assert!(n("easy") > 0, "{furniture:?}");
    let all_furniture: usize = report
        .positives
        .iter()
        .filter(|(name, _)| {
            taxonomy
                .object_id(name)
                .is_ok_and(|c| taxonomy.object(c).kind == ObjectKind::Furniture)
        })
        .map(|(_, n)| n)
        .sum();
    assert_eq!(n("all"), all_furniture);
    assert!((furniture["all"].recall - report.recall2d_by_kind["furniture"]).abs() < 1e-4);
    // The written labels read back as a dataset: same ids, calib and scenes, one line
    // per 3D detection.
    let written = DatasetReader::open(&out).unwrap();
    let ids = written.ids(Split::Test).unwrap();
    assert_eq!(ids.len(), test_frames);
    let mut boxes = 0;
    for id in ids {
        assert_eq!(
            written.read_scene(id).unwrap(),
            original.read_scene(id).unwrap()
        );
        written.read_calib(id).unwrap();
        boxes += written.read_labels(id).unwrap().len();
    }
    assert!(boxes > 0);
    // A second split written into the same folder keeps the first one's list.
    let val = EvalOptions {
        split: Split::Val,
        ..options
    };
    evaluate_pipeline(&mut pipeline, &dir, &taxonomy, &val).unwrap();
    let written = DatasetReader::open(&out).unwrap();
    assert_eq!(written.ids(Split::Test).unwrap().len(), test_frames);
    assert_eq!(
        written.ids(Split::Val).unwrap(),
        original.ids(Split::Val).unwrap()
    );
    let readme = std::fs::read_to_string(out.join("README.txt")).unwrap();
    assert!(
        readme.contains("test split:") && readme.contains("val split:"),
        "{readme}"
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&out).ok();
}
