//! Speed of folding one 640 x 480 depth frame into the occupancy grid at the default
//! stride (every 4th pixel: 19 200 rays of up to 4 m at 0.05 m): a room 3 m ahead, with a
//! floor below the wall, seen from the chair's camera 1.2 m up.
//!
//! `cargo bench -p garvey-maps --bench mapping`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_maps::mapping::{MappingConfig, OccupancyMapper};
use glam::Vec3;
use std::hint::black_box;

/// Depth of a wall 3 m ahead of the camera, or of the floor where the floor comes first.
fn frame() -> RgbdFrame {
    let k = CameraIntrinsics::zed2_like(640, 480);
    let frames = CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, -0.2);
    let map_from_optical = frames.map_from_optical();
    let camera = map_from_optical.translation;
    let mut depth_m = Vec::with_capacity(640 * 480);
    for v in 0..480 {
        for u in 0..640 {
            let ray = Vec3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
            let dir = map_from_optical.transform_vector(ray);
            let to_wall = 3.0 / dir.x.max(1e-6);
            let to_floor = if dir.z < 0.0 {
                -camera.z / dir.z
            } else {
                f32::INFINITY
            };
            depth_m.push(to_wall.min(to_floor));
        }
    }
    RgbdFrame {
        stamp_s: 0.0,
        intrinsics: k,
        frames,
        rgb: Vec::new(),
        depth_m,
    }
}

fn bench(c: &mut Criterion) {
    let frame = frame();
    let mut mapper = OccupancyMapper::growing(MappingConfig::default());
    let u = mapper.insert_frame(&frame).unwrap();
    assert_eq!(u.rays, 160 * 120);
    assert!(u.obstacle_hits > 1000);
    c.bench_function("one 640 x 480 frame, stride 4", |b| {
        b.iter(|| mapper.insert_frame(black_box(&frame)).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
