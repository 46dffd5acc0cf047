//! The committed target detector (`assets/models/target_detector.onnx` with its sidecar)
//! on close looks the simulator renders here, at buildings none of its training data came
//! from: it must find most targets in view, put them in the map where they really are,
//! fire rarely on surfaces without one, and refuse a model or a frame it cannot use with
//! a message that names it.

use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use garvey_perception::target_detector::{TargetDetector, TargetDetectorConfig};
use garvey_perception::target_eval::{TargetEvalRule, evaluate_targets};
use garvey_sim::camera::{RayScene, RenderSettings};
use garvey_sim::export_targets::{TargetExportSpec, export_targets};
use garvey_sim::generate::{BuildingSpec, generate, sample_looks_at};

fn detector() -> TargetDetector {
    TargetDetector::load(&TargetDetectorConfig::default(), &Taxonomy::embedded())
        .expect("the committed target detector loads")
}

/// The committed model at one low threshold, where it finds most targets (its sidecar's
/// per-class thresholds trade most of that recall for precision).
fn detector_at(threshold: f32) -> TargetDetector {
    let config = TargetDetectorConfig {
        score_threshold: Some(threshold),
        ..Default::default()
    };
    TargetDetector::load(&config, &Taxonomy::embedded())
        .expect("the committed target detector loads")
}

#[test]
fn committed_target_detector_finds_targets_in_held_out_looks() {
    let taxonomy = Taxonomy::embedded();
    let dir = std::env::temp_dir().join(format!("garvey-target-model-{}", std::process::id()));
    // Seeds the training export (300000 on) never reached.
    let spec = TargetExportSpec {
        first_seed: 910_000,
        units: 2,
        looks_per_target: 2,
        negative_looks: 4,
        overwrite: true,
        ..Default::default()
    };
    export_targets(&spec, &taxonomy, &dir, &|| {}).expect("export looks");
    let run = |det: &mut TargetDetector| {
        evaluate_targets(
            det,
            &taxonomy,
            &dir,
            "all",
            None,
            TargetEvalRule::default(),
            &|| {},
        )
        .unwrap()
    };
    // At a verifier probability of 0.3 the committed models found 10 of these 18 (with
    // 48 false detections in 29 looks); a broken input, crop or decoding convention
    // finds next to none.
    let low = run(&mut detector_at(0.3));
    // At the verifier sidecar's thresholds they fired on at most 1 false target of each
    // class per 100 validation looks, and found 3 of these 18 and none false.
    let chosen = run(&mut detector());
    std::fs::remove_dir_all(&dir).ok();
    eprintln!(
        "at 0.3: recall {:?}, {} false in {} looks; at the sidecar's: recall {:?}, {} false",
        low.recall, low.false_positives, low.frames, chosen.recall, chosen.false_positives
    );
    assert!(low.recall.targets >= 10, "{low:?}");
    let recall = low.recall.recall.unwrap();
    assert!(recall >= 0.3, "recall at 0.3 {recall:.2}: {low:?}");
    assert!(chosen.recall.found >= 2, "{chosen:?}");
    assert!(
        chosen.false_per_100_looks <= 10.0,
        "{} false targets in {} looks at the sidecar's thresholds",
        chosen.false_positives,
        chosen.frames
    );
}

#[test]
fn a_detected_target_is_placed_where_it_lies() {
    let taxonomy = Taxonomy::embedded();
    let world = generate(
        &BuildingSpec::new(BuildingKind::Apartment, 910_010),
        &taxonomy,
    )
    .unwrap();
    let scene = RayScene::new(&world);
    let k = CameraIntrinsics::zed2_like(640, 480);
    let mut det = detector_at(0.3);
    let (mut looked, mut placed) = (0, 0);
    for target in world
        .objects
        .iter()
        .filter(|o| taxonomy.object(o.class).kind == ObjectKind::Target)
    {
        for v in sample_looks_at(
            &world,
            target.room,
            target.bbox.center,
            2,
            (0.8, 1.6),
            0.1,
            7,
        ) {
            let frames = CameraFrames::new(v.pose, &CameraMount::default(), v.pan_rad, v.tilt_rad);
            let r = scene.render(&frames, &k, &RenderSettings::default(), 3);
            let frame = r.to_rgbd(0.0, &k, &frames);
            let (found, _, _) = det.detect(&frame).unwrap();
            looked += 1;
            // The detection of this target: the nearest of its class (others are false).
            let nearest = found
                .iter()
                .filter(|d| d.class == target.class)
                .map(|d| d.box_map.center.distance(target.bbox.center))
                .fold(f32::INFINITY, f32::min);
            if nearest < 1.0 {
                assert!(
                    nearest < 0.3,
                    "{} placed {nearest:.2} m from where it lies",
                    taxonomy.object_name(target.class)
                );
                placed += 1;
            }
        }
    }
    assert!(looked >= 6, "only {looked} looks");
    assert!(placed * 4 >= looked, "placed {placed} of {looked} looks");
}

/// A committed model copied as `name.onnx` into a fresh folder, and its sidecar's text
/// (for the test to write, changed, as `name.toml`).
fn copy_of(committed: &str, name: &str) -> (tempfile::TempDir, std::path::PathBuf, String) {
    let src = garvey_perception::pipeline::resolve_model_path(std::path::Path::new(&format!(
        "assets/models/{committed}.onnx"
    )));
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join(format!("{name}.onnx"));
    std::fs::copy(&src, &model).unwrap();
    let sidecar = std::fs::read_to_string(src.with_extension("toml")).unwrap();
    (dir, model, sidecar)
}

#[test]
fn a_model_whose_classes_are_not_targets_is_refused_naming_it_and_the_class() {
    let taxonomy = Taxonomy::embedded();
    let (dir, model, sidecar) = copy_of("target_detector", "mine");
    for (wrong, says) in [
        ("table", "not a search target"),
        ("spoon", "not in the taxonomy"),
    ] {
        let text = sidecar.replacen("\"keys\"", &format!("\"{wrong}\""), 1);
        std::fs::write(dir.path().join("mine.toml"), text).unwrap();
        let config = TargetDetectorConfig {
            model: model.clone(),
            ..Default::default()
        };
        let err = TargetDetector::load(&config, &taxonomy)
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("mine.onnx") && err.contains(wrong) && err.contains(says),
            "{err}"
        );
    }
}

#[test]
fn a_frame_too_small_is_refused_once_then_skipped() {
    let mut det = detector();
    let k = CameraIntrinsics::zed2_like(8, 8);
    let frame = RgbdFrame {
        stamp_s: 0.0,
        intrinsics: k,
        frames: CameraFrames::new(Pose2::new(0.0, 0.0, 0.0), &CameraMount::default(), 0.0, 0.0),
        rgb: vec![0; 8 * 8 * 3],
        depth_m: vec![1.0; 64],
    };
    let err = det.detect(&frame).err().unwrap().to_string();
    assert!(
        err.contains("8x8") && err.contains("target_detector.onnx"),
        "{err}"
    );
    let (again, _, _) = det.detect(&frame).unwrap();
    assert!(again.is_empty());
}

#[test]
fn a_frame_without_valid_depth_gives_no_target_and_no_crash() {
    let mut det = detector();
    let k = CameraIntrinsics::zed2_like(640, 480);
    let frame = RgbdFrame {
        stamp_s: 0.0,
        intrinsics: k,
        frames: CameraFrames::new(Pose2::new(0.0, 0.0, 0.0), &CameraMount::default(), 0.0, 0.0),
        rgb: (0..640 * 480 * 3).map(|i| (i * 7 % 251) as u8).collect(),
        depth_m: vec![f32::NAN; 640 * 480],
    };
    let (found, _, _) = det.detect(&frame).unwrap();
    assert!(found.is_empty());
}

#[test]
fn a_verifier_whose_classes_are_not_the_detectors_is_refused_naming_it() {
    let taxonomy = Taxonomy::embedded();
    let (dir, model, sidecar) = copy_of("target_verifier", "my_verifier");
    // The detector's classes in another order: each crop's probabilities would be read
    // as the wrong targets.
    let swapped = sidecar.replacen("\"keys\", \"phone\"", "\"phone\", \"keys\"", 1);
    assert_ne!(swapped, sidecar, "the sidecar lists keys, then phone");
    std::fs::write(dir.path().join("my_verifier.toml"), swapped).unwrap();
    let config = TargetDetectorConfig {
        verifier: Some(model),
        ..Default::default()
    };
    let err = TargetDetector::load(&config, &taxonomy)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("my_verifier.onnx") && err.contains("background"),
        "{err}"
    );
}
