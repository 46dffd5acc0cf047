//! Ray-casting throughput of the simulated RGB-D camera: full frames (RGB, depth with
//! noise and dropout, masks) at 640x480 and 320x240 in a furnished room, plus ground
//! truth and the cheap instance mask. `render_*` renders into reused buffers, as the
//! simulator does; `render_new_buffers_*` allocates a fresh frame each time. Throughput is reported in rays (pixels) per second.
//!
//! `cargo bench -p garvey-sim --bench camera`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use garvey_core::ecs::CameraIntrinsics;
use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::camera::{RayScene, RenderSettings, RenderedFrame};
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

/// CPU seconds this process has used (all threads), from /proc/self/stat (Linux; 100 Hz
/// clock ticks). `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Rays per CPU-second: a figure that stays meaningful on a machine shared with other jobs,
/// where wall-clock throughput measures the contention as much as the code.
fn cpu_time_report(name: &str, scene: &RayScene, frames: &CameraFrames) {
    let k = CameraIntrinsics::zed2_like(640, 480);
    let n = 20;
    let (Some(cpu0), wall0) = (cpu_seconds(), std::time::Instant::now()) else {
        return;
    };
    let mut frame = RenderedFrame::default();
    for i in 0..n {
        scene.render_into(frames, &k, &RenderSettings::default(), i, &mut frame);
        black_box(&frame);
    }
    let cpu = cpu_seconds().unwrap_or(cpu0) - cpu0;
    let wall = wall0.elapsed().as_secs_f64();
    let rays = (n * 640 * 480) as f64;
    let cpu1 = cpu_seconds().unwrap_or(cpu0);
    for _ in 0..n {
        black_box(scene.instance_mask(frames, &k));
    }
    let mask_cpu = cpu_seconds().unwrap_or(cpu1) - cpu1;
    let cpu2 = cpu_seconds().unwrap_or(cpu1);
    for i in 0..n {
        scene.render_into(frames, &k, &RenderSettings::noiseless(), i, &mut frame);
        black_box(&frame);
    }
    let clean_cpu = cpu_seconds().unwrap_or(cpu2) - cpu2;
    eprintln!(
        "{name}: 640x480 render without noise: {:.1} M rays per CPU-second",
        rays / clean_cpu.max(1e-9) / 1e6
    );
    eprintln!(
        "{name}: 640x480 instance mask only: {:.1} M rays per CPU-second",
        rays / mask_cpu.max(1e-9) / 1e6
    );
    eprintln!(
        "{name}: 640x480 render: {:.1} M rays per CPU-second ({:.2} CPU-ms per frame), \
         wall {:.1} ms per frame on {} rayon threads",
        rays / cpu / 1e6,
        cpu * 1e3 / n as f64,
        wall * 1e3 / n as f64,
        rayon::current_num_threads()
    );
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
        cpu_time_report(name, &scene, &frames);
        for (w, h) in [(640u32, 480u32), (320, 240)] {
            let k = CameraIntrinsics::zed2_like(w, h);
            g.throughput(Throughput::Elements((w * h) as u64));
            // As the simulator renders: frame after frame into the same buffers.
            let mut frame = RenderedFrame::default();
            g.bench_function(format!("{name}/render_{w}x{h}"), |b| {
                b.iter(|| {
                    scene.render_into(&frames, &k, &RenderSettings::default(), 1, &mut frame);
                    black_box(&frame);
                })
            });
            // Fresh buffers every frame: the page faults of 5 MB per 640x480 frame.
            g.bench_function(format!("{name}/render_new_buffers_{w}x{h}"), |b| {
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
