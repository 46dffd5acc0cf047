//! Ray-casting throughput of the simulated RGB-D camera: full frames (RGB, depth with
//! noise and dropout, masks) at 640x480 and 320x240 in a furnished room, plus ground
//! truth and the cheap instance mask. Throughput is reported in rays (pixels) per second.
//!
//! `cargo bench -p garvey-sim --bench camera`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use garvey_core::ecs::CameraIntrinsics;
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::camera::{RayScene, RenderSettings};
use garvey_sim::ground_truth::frame_truth;
use garvey_sim::testing::{furnished_room, part_count};
use garvey_sim::world::SimWorld;
use std::hint::black_box;

fn generated_room() -> SimWorld {
    let t = Taxonomy::embedded();
    let scene = t
        .scene_id("living_room")
        .expect("living_room in the taxonomy");
    garvey_sim::generate::generate_room(scene, 7, &t)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("camera");
    g.sample_size(20);
    for (name, world, pose) in [
        ("fixture", furnished_room(), Pose2::new(2.0, 3.2, 0.0)),
        ("living_room_seed7", generated_room(), {
            let w = generated_room();
            w.start
        }),
    ] {
        let scene = RayScene::new(&world);
        eprintln!(
            "{name}: {} objects, {} parts, {} primitives in the BVH",
            world.objects.len(),
            part_count(&world),
            scene.primitive_count()
        );
        let frames = CameraFrames::new(pose, &CameraMount::default(), 0.2, -0.25);
        for (w, h) in [(640u32, 480u32), (320, 240)] {
            let k = CameraIntrinsics::zed2_like(w, h);
            g.throughput(Throughput::Elements((w * h) as u64));
            g.bench_function(format!("{name}/render_{w}x{h}"), |b| {
                b.iter(|| black_box(scene.render(&frames, &k, &RenderSettings::default(), 1)))
            });
            g.bench_function(format!("{name}/instance_mask_{w}x{h}"), |b| {
                b.iter(|| black_box(scene.instance_mask(&frames, &k)))
            });
            let frame = scene.render(&frames, &k, &RenderSettings::default(), 1);
            g.bench_function(format!("{name}/ground_truth_{w}x{h}"), |b| {
                b.iter(|| black_box(frame_truth(&world, &frame, &frames, &k)))
            });
        }
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("{name}/build_scene"), |b| {
            b.iter(|| black_box(RayScene::new(&world)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
