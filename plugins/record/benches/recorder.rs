//! Recorder overhead: the same App ticking 640x480 RGB-D frames with and without the MCAP
//! recorder. The difference per tick is what recording adds to a mission's main loop;
//! `drain` also includes the writer thread finishing the file, i.e. the full cost when
//! the writer cannot run beside the mission.
//!
//! `cargo bench -p garvey-record --bench recorder`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::prelude::*;
use garvey_record::RecordPlugin;
use garvey_record::plugin::RecordConfig;
use garvey_record::writer::{ChunkCompression, RecorderOptions};
use std::time::Instant;

const W: u32 = 640;
const H: u32 = 480;

fn sense(
    clock: Res<MissionClock>,
    mut latest: ResMut<LatestFrame>,
    mut w: MessageWriter<FrameCaptured>,
) {
    // Reuse the buffers: the cost measured is recording, not making frames.
    let frame = latest.0.get_or_insert_with(|| RgbdFrame {
        stamp_s: 0.0,
        intrinsics: CameraIntrinsics::zed2_like(W, H),
        frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, 0.0),
        rgb: (0..W * H * 3).map(|i| (i % 251) as u8).collect(),
        depth_m: (0..W * H).map(|i| 0.5 + (i % 700) as f32 * 0.01).collect(),
    });
    frame.stamp_s = clock.time_s;
    w.write(FrameCaptured {
        stamp_s: clock.time_s,
    });
}

fn app(record: Option<(&std::path::Path, ChunkCompression)>) -> App {
    let mut app = App::new();
    app.world.spawn((Robot::default(), RobotPose::default()));
    for i in 0..30 {
        app.world.spawn(DetectedObject {
            id: ObjectId(i),
            class: ObjectClassId((i % 5) as u16),
            bbox: OrientedBox::new(Vec3::new(i as f32 * 0.3, 1.0, 0.4), Vec3::splat(0.5), 0.1),
            confidence: 0.7,
            observations: 2,
            last_seen_s: 0.0,
            room: None,
        });
    }
    app.add_systems(Stage::Sense, sense);
    if let Some((p, compression)) = record {
        let config = RecordConfig {
            path: Some(p.to_path_buf()),
            options: RecorderOptions {
                compression,
                ..RecorderOptions::default()
            },
            ..RecordConfig::default()
        };
        app.add_plugin(RecordPlugin::new(config)).unwrap();
    }
    app
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("recorder_640x480");
    g.sample_size(10);
    let mut base = app(None);
    g.bench_function("tick_without_recorder", |b| b.iter(|| base.update()));
    let mut rec = app(Some((
        &dir.path().join("bench.mcap"),
        ChunkCompression::default(),
    )));
    g.bench_function("tick_with_recorder", |b| b.iter(|| rec.update()));
    drop(rec);
    // Full cost, writer included: 100 ticks then finalising the file.
    for (name, compression) in [
        ("100_ticks_with_recorder_drain_zstd", ChunkCompression::Zstd),
        ("100_ticks_with_recorder_drain_lz4", ChunkCompression::Lz4),
    ] {
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    let path = dir.path().join("drain.mcap");
                    let start = Instant::now();
                    let mut a = app(Some((&path, compression)));
                    for _ in 0..100 {
                        a.update();
                    }
                    drop(a);
                    total += start.elapsed();
                }
                total
            })
        });
    }
    g.bench_function("100_ticks_without_recorder", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for _ in 0..iters {
                let start = Instant::now();
                let mut a = app(None);
                for _ in 0..100 {
                    a.update();
                }
                total += start.elapsed();
            }
            total
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
