//! A user's COCO-trained torchvision detector as garvey's 2D detector, end to end, on the
//! committed few-KB fixture `tests/fixtures/coco_tiny.onnx` (training/coco/make_fixture.py:
//! the signature and sidecar of `export_torchvision.py`'s exports, fixed detections whose
//! scores scale with the frame's brightness). Its COCO labels must become taxonomy
//! classes by the sidecar's mapping, unmapped ones and those under the threshold dropped,
//! and the kept furniture must get 3D boxes from the committed Frustum PointNet, as the
//! proposals of garvey's own detector do. A sidecar that disagrees with the graph, or maps
//! to a class outside the taxonomy, is refused at load naming what is wrong.

use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::plugin::{PluginRegistry, PluginSettings};
use garvey_core::taxonomy::Taxonomy;
use garvey_perception::detector::{Detector, FrameDetections, FrameInput};
use garvey_perception::oracle::OracleConfig;
use garvey_perception::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/coco_tiny.onnx")
}

/// The fixture as detector; the simulator's (absent) truth stands in for the target
/// detector, so the frame's detections are the COCO detector's alone.
fn config(model: PathBuf) -> OnnxPipelineConfig {
    OnnxPipelineConfig {
        detector_model: model,
        target_oracle: Some(OracleConfig::default()),
        ..Default::default()
    }
}

/// A 128x96 frame of one grey level (twice the fixture's 64x48 input) before a wall 2 m away.
fn frame(grey: u8) -> RgbdFrame {
    let (w, h) = (128, 96);
    RgbdFrame {
        stamp_s: 0.0,
        intrinsics: CameraIntrinsics::zed2_like(w, h),
        frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, -0.1),
        rgb: vec![grey; (w * h * 3) as usize],
        depth_m: vec![2.0; (w * h) as usize],
    }
}

fn detect(config: &OnnxPipelineConfig, grey: u8) -> FrameDetections {
    let taxonomy = Taxonomy::embedded();
    let mut pipeline = OnnxPipeline::load(config, &taxonomy).expect("the fixture loads");
    pipeline
        .detect(&FrameInput {
            frame: &frame(grey),
            truth: None,
        })
        .expect("the fixture runs")
}

/// (class name, box, score) of each proposal.
fn proposals(d: &FrameDetections) -> Vec<(String, [f32; 4], f32)> {
    let t = Taxonomy::embedded();
    d.proposals
        .iter()
        .map(|p| (t.object_name(p.class).to_string(), p.bbox, p.score))
        .collect()
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-3
}

#[test]
fn coco_labels_become_taxonomy_classes_and_furniture_gets_3d_boxes() {
    let d = detect(&config(fixture()), 128);
    let got = proposals(&d);
    // The graph's boxes are at 64x48: twice that in the frame. person, N/A and a label
    // past the 91 are dropped, bed is under the sidecar's 0.3.
    let want = [
        ("chair", [8.0, 12.0, 48.0, 84.0], 0.9),
        ("sofa", [68.0, 20.0, 120.0, 80.0], 0.8),
        ("phone", [80.0, 60.0, 92.0, 72.0], 0.7),
    ];
    assert_eq!(got.len(), want.len(), "{got:?}");
    for ((name, bbox, score), (wn, wb, ws)) in got.iter().zip(want) {
        assert_eq!(name, wn, "{got:?}");
        assert!(bbox.iter().zip(wb).all(|(a, b)| close(*a, b)), "{got:?}");
        assert!(close(*score, ws), "{got:?}");
    }
    // chair and sofa through the Frustum PointNet; the phone is a search target, which it
    // has no box for.
    let t = Taxonomy::embedded();
    let names: Vec<&str> = d
        .detections
        .iter()
        .map(|x| t.object_name(x.class))
        .collect();
    assert_eq!(names, ["chair", "sofa"]);
    assert_eq!(d.warnings.unknown_classes, 1, "{:?}", d.warnings);
    assert_eq!(d.warnings.empty_frustums, 0, "{:?}", d.warnings);
    for (x, p) in d.detections.iter().zip(&d.proposals) {
        assert_eq!(x.bbox_2d, Some(p.bbox));
        assert_eq!(x.score, p.score);
        let b = x.box_upright_depth;
        let size = b.size();
        assert!(b.center.is_finite() && b.yaw.is_finite(), "{b:?}");
        assert!(
            size.min_element() > 0.0 && size.max_element() < 5.0,
            "{b:?}"
        );
        let range = b.center.length();
        assert!(
            (1.0..4.0).contains(&range),
            "a box {range} m away, the wall at 2: {b:?}"
        );
        assert!(x.box_map.center.is_finite());
    }
    assert!(d.latency.detector_ms > 0.0 && d.latency.box_net_ms > 0.0);
}

#[test]
fn the_score_threshold_comes_from_the_sidecar_unless_configured() {
    let t = Taxonomy::embedded();
    let names = |d: &FrameDetections| -> Vec<String> {
        d.proposals
            .iter()
            .map(|p| t.object_name(p.class).to_string())
            .collect()
    };
    // A frame of mean 0.2 scales the scores by 0.4: chair 0.36 and sofa 0.32 pass the
    // sidecar's 0.3, the phone's 0.28 does not.
    let dim = detect(&config(fixture()), 51);
    assert_eq!(names(&dim), ["chair", "sofa"], "{:?}", proposals(&dim));
    let strict = OnnxPipelineConfig {
        score_threshold: Some(0.85),
        ..config(fixture())
    };
    assert_eq!(names(&detect(&strict, 128)), ["chair"]);
    // A black frame: the graph outputs no detection at all.
    let black = detect(&config(fixture()), 0);
    assert!(black.proposals.is_empty() && black.detections.is_empty());
}

/// A copy of the fixture in a fresh directory, its sidecar passed through `edit`.
fn edited_copy(tag: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("coco-{tag}"));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("coco.onnx");
    std::fs::copy(fixture(), &model).unwrap();
    let sidecar = std::fs::read_to_string(fixture().with_extension("toml")).unwrap();
    let edited = edit(&sidecar);
    assert_ne!(edited, sidecar, "the edit changed nothing");
    std::fs::write(dir.join("coco.toml"), edited).unwrap();
    model
}

fn load_error(model: PathBuf) -> String {
    OnnxPipeline::load(&config(model), &Taxonomy::embedded())
        .err()
        .expect("refused")
        .to_string()
}

#[test]
fn a_sidecar_naming_outputs_the_export_lacks_is_refused_naming_them() {
    let model = edited_copy("outputs", |s| {
        s.replace("name = \"labels\"", "name = \"classes\"")
    });
    let err = load_error(model);
    assert!(err.contains("coco-outputs/coco.onnx"), "{err}");
    assert!(
        err.contains("sidecar output `classes` is not in the graph"),
        "{err}"
    );
    assert!(
        err.contains("graph output `labels` is not in the sidecar"),
        "{err}"
    );
}

#[test]
fn an_export_without_the_labels_output_is_refused_naming_it() {
    use garvey_onnx::sidecar::{Dim, ElementType};
    use garvey_onnx::test_model::{spec, unary_model};
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("coco-no-labels");
    std::fs::create_dir_all(&dir).unwrap();
    let shape = [Dim::Fixed(3), Dim::Fixed(48), Dim::Fixed(64)];
    let image = spec("image", ElementType::Float32, &shape);
    let scores = spec("scores", ElementType::Float32, &shape);
    let model = dir.join("coco.onnx");
    std::fs::write(&model, unary_model("Identity", &image, &scores)).unwrap();
    // The fixture's sidecar with only the output this graph has.
    let sidecar = std::fs::read_to_string(fixture().with_extension("toml")).unwrap();
    let start = sidecar.find("[[outputs]]").unwrap();
    let scores_at = sidecar.find("name = \"scores\"").unwrap();
    let rest = &sidecar[scores_at..];
    let end = scores_at + rest.find("\n\n").unwrap();
    let only_scores = format!(
        "{}[[outputs]]\nname = \"scores\"\ndtype = \"float32\"\nshape = [3, 48, 64]{}",
        &sidecar[..start],
        &sidecar[end..]
    );
    std::fs::write(dir.join("coco.toml"), only_scores).unwrap();
    let err = load_error(model);
    assert!(err.contains("coco-no-labels/coco.onnx"), "{err}");
    assert!(err.contains("no output `boxes`, `labels`"), "{err}");
}

#[test]
fn a_mapping_outside_the_taxonomy_is_refused_naming_the_class() {
    let to = edited_copy("to-unknown", |s| {
        s.replace("\"cup\" = \"mug\"", "\"cup\" = \"coffee_mug\"")
    });
    let err = load_error(to);
    assert!(err.contains("coco-to-unknown/coco.onnx"), "{err}");
    assert!(err.contains("`cup` to `coffee_mug`"), "{err}");
    let from = edited_copy("from-unknown", |s| {
        s.replace("\"couch\" = \"sofa\"", "\"sofa bed\" = \"sofa\"")
    });
    let err = load_error(from);
    assert!(
        err.contains("maps `sofa bed`, which is not one of"),
        "{err}"
    );
}

#[test]
fn a_mission_selects_it_by_detector_model() {
    let mut registry = PluginRegistry::new();
    garvey_perception::register(&mut registry);
    let mut s = PluginSettings::empty("perception", "onnx");
    let path = fixture().display().to_string();
    s.table
        .insert("detector_model".into(), toml::Value::String(path));
    assert!(registry.build(&s).is_ok());
    let bad = edited_copy("mission", |s| {
        s.replace("\"book\" = \"books\"", "\"book\" = \"bookz\"")
    });
    let mut s = PluginSettings::empty("perception", "onnx");
    s.table.insert(
        "detector_model".into(),
        toml::Value::String(bad.display().to_string()),
    );
    let err = registry.build(&s).err().expect("refused").to_string();
    assert!(err.contains("`book` to `bookz`"), "{err}");
}
