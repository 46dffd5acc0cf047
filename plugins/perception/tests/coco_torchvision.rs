//! The real architecture: training/coco/export_torchvision.py exports torchvision's
//! fasterrcnn_mobilenet_v3_large_fpn with random weights (no download) at 640x480, and the
//! export runs through garvey's adapter end to end: loaded against its sidecar, its COCO
//! labels mapped to taxonomy classes (only mapped ones come out), its boxes in the frame,
//! and every proposal accounted for by the 3D step (a box, a class the Frustum PointNet
//! lacks, an empty frustum or an invalid box). It also prints the per-stage latency over
//! 5 frames (the figure in docs/DESIGN.md):
//!
//!     GARVEY_TORCH_PYTHON=/path/to/venv/bin/python \
//!         cargo test -p garvey-perception --test coco_torchvision -- --nocapture
//!
//! Needs a Python with torch, torchvision, onnx and onnxruntime: `$GARVEY_TORCH_PYTHON`
//! when set (then a Python without them fails the test: it was asked for), else `python3`
//! when it has them; otherwise the test prints SKIPPED and why, and passes. The 78 MB
//! export goes to cargo's git-ignored target tmp dir, never the source tree.

use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::Taxonomy;
use garvey_perception::detector::{Detector, FrameInput, StageLatency};
use garvey_perception::oracle::OracleConfig;
use garvey_perception::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use std::path::{Path, PathBuf};
use std::process::Command;

const PROBE: &str = "import torch, torchvision, onnx, onnxruntime";

/// The Python to export with, or `None` after a SKIPPED message.
fn torch_python() -> Option<PathBuf> {
    let has_torch = |py: &Path| {
        Command::new(py)
            .args(["-c", PROBE])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if let Some(py) = std::env::var_os("GARVEY_TORCH_PYTHON") {
        let py = PathBuf::from(py);
        assert!(
            has_torch(&py),
            "GARVEY_TORCH_PYTHON={} cannot `{PROBE}`",
            py.display()
        );
        return Some(py);
    }
    let py = PathBuf::from("python3");
    if has_torch(&py) {
        return Some(py);
    }
    eprintln!(
        "\n\n*** SKIPPED coco_torchvision: no Python with torch, torchvision, onnx and \
         onnxruntime (GARVEY_TORCH_PYTHON is unset and python3 cannot `{PROBE}`), so the \
         real fasterrcnn_mobilenet_v3_large_fpn export was not tested ***\n"
    );
    None
}

/// Exports the random-weight MobileNetV3 model. A random model's class scores stay near
/// 1/91 = 0.011, under torchvision's own threshold of 0.05: at 0.013 the graph keeps those
/// above (its 100 best), where 0 sent all 91,000 of 1000 regions x 91 classes through
/// torchvision's NMS (3.8 s a frame instead of 0.7 on 2 busy cores).
fn export(py: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("coco_torchvision/mobilenet_v3.onnx");
    let done = Command::new(py)
        .arg(root.join("training/coco/export_torchvision.py"))
        .args(["--arch", "mobilenet_v3_large_fpn", "--random-weights"])
        .args(["--box-score-thresh", "0.013", "--out"])
        .arg(&out)
        .output()
        .expect("run export_torchvision.py");
    assert!(
        done.status.success(),
        "export_torchvision.py: {}",
        String::from_utf8_lossy(&done.stderr)
    );
    out
}

/// A 640x480 frame of noise before a wall 2.5 m away.
fn frame(seed: u32) -> RgbdFrame {
    let (w, h) = (640, 480);
    let mut x = seed.wrapping_mul(2_654_435_761).max(1);
    let rgb = (0..w * h * 3)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x >> 24) as u8
        })
        .collect();
    RgbdFrame {
        stamp_s: f64::from(seed),
        intrinsics: CameraIntrinsics::zed2_like(w, h),
        frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, -0.1),
        rgb,
        depth_m: vec![2.5; (w * h) as usize],
    }
}

#[test]
fn a_random_weight_mobilenet_v3_export_runs_through_the_adapter() {
    let Some(py) = torch_python() else { return };
    let model = export(&py);
    let taxonomy = Taxonomy::embedded();
    let config = OnnxPipelineConfig {
        detector_model: model,
        score_threshold: Some(0.0),
        target_oracle: Some(OracleConfig::default()),
        ..Default::default()
    };
    let mut pipeline = OnnxPipeline::load(&config, &taxonomy).expect("the export loads");
    let size = pipeline.input_size();
    assert_eq!((size.width, size.height), (640, 480));
    let mapped = pipeline.detector_labels().mapped_classes();
    assert_eq!(mapped.len(), 18, "the mapping's taxonomy classes");
    let mut latency = StageLatency::default();
    let frames = 5;
    let (mut proposals, mut boxes) = (0, 0);
    for seed in 0..=frames {
        let f = frame(seed);
        let d = pipeline
            .detect(&FrameInput {
                frame: &f,
                truth: None,
            })
            .expect("the export runs");
        assert!(!d.proposals.is_empty(), "frame {seed}: no proposal");
        assert!(d.proposals.len() <= config.max_proposals);
        for p in &d.proposals {
            assert!(mapped.contains(&p.class), "{p:?}: not a mapped class");
            let [x1, y1, x2, y2] = p.bbox;
            assert!(0.0 <= x1 && x1 < x2 && x2 <= 640.0, "{p:?}");
            assert!(0.0 <= y1 && y1 < y2 && y2 <= 480.0, "{p:?}");
        }
        let w = d.warnings;
        assert_eq!(
            d.detections.len() as u32 + w.unknown_classes + w.empty_frustums + w.invalid_boxes,
            d.proposals.len() as u32,
            "every proposal is lifted or counted: {w:?}"
        );
        for x in &d.detections {
            assert!(d.proposals.iter().any(|p| Some(p.bbox) == x.bbox_2d));
            assert!(x.box_map.center.is_finite() && x.box_map.size().is_finite());
        }
        // The first frame warms the session up; the others are timed.
        if seed > 0 {
            latency.accumulate(&d.latency);
            proposals += d.proposals.len();
            boxes += d.detections.len();
        }
    }
    assert!(boxes > 0, "no proposal in {frames} frames got a 3D box");
    let mean = latency.scaled(f64::from(frames));
    println!(
        "coco_torchvision: fasterrcnn_mobilenet_v3_large_fpn (random weights) at 640x480, mean of \
         {frames} frames: detector {:.1} ms, preprocess {:.1} ms, proposals {:.2} ms, frustums \
         {:.1} ms, box net {:.1} ms, decode {:.2} ms, total {:.1} ms; {:.1} proposals and {:.1} \
         3D boxes a frame",
        mean.detector_ms,
        mean.preprocess_ms,
        mean.proposals_ms,
        mean.frustum_ms,
        mean.box_net_ms,
        mean.decode_ms,
        mean.total_ms(),
        proposals as f64 / f64::from(frames),
        boxes as f64 / f64::from(frames),
    );
}
