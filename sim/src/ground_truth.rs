//! Ground truth for one rendered frame: which objects are visible, how much of each, their
//! 2D boxes from the instance mask, their amodal 3D boxes in the map, upright-depth and
//! camera frames, and the room the camera is in. This is what SUN RGB-D export writes and
//! what the oracle detector reads.
//!
//! Visibility is measured, not guessed: for each object seen in the instance mask, the
//! object's own parts are ray cast alone over the image rectangle its amodal box projects
//! to, which counts the pixels it would cover if nothing occluded it (self-occlusion
//! included, the image border excluded). `visibility = visible pixels / unoccluded pixels`.

use crate::camera::RayGrid;
use crate::camera::RenderedFrame;
use crate::camera::primitive::Primitive;
use crate::world::SimWorld;
use garvey_core::ecs::CameraIntrinsics;
use garvey_core::frames::{CameraFrames, RigidTransform};
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What counts as visible.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TruthSettings {
    /// Objects with fewer visible pixels than this are left out.
    pub min_pixels: u32,
}

impl Default for TruthSettings {
    fn default() -> Self {
        Self { min_pixels: 10 }
    }
}

/// The per-frame truth types are core's, so the oracle detector and reports read them
/// without the simulator.
pub use garvey_core::ecs::{FrameTruth, VisibleObject};

/// Truth for `frame`, rendered from `world` at `frames` with `intrinsics`, with the
/// default [`TruthSettings`].
pub fn frame_truth(
    world: &SimWorld,
    frame: &RenderedFrame,
    frames: &CameraFrames,
    intrinsics: &CameraIntrinsics,
) -> FrameTruth {
    frame_truth_with(world, frame, frames, intrinsics, &TruthSettings::default())
}

/// Per-object statistics of an instance mask.
#[derive(Debug, Clone, Copy)]
struct MaskStats {
    pixels: u32,
    min: (u32, u32),
    max: (u32, u32),
}

/// [`frame_truth`] with explicit settings.
pub fn frame_truth_with(
    world: &SimWorld,
    frame: &RenderedFrame,
    frames: &CameraFrames,
    intrinsics: &CameraIntrinsics,
    settings: &TruthSettings,
) -> FrameTruth {
    let w = frame.width;
    let mut stats: Vec<Option<MaskStats>> = vec![None; world.objects.len() + 1];
    for (i, &inst) in frame.instance.iter().enumerate() {
        if inst == 0 || inst as usize > world.objects.len() {
            continue;
        }
        let (u, v) = (i as u32 % w, i as u32 / w);
        let s = stats[inst as usize].get_or_insert(MaskStats {
            pixels: 0,
            min: (u, v),
            max: (u, v),
        });
        s.pixels += 1;
        s.min = (s.min.0.min(u), s.min.1.min(v));
        s.max = (s.max.0.max(u), s.max.1.max(v));
    }
    let optical_from_map = frames.map_from_optical().inverse();
    let upright_from_map = frames.map_from_upright_depth().inverse();
    let rays = RayGrid::new(frames, intrinsics);
    let seen: Vec<(usize, MaskStats)> = stats
        .iter()
        .enumerate()
        .filter_map(|(inst, s)| {
            s.filter(|s| s.pixels >= settings.min_pixels)
                .map(|s| (inst, s))
        })
        .collect();
    let objects = seen
        .par_iter()
        .map(|&(inst, s)| {
            let o = &world.objects[inst - 1];
            let corners_optical = o
                .bbox
                .corners()
                .map(|c| optical_from_map.transform_point(c));
            let mask = (&frame.instance[..], inst as u32);
            let unoccluded = unoccluded_pixels(
                o,
                &corners_optical,
                &optical_from_map,
                &rays,
                intrinsics,
                mask,
            );
            VisibleObject {
                id: o.id,
                class: o.class,
                pixels: s.pixels,
                visibility: (s.pixels as f32 / unoccluded.max(s.pixels) as f32).min(1.0),
                bbox_2d: [
                    s.min.0 as f32,
                    s.min.1 as f32,
                    s.max.0 as f32 + 1.0,
                    s.max.1 as f32 + 1.0,
                ],
                box_map: o.bbox,
                box_upright_depth: o.bbox.transformed(&upright_from_map),
                corners_optical,
            }
        })
        .collect();
    let camera = frames.map_from_camera_link.translation.truncate();
    FrameTruth {
        room: world.room_at(camera).map(|r| r.id),
        objects,
    }
}

/// Pixels object `o` covers when rendered alone. `(instance mask, o's id in it)`: a pixel
/// the frame shows `o` in is covered, with no ray to cast (most of a frame's truth cost
/// for objects in full view). Elsewhere a pixel's ray is cast only at the parts whose
/// bounds project onto it: under a table, at none of its legs.
fn unoccluded_pixels(
    o: &crate::world::SimObject,
    corners_optical: &[Vec3; 8],
    optical_from_map: &RigidTransform,
    rays: &RayGrid,
    k: &CameraIntrinsics,
    (mask, inst): (&[u32], u32),
) -> u32 {
    let parts: Vec<(Primitive, PixelRect)> = o
        .parts
        .iter()
        .map(|part| {
            let p = Primitive::from_part(part);
            let (lo, hi) = p.bounds();
            let corners = std::array::from_fn::<_, 8, _>(|i| {
                let pick = |bit: usize, a: f32, b: f32| if i & bit == 0 { a } else { b };
                optical_from_map.transform_point(Vec3::new(
                    pick(1, lo.x, hi.x),
                    pick(2, lo.y, hi.y),
                    pick(4, lo.z, hi.z),
                ))
            });
            (p, PixelRect::of(&corners, k))
        })
        .collect();
    let r = PixelRect::of(corners_optical, k);
    let mut count = 0;
    let w = k.width as usize;
    let mask = if mask.len() == w * k.height as usize {
        mask
    } else {
        &[]
    };
    for v in r.v0..=r.v1 {
        for u in r.u0..=r.u1 {
            if mask.get(v as usize * w + u as usize) == Some(&inst) {
                count += 1;
                continue;
            }
            let d = rays.dir(u as usize, v as usize);
            if parts.iter().any(|(p, pr)| {
                pr.contains(u, v) && p.intersect(rays.origin, d, f32::INFINITY).is_some()
            }) {
                count += 1;
            }
        }
    }
    count
}

/// The pixels, inclusive and within the image, that a convex shape with these corners
/// (optical frame) can cover: its projection's bounds and a pixel more; the whole image
/// when it reaches behind the camera (its projection is then unbounded).
#[derive(Debug, Clone, Copy)]
struct PixelRect {
    u0: i64,
    v0: i64,
    u1: i64,
    v1: i64,
}

impl PixelRect {
    fn of(corners_optical: &[Vec3; 8], k: &CameraIntrinsics) -> Self {
        let (mut u0, mut v0, mut u1, mut v1) =
            (0i64, 0i64, k.width as i64 - 1, k.height as i64 - 1);
        if corners_optical.iter().all(|c| c.z > 1e-3) {
            let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
            for c in corners_optical {
                let (x, y) = (k.fx * c.x / c.z + k.cx, k.fy * c.y / c.z + k.cy);
                lo = (lo.0.min(x), lo.1.min(y));
                hi = (hi.0.max(x), hi.1.max(y));
            }
            u0 = u0.max(lo.0.floor() as i64 - 1);
            v0 = v0.max(lo.1.floor() as i64 - 1);
            u1 = u1.min(hi.0.ceil() as i64 + 1);
            v1 = v1.min(hi.1.ceil() as i64 + 1);
        }
        Self { u0, v0, u1, v1 }
    }

    fn contains(&self, u: i64, v: i64) -> bool {
        (self.u0..=self.u1).contains(&u) && (self.v0..=self.v1).contains(&v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{RayScene, RenderSettings};
    use crate::testing::furnished_room;
    use garvey_core::ecs::RoomId;
    use garvey_core::frames::{CameraMount, Pose2};

    fn views() -> Vec<CameraFrames> {
        let m = CameraMount::default();
        vec![
            CameraFrames::new(Pose2::new(2.0, 3.2, 0.0), &m, 0.0, -0.2),
            CameraFrames::new(Pose2::new(2.0, 3.2, 0.0), &m, 1.2, -0.3),
            CameraFrames::new(Pose2::new(5.5, 2.0, 2.5), &m, -0.4, -0.4),
            CameraFrames::new(Pose2::new(1.5, 1.5, -0.6), &m, 0.0, 0.0),
        ]
    }

    /// The fixture room, 160x120 intrinsics, and each of [`views`] with its frame.
    fn rendered_views() -> (
        SimWorld,
        CameraIntrinsics,
        Vec<(CameraFrames, RenderedFrame)>,
    ) {
        let w = furnished_room();
        let scene = RayScene::new(&w);
        let k = CameraIntrinsics::zed2_like(160, 120);
        let frames = views()
            .into_iter()
            .map(|v| {
                let f = scene.render(&v, &k, &RenderSettings::default(), 3);
                (v, f)
            })
            .collect();
        (w, k, frames)
    }

    #[test]
    fn boxes_match_the_instance_masks() {
        let (w, k, rendered) = rendered_views();
        let mut checked = 0;
        for (frames, f) in rendered {
            let truth = frame_truth(&w, &f, &frames, &k);
            assert_eq!(truth.room, Some(RoomId(0)));
            for o in &truth.objects {
                let inst = o.id.0 + 1;
                let (mut n, mut lo, mut hi) = (0, (u32::MAX, u32::MAX), (0, 0));
                for (i, _) in f.instance.iter().enumerate().filter(|(_, m)| **m == inst) {
                    let (u, v) = (i as u32 % 160, i as u32 / 160);
                    n += 1;
                    lo = (lo.0.min(u), lo.1.min(v));
                    hi = (hi.0.max(u), hi.1.max(v));
                }
                assert_eq!(o.pixels, n);
                assert_eq!(
                    o.bbox_2d,
                    [
                        lo.0 as f32,
                        lo.1 as f32,
                        hi.0 as f32 + 1.0,
                        hi.1 as f32 + 1.0
                    ]
                );
                assert!(o.pixels >= 10);
                assert!(o.visibility > 0.0 && o.visibility <= 1.0, "{o:?}");
                assert_eq!(o.class, w.objects[o.id.0 as usize].class);
                checked += 1;
            }
            // Every object with at least 10 mask pixels is listed.
            let listed: Vec<u32> = truth.objects.iter().map(|o| o.id.0 + 1).collect();
            for inst in 1..=w.objects.len() as u32 {
                let n = f.instance.iter().filter(|&&m| m == inst).count();
                assert_eq!(n >= 10, listed.contains(&inst), "instance {inst}: {n} px");
            }
        }
        assert!(checked > 15, "{checked}");
    }

    /// The shortcuts (mask pixels, parts' own rectangles) count what casting every pixel
    /// at every part counts.
    #[test]
    fn visibility_is_that_of_casting_every_pixel_at_every_part() {
        let (w, k, rendered) = rendered_views();
        let mut checked = 0;
        for (frames, f) in rendered {
            let rays = RayGrid::new(&frames, &k);
            for o in &frame_truth(&w, &f, &frames, &k).objects {
                let obj = &w.objects[o.id.0 as usize];
                let prims: Vec<Primitive> = obj.parts.iter().map(Primitive::from_part).collect();
                let alone = (0..120)
                    .flat_map(|v| (0..160).map(move |u| (u, v)))
                    .filter(|&(u, v)| {
                        let d = rays.dir(u, v);
                        prims
                            .iter()
                            .any(|p| p.intersect(rays.origin, d, f32::INFINITY).is_some())
                    })
                    .count() as u32;
                let expected = (o.pixels as f32 / alone.max(o.pixels) as f32).min(1.0);
                assert_eq!(o.visibility, expected, "{:?}", o.id);
                checked += 1;
            }
        }
        assert!(checked > 10, "{checked}");
    }

    #[test]
    fn boxes_in_camera_frames_are_consistent() {
        let w = furnished_room();
        let scene = RayScene::new(&w);
        let k = CameraIntrinsics::zed2_like(160, 120);
        let frames = views()[2];
        let f = scene.render(&frames, &k, &RenderSettings::noiseless(), 0);
        let truth = frame_truth(&w, &f, &frames, &k);
        let up = frames.map_from_upright_depth();
        let opt = frames.map_from_optical();
        for o in &truth.objects {
            let back = o.box_upright_depth.transformed(&up);
            assert!(back.center.distance(o.box_map.center) < 1e-4);
            for (c_opt, c_map) in o.corners_optical.iter().zip(o.box_map.corners()) {
                assert!(opt.transform_point(*c_opt).distance(c_map) < 1e-4);
            }
            // The centre of the 2D box lies within the projection of the 3D box.
            let (mut lo, mut hi) = (f32::MAX, f32::MIN);
            if o.corners_optical.iter().all(|c| c.z > 0.1) {
                for c in &o.corners_optical {
                    let x = k.fx * c.x / c.z + k.cx;
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
                let cx = 0.5 * (o.bbox_2d[0] + o.bbox_2d[2]);
                assert!(cx >= lo - 1.0 && cx <= hi + 1.0, "{o:?}");
            }
        }
    }

    #[test]
    fn occluded_objects_have_low_visibility() {
        let w = furnished_room();
        let scene = RayScene::new(&w);
        let k = CameraIntrinsics::zed2_like(160, 120);
        // From the room's far side the chairs behind the dining table are partly hidden;
        // a free-standing plant in view is nearly whole.
        let frames = views()[0];
        let f = scene.render(&frames, &k, &RenderSettings::noiseless(), 0);
        let truth = frame_truth(&w, &f, &frames, &k);
        let min = truth
            .objects
            .iter()
            .map(|o| o.visibility)
            .fold(1.0f32, f32::min);
        let max = truth
            .objects
            .iter()
            .map(|o| o.visibility)
            .fold(0.0f32, f32::max);
        assert!(min < 0.7 && max > 0.9, "{min} {max}");
    }
}
