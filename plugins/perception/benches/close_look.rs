//! One close look (#22's cost goal, at most 30 ms on 2 cores): a 640x480 frame of a table
//! top through the target detector (frame to tensor, ONNX session, peak decoding, the 3D
//! step from depth) and fusion of what it found. The frame is synthetic (the detector's
//! cost does not depend on what it shows); the model is the committed one.
//!
//! `cargo bench -p garvey-perception --bench close_look` (skipped with a message when the
//! model or ONNX Runtime is absent).

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::Taxonomy;
use garvey_perception::detector::Detection3d;
use garvey_perception::fusion::{FusionConfig, FusionInput, ObjectFusion};
use garvey_perception::target_detector::{TargetDetector, TargetDetectorConfig};
use std::hint::black_box;

fn table_top() -> RgbdFrame {
    let (w, h) = (640u32, 480u32);
    RgbdFrame {
        stamp_s: 0.0,
        intrinsics: CameraIntrinsics::zed2_like(w, h),
        frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, -0.5),
        rgb: (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect(),
        depth_m: (0..w * h).map(|i| 1.0 + (i / w) as f32 / 400.0).collect(),
    }
}

fn close_look(c: &mut Criterion) {
    let taxonomy = Taxonomy::embedded();
    let mut det = match TargetDetector::load(&TargetDetectorConfig::default(), &taxonomy) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("SKIPPED close_look: {e}");
            return;
        }
    };
    let frame = table_top();
    // The first stage alone, for the verifier's share of the look.
    let first_only = TargetDetectorConfig {
        verifier: None,
        ..Default::default()
    };
    if let Ok(mut first) = TargetDetector::load(&first_only, &taxonomy) {
        c.bench_function("close_look/640x480 first stage only", |b| {
            b.iter(|| black_box(first.detect_2d(black_box(&frame)).expect("detects")))
        });
    }
    let (proposals, _) = det.detect_2d(&frame).expect("detects");
    eprintln!("{} hits on the bench frame", proposals.len());
    let mut fusion = ObjectFusion::new(FusionConfig::default());
    let mut stamp = 0.0;
    c.bench_function("close_look/640x480", |b| {
        b.iter(|| {
            let (found, _, _) = det.detect(black_box(&frame)).expect("detects");
            let inputs: Vec<FusionInput> = found.iter().map(Detection3d::fusion_input).collect();
            stamp += 0.1;
            black_box(fusion.update(stamp, &inputs));
        })
    });
}

criterion_group!(benches, close_look);
criterion_main!(benches);
