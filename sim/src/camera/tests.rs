//! Tests of the ray-cast camera on the hand-made fixtures.

use super::*;
use crate::testing::{furnished_room, walled_room};
use garvey_core::frames::{CameraMount, Pose2};
use glam::Vec2;

fn facing_east_wall() -> (SimWorld, CameraFrames) {
    let w = walled_room(Vec2::new(6.0, 5.0));
    let frames = CameraFrames::new(Pose2::new(3.0, 2.5, 0.0), &CameraMount::default(), 0.0, 0.0);
    (w, frames)
}

#[test]
fn depth_of_a_known_wall_is_right_within_noise() {
    let (w, frames) = facing_east_wall();
    let scene = RayScene::new(&w);
    let k = CameraIntrinsics::zed2_like(160, 120);
    let settings = RenderSettings::default();
    let f = scene.render(&frames, &k, &settings, 5);
    // Camera at x = 3.3 (mount 0.3 ahead); the wall's inner face is at 6 - 0.05.
    let expected = 5.95 - 3.3;
    let sigma = settings.depth_noise_m_per_m2 * expected * expected;
    let mut errors = Vec::new();
    // A band of rows around the horizon sees only that wall; depth along the optical axis
    // is the same in every column of a wall perpendicular to it.
    for v in 50..70 {
        for u in 40..120 {
            let z = f.depth_m[v * 160 + u];
            if z.is_finite() {
                assert!((z - expected).abs() < 4.0 * sigma, "pixel {u},{v}: {z}");
                errors.push(z - expected);
            }
        }
    }
    assert!(errors.len() > 1400, "{} valid pixels", errors.len());
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    let var = errors.iter().map(|e| (e - mean) * (e - mean)).sum::<f32>() / errors.len() as f32;
    assert!(mean.abs() < 0.2 * sigma, "bias {mean}");
    assert!(
        (var.sqrt() / sigma - 1.0).abs() < 0.15,
        "std {} vs {sigma}",
        var.sqrt()
    );
    // Noiseless: exact.
    let clean = scene.render(&frames, &k, &RenderSettings::noiseless(), 5);
    assert!((clean.depth_m[60 * 160 + 80] - expected).abs() < 1e-4);
    assert!((clean.depth_m[60 * 160 + 30] - expected).abs() < 1e-4);
}

#[test]
fn range_limits_make_nan() {
    let (w, frames) = facing_east_wall();
    let scene = RayScene::new(&w);
    let k = CameraIntrinsics::zed2_like(80, 60);
    let settings = RenderSettings {
        max_range_m: 2.0,
        ..RenderSettings::noiseless()
    };
    let f = scene.render(&frames, &k, &settings, 1);
    assert!(f.depth_m[30 * 80 + 40].is_nan());
    // The floor right below is near enough.
    assert!(f.depth_m[59 * 80 + 40].is_finite());
}

#[test]
fn frames_are_deterministic_per_seed() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    let k = CameraIntrinsics::zed2_like(128, 96);
    let frames = CameraFrames::new(w.start, &CameraMount::default(), 0.3, -0.2);
    let s = RenderSettings::default();
    let a = scene.render(&frames, &k, &s, 11);
    let b = scene.render(&frames, &k, &s, 11);
    let c = scene.render(&frames, &k, &s, 12);
    assert_eq!(a.rgb, b.rgb);
    assert_eq!(a.instance, b.instance);
    assert!(
        a.depth_m
            .iter()
            .zip(&b.depth_m)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_ne!(a.rgb, c.rgb);
    assert_eq!(
        a.instance, c.instance,
        "masks do not depend on the noise seed"
    );
}

#[test]
fn masks_show_furniture_with_classes() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    assert!(scene.primitive_count() >= 150);
    let k = CameraIntrinsics::zed2_like(160, 120);
    let frames = CameraFrames::new(w.start, &CameraMount::default(), 0.0, -0.2);
    let f = scene.render(&frames, &k, &RenderSettings::noiseless(), 0);
    let seen: std::collections::BTreeSet<u32> =
        f.instance.iter().copied().filter(|&i| i > 0).collect();
    assert!(seen.len() >= 5, "{seen:?}");
    for (i, (&inst, &cls)) in f.instance.iter().zip(&f.class).enumerate() {
        if inst > 0 {
            assert_eq!(cls, w.objects[inst as usize - 1].class.0 + 1, "pixel {i}");
        } else {
            assert_eq!(cls, 0);
        }
    }
    assert_eq!(scene.instance_mask(&frames, &k), f.instance);
    // The image is not one colour: textures and shading vary.
    let distinct: std::collections::BTreeSet<[u8; 3]> =
        f.rgb.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    assert!(distinct.len() > 500, "{} colours", distinct.len());
}

#[test]
fn single_rays_report_what_they_hit() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    // Straight down onto the dining table top at 0.75 m.
    let hit = scene
        .cast(Vec3::new(4.6, 3.3, 2.0), -Vec3::Z, 10.0)
        .unwrap();
    assert!((hit.point.z - 0.75).abs() < 1e-4, "{hit:?}");
    assert!((hit.normal - Vec3::Z).length() < 1e-5);
    let table = &w.objects[hit.instance as usize - 1];
    assert_eq!(Taxonomy::embedded().object_name(table.class), "table");
    // Up into the ceiling.
    let up = scene.cast(Vec3::new(1.0, 1.0, 1.0), Vec3::Z, 10.0).unwrap();
    assert!((up.t - 1.6).abs() < 1e-4 && up.instance == 0);
}

use garvey_core::taxonomy::Taxonomy;

#[test]
fn preview_png_has_three_panels() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    let k = CameraIntrinsics::zed2_like(320, 240);
    let frames = CameraFrames::new(w.start, &CameraMount::default(), 0.0, -0.25);
    let f = scene.render(&frames, &k, &RenderSettings::default(), 4);
    let truth = crate::ground_truth::frame_truth(&w, &f, &frames, &k);
    let t = Taxonomy::embedded();
    // GARVEY_PREVIEW_OUT=/tmp/x.png keeps the picture for a person to look at.
    let path = std::env::var_os("GARVEY_PREVIEW_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::env::temp_dir().join(format!("garvey-preview-{}.png", std::process::id()))
        });
    save_preview(&path, &f, &truth, &t, "fixture room", 10.0).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (3 * 320, 240 + 28));
    if std::env::var_os("GARVEY_PREVIEW_OUT").is_none() {
        std::fs::remove_file(&path).unwrap();
    }
    // The middle panel is depth-coloured, not a copy of the RGB.
    let (a, b) = (img.get_pixel(100, 150), img.get_pixel(420, 150));
    assert_ne!(a, b);
}

#[test]
fn rendering_into_used_buffers_gives_the_fresh_frame() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    let s = RenderSettings::default();
    let near = CameraFrames::new(w.start, &CameraMount::default(), 0.3, -0.2);
    let away = CameraFrames::new(w.start, &CameraMount::default(), 2.5, 0.4);
    let small = CameraIntrinsics::zed2_like(96, 72);
    let large = CameraIntrinsics::zed2_like(160, 120);
    // NaN != NaN: depth is compared bit for bit.
    let bits = |d: &[f32]| d.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
    let same = |a: &RenderedFrame, b: &RenderedFrame| {
        assert_eq!((a.width, a.height), (b.width, b.height));
        assert_eq!(a.rgb, b.rgb);
        assert_eq!(a.instance, b.instance);
        assert_eq!(a.class, b.class);
        assert_eq!(bits(&a.depth_m), bits(&b.depth_m));
    };
    // Buffers holding another view, first larger and then smaller than the frame.
    let mut reused = scene.render(&away, &large, &s, 3);
    scene.render_into(&near, &small, &s, 11, &mut reused);
    same(&reused, &scene.render(&near, &small, &s, 11));
    scene.render_into(&away, &large, &s, 4, &mut reused);
    let fresh = scene.render(&away, &large, &s, 4);
    same(&reused, &fresh);
    let rgbd = fresh.to_rgbd(1.0, &large, &away);
    let recycled =
        fresh.to_rgbd_reusing(1.0, &large, &away, Some(reused.to_rgbd(0.0, &small, &near)));
    assert_eq!(rgbd.rgb, recycled.rgb);
    assert_eq!(bits(&rgbd.depth_m), bits(&recycled.depth_m));
}

/// `colour = false` (oracle batches) must not change what oracle perception sees: depth,
/// its noise and dropout, and the masks are the full render's, bit for bit.
#[test]
fn a_render_without_colour_has_the_full_renders_depth_and_masks_and_a_black_image() {
    let w = furnished_room();
    let scene = RayScene::new(&w);
    let frames = CameraFrames::new(w.start, &CameraMount::default(), 0.3, -0.2);
    let k = CameraIntrinsics::zed2_like(160, 120);
    let full = RenderSettings::default();
    let geometry = RenderSettings {
        colour: false,
        ..full
    };
    let bits = |d: &[f32]| d.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
    // Into buffers that held a coloured frame: the image must come back black.
    let mut out = scene.render(&frames, &k, &full, 9);
    let coloured = out.clone();
    scene.render_into(&frames, &k, &geometry, 9, &mut out);
    assert_eq!(bits(&out.depth_m), bits(&coloured.depth_m));
    assert_eq!(out.instance, coloured.instance);
    assert_eq!(out.class, coloured.class);
    assert!(coloured.instance.iter().any(|&i| i > 0));
    assert_eq!(out.rgb.len(), coloured.rgb.len());
    assert!(out.rgb.iter().all(|&c| c == 0));
}

/// Frames rendered in parallel rayon tasks by two callers at once (two tests exporting
/// frames): a pool thread waiting in one frame's parallel loop runs another frame's
/// render, so the per-thread depth scratch buffer must not stay borrowed across those
/// loops ("RefCell already borrowed" panicked, now and then, in `committed_models`).
#[test]
fn frames_rendered_in_parallel_tasks_match_their_sequential_renders() {
    use rayon::prelude::*;
    let w = furnished_room();
    let scene = RayScene::new(&w);
    let s = RenderSettings::default();
    let k = CameraIntrinsics::zed2_like(160, 240);
    let pans: Vec<f32> = (0..24).map(|i| -2.3 + 0.2 * i as f32).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let render_all = || -> Vec<RenderedFrame> {
        pool.install(|| {
            pans.par_iter()
                .map(|&pan| {
                    let f = CameraFrames::new(w.start, &CameraMount::default(), pan, -0.2);
                    scene.render(&f, &k, &s, 7)
                })
                .collect()
        })
    };
    // Two callers at once, as two tests exporting frames at the same time.
    let (parallel, again) = std::thread::scope(|t| {
        let a = t.spawn(render_all);
        let b = t.spawn(render_all);
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(parallel.iter().zip(&again).all(|(a, b)| a.rgb == b.rgb));
    for (pan, frame) in pans.iter().zip(&parallel) {
        let f = CameraFrames::new(w.start, &CameraMount::default(), *pan, -0.2);
        let alone = scene.render(&f, &k, &s, 7);
        assert_eq!(frame.rgb, alone.rgb, "pan {pan}");
        assert_eq!(frame.instance, alone.instance, "pan {pan}");
    }
}
