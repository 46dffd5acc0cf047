//! Perception speed at the model input size (320x240) with 16 objects:
//! - `rust/*`: the Rust stages alone (image prep, NMS, frustums, decoding, fusion);
//! - `onnx/pipeline`: the whole ONNX pipeline (2D + 3D) plus fusion, one frame (goal:
//!   at least 10 Hz on 2 cores);
//! - after it, the stage split of 20 more frames in the same process is printed: time in
//!   the two ORT `Session::run` calls versus everything else, i.e. the Rust overhead
//!   (goal: at most 10 % of the session time).
//!
//! `cargo bench -p garvey-perception --bench pipeline`. The ONNX group needs the models
//! under assets/models/ and an ONNX Runtime (garvey-onnx provisions it); it is skipped
//! with a message otherwise.

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::{ObjectClassId, Taxonomy};
use garvey_perception::box_decode::{BoxHeadLayout, FrustumNetRow, decode_box};
use garvey_perception::detector::{Detector, FrameInput};
use garvey_perception::frustum::{FrustumCamera, FrustumConfig, FrustumExtractor, FrustumScratch};
use garvey_perception::fusion::{FusionConfig, FusionInput, ObjectFusion};
use garvey_perception::image_prep::{InputSize, resize_to_chw};
use garvey_perception::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use garvey_perception::proposals::{Proposal2d, ProposalFilter};
use glam::Vec3;
use std::hint::black_box;

fn frame() -> RgbdFrame {
    let k = CameraIntrinsics::zed2_like(320, 240);
    RgbdFrame {
        stamp_s: 0.0,
        intrinsics: k,
        frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, -0.1),
        rgb: (0..320 * 240 * 3).map(|i| (i * 7 % 251) as u8).collect(),
        depth_m: (0..320 * 240)
            .map(|i| 1.5 + (i % 320) as f32 / 200.0)
            .collect(),
    }
}

fn proposals() -> Vec<Proposal2d> {
    (0..16)
        .map(|i| {
            let x = (i % 4) as f32 * 75.0 + 5.0;
            let y = (i / 4) as f32 * 55.0 + 5.0;
            Proposal2d {
                bbox: [x, y, x + 60.0, y + 45.0],
                class: ObjectClassId((i % 10) as u16),
                score: 0.5 + i as f32 * 0.01,
            }
        })
        .collect()
}

fn rust_stages(c: &mut Criterion) {
    let f = frame();
    let props = proposals();
    let mut g = c.benchmark_group("rust");
    let mut buf = Vec::new();
    g.bench_function("resize_640x480_to_320x240", |b| {
        let big: Vec<u8> = (0..640 * 480 * 3).map(|i| (i % 251) as u8).collect();
        b.iter(|| {
            resize_to_chw(
                black_box(&big),
                640,
                480,
                InputSize {
                    width: 320,
                    height: 240,
                },
                &mut buf,
            )
            .unwrap()
        })
    });
    g.bench_function("nms_50", |b| {
        let many: Vec<Proposal2d> = (0..50)
            .map(|i| Proposal2d {
                bbox: [i as f32 * 3.0, 10.0, i as f32 * 3.0 + 40.0, 60.0],
                class: ObjectClassId((i % 5) as u16),
                score: (i as f32 * 0.37) % 1.0,
            })
            .collect();
        b.iter(|| ProposalFilter::default().apply(black_box(many.clone())))
    });
    let ex = FrustumExtractor::new(FrustumConfig {
        num_point: 512,
        ..Default::default()
    });
    let cam = FrustumCamera::new(f.intrinsics, &f.frames);
    let mut scratch = FrustumScratch::default();
    g.bench_function("frustums_16", |b| {
        b.iter(|| {
            for (i, p) in props.iter().enumerate() {
                black_box(ex.from_frame(&f, &cam, p, i, &mut scratch).unwrap());
            }
        })
    });
    let layout = BoxHeadLayout {
        num_heading_bin: 12,
        mean_sizes: vec![Vec3::ONE; 40],
    };
    let cloud = ex.from_frame(&f, &cam, &props[0], 0, &mut scratch).unwrap();
    let seg: Vec<f32> = (0..1024).map(|i| (i % 3) as f32).collect();
    let params = vec![0.1f32; layout.len()];
    g.bench_function("decode_16", |b| {
        b.iter(|| {
            for _ in 0..16 {
                let row = FrustumNetRow {
                    points: &cloud.points,
                    seg_logits: &seg,
                    center_offset: [0.0; 3],
                    box_params: &params,
                };
                black_box(decode_box(&row, &layout, 0.2).unwrap());
            }
        })
    });
    g.bench_function("fusion_16_into_64", |b| {
        let dets: Vec<FusionInput> = (0..16)
            .map(|i| FusionInput {
                class: ObjectClassId((i % 10) as u16),
                score: 0.8,
                bbox: garvey_core::geometry::OrientedBox::new(
                    Vec3::new(i as f32, 2.0, 0.4),
                    Vec3::new(0.8, 0.6, 0.8),
                    0.3,
                ),
            })
            .collect();
        let mut fusion = ObjectFusion::new(FusionConfig::default());
        for k in 0..4 {
            let shifted: Vec<FusionInput> = dets
                .iter()
                .map(|d| FusionInput {
                    bbox: garvey_core::geometry::OrientedBox {
                        center: d.bbox.center + Vec3::new(0.0, 3.0 * k as f32, 0.0),
                        ..d.bbox
                    },
                    ..*d
                })
                .collect();
            fusion.update(0.0, &shifted);
        }
        let mut t = 1.0;
        b.iter(|| {
            t += 0.1;
            black_box(fusion.update(t, &dets));
        })
    });
    g.finish();
}

fn onnx_pipeline(c: &mut Criterion) {
    let taxonomy = Taxonomy::embedded();
    let mut pipeline = match OnnxPipeline::load(&OnnxPipelineConfig::default(), &taxonomy) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("onnx benches skipped: {e}");
            return;
        }
    };
    let f = frame();
    let mut g = c.benchmark_group("onnx");
    g.sample_size(20);
    let mut fusion = ObjectFusion::new(FusionConfig::default());
    g.bench_function("pipeline", |b| {
        b.iter(|| {
            let d = pipeline
                .detect(&FrameInput {
                    frame: &f,
                    truth: None,
                })
                .unwrap();
            let inputs: Vec<FusionInput> = d
                .detections
                .iter()
                .map(|x| FusionInput {
                    class: x.class,
                    score: x.score,
                    bbox: x.box_map,
                })
                .collect();
            black_box(fusion.update(0.0, &inputs));
        })
    });
    // The same frame's stage split, for the overhead figure.
    let mut sum = garvey_perception::detector::StageLatency::default();
    let n = 20;
    for _ in 0..n {
        sum.accumulate(
            &pipeline
                .detect(&FrameInput {
                    frame: &f,
                    truth: None,
                })
                .unwrap()
                .latency,
        );
    }
    let l = sum.scaled(n as f64);
    eprintln!(
        "stage split (ms): preprocess {:.2} detector {:.2} proposals {:.2} frustum {:.2} box_net {:.2} decode {:.2}; rust overhead {:.1}% of session time",
        l.preprocess_ms,
        l.detector_ms,
        l.proposals_ms,
        l.frustum_ms,
        l.box_net_ms,
        l.decode_ms,
        100.0 * (l.total_ms() - l.session_ms()) / l.session_ms().max(1e-9)
    );
    g.finish();
}

criterion_group!(benches, rust_stages, onnx_pipeline);
criterion_main!(benches);
