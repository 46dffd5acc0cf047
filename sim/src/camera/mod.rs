//! The simulated RGB-D camera: a ray caster over every part, wall, the floor and the
//! ceiling of a [`SimWorld`], producing RGB, depth, instance and class images.
//!
//! - [`RayScene`] holds a BVH over cuboids and cylinders (walls and furniture parts) plus
//!   the floor (z = 0) and the ceiling as analytic planes. Rows of a frame are cast in
//!   parallel with rayon.
//! - Depth is the distance along the optical axis (pinhole z), with stereo-like noise that
//!   grows with the square of the distance, and NaN where invalid: beyond `max_range_m` or
//!   nearer than `min_range_m`, at random, and often at depth discontinuities (where stereo
//!   matching fails on real sensors).
//! - RGB is the material's albedo times its procedural texture (evaluated in the part's own
//!   coordinates, offset per object so two chairs do not share a grain), Lambertian shading
//!   under a directional light plus ambient and a weak headlight, a per-frame exposure
//!   jitter and per-pixel image noise.
//! - Instance ids are `SimObjectId.0 + 1` (0 = wall, floor, ceiling or nothing); class ids
//!   are `ObjectClassId.0 + 1` (0 = none).
//!
//! Every random number is a hash of (seed, pixel, draw), so a frame is identical for a
//! seed whatever the number of threads.

mod bvh;
mod preview;
pub(crate) mod primitive;
mod shading;

pub use preview::{PreviewError, preview_rgb, save_preview};

use crate::world::{Material, SimWorld, Texture};
use bvh::{Bvh, Candidates, OriginBvh, RayCone};
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::CameraFrames;
use glam::{Mat3A, Vec3, Vec3A};
use primitive::Primitive;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use shading::{PixelRng, SrgbTable, mix64, normal3, pixel_bits, round_bytes, surface_colour};

/// Noise, dropout and lighting of the simulated sensor. The defaults are a ZED2-like
/// stereo camera indoors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Depth beyond this is invalid (NaN), metres.
    pub max_range_m: f32,
    /// Depth nearer than this is invalid (NaN), metres (stereo cannot match that close).
    pub min_range_m: f32,
    /// Depth noise standard deviation per squared metre: sigma = this * z², as for stereo
    /// (disparity error over focal length times baseline). 0.003 gives 3 mm at 1 m, 5 cm at 4 m.
    pub depth_noise_m_per_m2: f32,
    /// Probability that a pixel at a depth discontinuity is invalid.
    pub edge_dropout: f32,
    /// A relative jump to a 4-neighbour larger than this marks a discontinuity.
    pub edge_jump: f32,
    /// Probability that any pixel is invalid.
    pub random_dropout: f32,
    /// Standard deviation of the per-pixel, per-channel image noise, in 8-bit levels.
    pub image_noise_std: f32,
    /// Per-frame exposure gain varies uniformly within ±this fraction.
    pub exposure_jitter: f32,
    /// Direction towards the light in the map frame (normalised on use).
    pub light_dir: [f32; 3],
    /// Ambient light, 0..1.
    pub ambient: f32,
    /// Strength of the directional light, 0..1.
    pub diffuse: f32,
    /// Strength of a light at the camera (separates faces that the main light treats alike).
    pub headlight: f32,
    /// Shade the colour image. `false` renders depth and the masks only and leaves the
    /// image black: for runs where nothing reads colour (oracle perception, no
    /// recording), where shading is four fifths of a frame's cost. Depth, masks and
    /// their noise are the same either way.
    pub colour: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            max_range_m: 10.0,
            min_range_m: 0.3,
            depth_noise_m_per_m2: 0.003,
            edge_dropout: 0.5,
            edge_jump: 0.05,
            random_dropout: 0.003,
            image_noise_std: 3.0,
            exposure_jitter: 0.08,
            light_dir: [0.35, 0.55, 1.0],
            ambient: 0.35,
            diffuse: 0.5,
            headlight: 0.2,
            colour: true,
        }
    }
}

impl RenderSettings {
    /// No noise and no dropout except the range limits: for tests and label-only uses.
    pub fn noiseless() -> Self {
        Self {
            depth_noise_m_per_m2: 0.0,
            edge_dropout: 0.0,
            random_dropout: 0.0,
            image_noise_std: 0.0,
            exposure_jitter: 0.0,
            ..Self::default()
        }
    }
}

/// One rendered RGB-D frame with its masks; all images row-major, `width * height` pixels.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RenderedFrame {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// RGB8, `width * height * 3` bytes.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis, metres; NaN where invalid.
    pub depth_m: Vec<f32>,
    /// `SimObjectId.0 + 1` of the object seen at each pixel; 0 for walls, floor, ceiling, nothing.
    pub instance: Vec<u32>,
    /// `ObjectClassId.0 + 1` of the object seen at each pixel; 0 for none.
    pub class: Vec<u16>,
}

impl RenderedFrame {
    /// The RGB-D part as the `Sense` stage delivers it.
    pub fn to_rgbd(
        &self,
        stamp_s: f64,
        intrinsics: &CameraIntrinsics,
        frames: &CameraFrames,
    ) -> RgbdFrame {
        RgbdFrame {
            stamp_s,
            intrinsics: *intrinsics,
            frames: *frames,
            rgb: self.rgb.clone(),
            depth_m: self.depth_m.clone(),
        }
    }

    /// [`RenderedFrame::to_rgbd`] into the buffers of a frame that is no longer needed,
    /// such as the one it replaces: copying into pages already mapped is cheaper than
    /// faulting in fresh ones.
    pub fn to_rgbd_reusing(
        &self,
        stamp_s: f64,
        intrinsics: &CameraIntrinsics,
        frames: &CameraFrames,
        old: Option<RgbdFrame>,
    ) -> RgbdFrame {
        let (mut rgb, mut depth_m) = old.map(|f| (f.rgb, f.depth_m)).unwrap_or_default();
        rgb.clear();
        rgb.extend_from_slice(&self.rgb);
        depth_m.clear();
        depth_m.extend_from_slice(&self.depth_m);
        RgbdFrame {
            stamp_s,
            intrinsics: *intrinsics,
            frames: *frames,
            rgb,
            depth_m,
        }
    }
}

/// What a single ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter of the hit (`origin + t * dir`); metres when `dir` is a unit vector.
    pub t: f32,
    /// The hit point, map frame.
    pub point: Vec3,
    /// Surface normal, map frame, facing the ray's origin.
    pub normal: Vec3,
    /// `SimObjectId.0 + 1`, 0 for walls, floor and ceiling.
    pub instance: u32,
    /// `ObjectClassId.0 + 1`, 0 for none.
    pub class: u16,
}

/// Which surface a primitive belongs to.
#[derive(Debug, Clone, Copy)]
struct Surface {
    material: Material,
    instance: u32,
    class: u16,
    /// Added to local coordinates before texturing, different per object.
    texture_offset: Vec3A,
}

const FLOOR: u32 = u32::MAX - 1;
/// Side of the square pixel tiles that share one gathered candidate list.
const TILE: usize = 16;
const CEILING: u32 = u32::MAX - 2;

thread_local! {
    /// The noiseless depth a frame's sensor depth is made from, kept between frames
    /// rendered on the same thread (see [`RayScene::render_into`]).
    static CLEAN_DEPTH: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The acceleration structure of a world for ray casting. Build once per world; render
/// any number of frames from it (it is `Sync`).
pub struct RayScene {
    bvh: Bvh,
    /// Surfaces in BVH leaf order.
    surfaces: Vec<Surface>,
    ceiling_m: f32,
    /// Floor appearance (map coordinates are its texture coordinates).
    pub floor: Material,
    /// Ceiling appearance.
    pub ceiling: Material,
    srgb: SrgbTable,
}

impl RayScene {
    /// Builds the BVH over every object part and wall of `world`, plus floor and ceiling.
    pub fn new(world: &SimWorld) -> Self {
        let mut prims = Vec::new();
        let mut surfaces = Vec::new();
        for wall in &world.walls {
            let b = wall.as_box();
            prims.push(Primitive::new(
                &garvey_core::frames::RigidTransform::from_yaw_translation(b.yaw, b.center),
                b.half_extents,
                false,
            ));
            surfaces.push(Surface {
                material: wall.material,
                instance: 0,
                class: 0,
                texture_offset: Vec3A::ZERO,
            });
        }
        for o in &world.objects {
            let h = mix64(o.id.0 as u64 ^ world.seed.rotate_left(17));
            let texture_offset = Vec3A::new(
                (h & 0xFFFF) as f32 / 6553.6,
                ((h >> 16) & 0xFFFF) as f32 / 6553.6,
                ((h >> 32) & 0xFFFF) as f32 / 6553.6,
            );
            for part in &o.parts {
                prims.push(Primitive::from_part(part));
                surfaces.push(Surface {
                    material: part.material,
                    instance: o.id.0 + 1,
                    class: o.class.0 + 1,
                    texture_offset,
                });
            }
        }
        let bvh = Bvh::build(&prims);
        let surfaces = bvh.original.iter().map(|&i| surfaces[i as usize]).collect();
        Self {
            bvh,
            surfaces,
            ceiling_m: world.ceiling_m,
            floor: Material {
                albedo: [0.42, 0.36, 0.30],
                texture: Texture::Stripes {
                    period_m: 0.18,
                    contrast: 0.18,
                },
            },
            ceiling: Material {
                albedo: [0.88, 0.88, 0.86],
                texture: Texture::Plain,
            },
            srgb: SrgbTable::new(),
        }
    }

    /// Number of primitives in the BVH (walls and object parts; floor and ceiling excluded).
    pub fn primitive_count(&self) -> usize {
        self.bvh.prims.len()
    }

    /// The nearest hit: (t, surface id).
    #[inline]
    fn trace(&self, o: Vec3A, d: Vec3A, t_max: f32) -> Option<(f32, u32)> {
        let (t_max, best) = self.planes(o, d, t_max);
        self.bvh.cast(o, d, t_max).or(best)
    }

    /// Casts every pixel of the `rows` image rows from `v0` (`w` wide), tile by tile, and
    /// calls `f(u, v, direction, hit)` for each. Each tile gathers the primitives its
    /// cone of rays can meet once, so a ray tests a short sorted list instead of walking
    /// the hierarchy (most of a frame's cost before).
    fn for_each_hit(
        &self,
        view: &OriginBvh,
        rays: &RayGrid,
        w: usize,
        v0: usize,
        rows: usize,
        mut f: impl FnMut(usize, usize, Vec3A, Option<(f32, u32)>),
    ) {
        let mut candidates = Candidates::default();
        for u0 in (0..w).step_by(TILE) {
            let u1 = (u0 + TILE).min(w);
            let v1 = v0 + rows;
            // Pixel edges, half a pixel outside the outer rays' centres.
            let (ul, ur) = (u0 as f32 - 0.5, u1 as f32 - 0.5);
            let (vt, vb) = (v0 as f32 - 0.5, v1 as f32 - 0.5);
            let cone = RayCone::new([
                rays.dir_at(ul, vt),
                rays.dir_at(ur, vt),
                rays.dir_at(ur, vb),
                rays.dir_at(ul, vb),
            ]);
            view.gather(&cone, &mut candidates);
            for v in v0..v1 {
                for u in u0..u1 {
                    let d = rays.dir(u, v);
                    let (t_max, plane) = self.planes(rays.origin, d, f32::INFINITY);
                    f(u, v, d, view.cast_among(&candidates, d, t_max).or(plane));
                }
            }
        }
    }

    /// The floor or ceiling hit, which bounds the search before the BVH is walked.
    #[inline(always)]
    fn planes(&self, o: Vec3A, d: Vec3A, t_max: f32) -> (f32, Option<(f32, u32)>) {
        let mut best = None;
        let mut t_max = t_max;
        // The floor and ceiling planes bound the search before the BVH is walked.
        if d.z < 0.0 && o.z > 0.0 {
            let t = -o.z / d.z;
            if t < t_max {
                t_max = t;
                best = Some((t, FLOOR));
            }
        } else if d.z > 0.0 && o.z < self.ceiling_m {
            let t = (self.ceiling_m - o.z) / d.z;
            if t < t_max {
                t_max = t;
                best = Some((t, CEILING));
            }
        }
        (t_max, best)
    }

    /// Point, facing normal, linear colour and ids of a hit.
    #[inline]
    fn surface_at(
        &self,
        o: Vec3A,
        d: Vec3A,
        t: f32,
        surface: u32,
    ) -> (Vec3A, Vec3A, Vec3A, u32, u16) {
        let p = o + d * t;
        let (normal, colour, instance, class) = match surface {
            FLOOR => (Vec3A::Z, surface_colour(&self.floor, p), 0, 0),
            CEILING => (-Vec3A::Z, surface_colour(&self.ceiling, p), 0, 0),
            i => {
                let s = &self.surfaces[i as usize];
                let (local, n) = self.bvh.prims[i as usize].local_point_and_normal(p);
                (
                    n,
                    surface_colour(&s.material, local + s.texture_offset),
                    s.instance,
                    s.class,
                )
            }
        };
        let normal = if normal.dot(d) > 0.0 { -normal } else { normal };
        (p, normal, colour, instance, class)
    }

    /// Instance and class ids of a surface index (0, 0 for floor and ceiling), as
    /// [`Self::surface_at`] gives them, without the shading.
    #[inline]
    fn ids_of(&self, surface: u32) -> (u32, u16) {
        match surface {
            FLOOR | CEILING => (0, 0),
            i => {
                let s = &self.surfaces[i as usize];
                (s.instance, s.class)
            }
        }
    }

    /// Casts one ray from `origin` along `dir` (any length) up to `max_t`.
    pub fn cast(&self, origin: Vec3, dir: Vec3, max_t: f32) -> Option<RayHit> {
        let (o, d) = (Vec3A::from(origin), Vec3A::from(dir));
        let (t, s) = self.trace(o, d, max_t)?;
        let (p, n, _, instance, class) = self.surface_at(o, d, t, s);
        Some(RayHit {
            t,
            point: p.into(),
            normal: n.into(),
            instance,
            class,
        })
    }

    /// Renders a full RGB-D frame with masks; deterministic for `seed`.
    pub fn render(
        &self,
        frames: &CameraFrames,
        intrinsics: &CameraIntrinsics,
        settings: &RenderSettings,
        seed: u64,
    ) -> RenderedFrame {
        let mut out = RenderedFrame::default();
        self.render_into(frames, intrinsics, settings, seed, &mut out);
        out
    }

    /// [`RayScene::render`] into `out`'s buffers, resized as needed: the same pixels. A
    /// simulator renders frame after frame into one `RenderedFrame`, because fresh
    /// buffers (5 MB at 640x480) are fresh pages, and faulting them in cost about a
    /// fifth of a frame here.
    pub fn render_into(
        &self,
        frames: &CameraFrames,
        intrinsics: &CameraIntrinsics,
        settings: &RenderSettings,
        seed: u64,
        out: &mut RenderedFrame,
    ) {
        let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
        let n = w * h;
        out.width = w as u32;
        out.height = h as u32;
        // Every pixel is written below; resizing only fills when the frame grows.
        out.rgb.resize(n * 3, 0);
        out.depth_m.resize(n, f32::NAN);
        out.instance.resize(n, 0);
        out.class.resize(n, 0);
        let rays = RayGrid::new(frames, intrinsics);
        let light = Vec3A::from_array(settings.light_dir).normalize_or(Vec3A::Z);
        let frame_rng = PixelRng::new(seed, u64::MAX);
        let gain = 1.0 + settings.exposure_jitter * (2.0 * frame_rng.uniform(0) - 1.0);
        let noise = settings.image_noise_std;
        let view = self.bvh.seen_from(rays.origin);
        let band = TILE * w;
        // Taken out, not borrowed: while it waits in the parallel loops below, this
        // thread may run other rayon jobs, among them another frame's render (two
        // callers rendering in parallel); a borrow held across them panicked.
        let mut scratch = CLEAN_DEPTH.take();
        {
            scratch.resize(n, f32::NAN);
            let clean = &mut scratch[..n];
            out.rgb
                .par_chunks_mut(band * 3)
                .zip(clean.par_chunks_mut(band))
                .zip(out.instance.par_chunks_mut(band))
                .zip(out.class.par_chunks_mut(band))
                .enumerate()
                .for_each(|(b, (((rgb_band, depth_band), inst_band), class_band))| {
                    let rows = depth_band.len() / w;
                    self.for_each_hit(&view, &rays, w, b * TILE, rows, |u, v, d, hit| {
                        let i = (v - b * TILE) * w + u;
                        let Some((t, s)) = hit else {
                            depth_band[i] = f32::NAN;
                            inst_band[i] = 0;
                            class_band[i] = 0;
                            rgb_band[i * 3..i * 3 + 3].fill(0);
                            return;
                        };
                        depth_band[i] = t;
                        if !settings.colour {
                            let (inst, cls) = self.ids_of(s);
                            inst_band[i] = inst;
                            class_band[i] = cls;
                            rgb_band[i * 3..i * 3 + 3].fill(0);
                            return;
                        }
                        let (_, normal, colour, inst, cls) = self.surface_at(rays.origin, d, t, s);
                        inst_band[i] = inst;
                        class_band[i] = cls;
                        let view = d.normalize();
                        let shade = settings.ambient
                            + settings.diffuse * normal.dot(light).max(0.0)
                            + settings.headlight * (-normal.dot(view)).max(0.0);
                        let lin = colour * (shade * gain);
                        let normals = if noise > 0.0 {
                            normal3(pixel_bits(seed, (v * w + u) as u64))
                        } else {
                            [0.0; 3]
                        };
                        let noisy = self.srgb.encode3(lin) + noise * Vec3A::from_array(normals);
                        // Round half up; `f32::round` is a libm call on the x86-64 baseline.
                        rgb_band[i * 3..i * 3 + 3].copy_from_slice(&round_bytes(
                            noisy.clamp(Vec3A::ZERO, Vec3A::splat(255.0)),
                        ));
                    });
                });
            let clean = &*clean;
            out.depth_m
                .par_chunks_mut(w)
                .enumerate()
                .for_each(|(v, row)| sensor_depth_row(clean, w, h, v, settings, seed, row));
        }
        CLEAN_DEPTH.set(scratch);
    }

    /// Only the instance mask (`SimObjectId.0 + 1`, 0 = none): no shading, no noise.
    pub fn instance_mask(&self, frames: &CameraFrames, intrinsics: &CameraIntrinsics) -> Vec<u32> {
        let w = intrinsics.width as usize;
        let mut mask = vec![0u32; w * intrinsics.height as usize];
        let rays = RayGrid::new(frames, intrinsics);
        let view = self.bvh.seen_from(rays.origin);
        mask.par_chunks_mut(TILE * w)
            .enumerate()
            .for_each(|(b, band)| {
                let rows = band.len() / w;
                self.for_each_hit(&view, &rays, w, b * TILE, rows, |u, v, _, hit| {
                    if let Some((_, s)) = hit
                        && s < CEILING
                    {
                        band[(v - b * TILE) * w + u] = self.surfaces[s as usize].instance;
                    }
                });
            });
        mask
    }
}

/// The rays of a pinhole camera: direction for pixel (u, v) has optical z = 1, so the ray
/// parameter of a hit is its depth.
pub(crate) struct RayGrid {
    /// Camera centre, map frame.
    pub origin: Vec3A,
    map_from_optical: Mat3A,
    fx_inv: f32,
    fy_inv: f32,
    cx: f32,
    cy: f32,
}

impl RayGrid {
    /// The rays of `intrinsics` at `frames`.
    pub fn new(frames: &CameraFrames, intrinsics: &CameraIntrinsics) -> Self {
        let t = frames.map_from_optical();
        Self {
            origin: t.translation.into(),
            map_from_optical: Mat3A::from_quat(t.rotation),
            fx_inv: 1.0 / intrinsics.fx,
            fy_inv: 1.0 / intrinsics.fy,
            cx: intrinsics.cx,
            cy: intrinsics.cy,
        }
    }

    /// Map-frame direction through the image point (u, v) in pixel coordinates.
    #[inline(always)]
    pub fn dir_at(&self, u: f32, v: f32) -> Vec3A {
        self.map_from_optical
            * Vec3A::new(
                (u - self.cx) * self.fx_inv,
                (v - self.cy) * self.fy_inv,
                1.0,
            )
    }

    /// Map-frame direction through pixel centre (u, v).
    #[inline(always)]
    pub fn dir(&self, u: usize, v: usize) -> Vec3A {
        self.dir_at(u as f32, v as f32)
    }
}

/// The sensor's readings of image row `v` from the clean depth image, into `out`.
///
/// Row slices and `|` instead of `||`: the per-pixel version, with its bounds checks and
/// early returns, was a fifth of a frame.
fn sensor_depth_row(
    clean: &[f32],
    w: usize,
    h: usize,
    v: usize,
    s: &RenderSettings,
    seed: u64,
    out: &mut [f32],
) {
    let row = &clean[v * w..(v + 1) * w];
    // A missing neighbour is the pixel itself, which never makes a jump.
    let up = if v > 0 {
        &clean[(v - 1) * w..v * w]
    } else {
        row
    };
    let down = if v + 1 < h {
        &clean[(v + 1) * w..(v + 2) * w]
    } else {
        row
    };
    let (up, down, out) = (&up[..w], &down[..w], &mut out[..w]);
    for u in 0..w {
        let z = row[u];
        // One draw per pixel: 24 bits decide dropout, 16 the edge dropout, 21 the noise.
        let r = pixel_bits(seed ^ 0xDE97_0000, (v * w + u) as u64);
        let uniform24 = (r >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
        let uniform16 = ((r >> 24) & 0xFFFF) as f32 * (1.0 / 65536.0);
        // A NaN neighbour (nothing seen) counts as a jump.
        let limit = s.edge_jump * z;
        let jump = |zn: f32| {
            let step = (zn - z).abs();
            step.is_nan() | (step > limit)
        };
        let edge = jump(row[u.saturating_sub(1)])
            | jump(row[(u + 1).min(w - 1)])
            | jump(up[u])
            | jump(down[u]);
        let valid = (z >= s.min_range_m) & (z <= s.max_range_m);
        let dropped = (uniform24 < s.random_dropout) | (edge & (uniform16 < s.edge_dropout));
        let noisy = (z + s.depth_noise_m_per_m2 * z * z * normal3(r)[0]).max(s.min_range_m);
        out[u] = if valid & !dropped { noisy } else { f32::NAN };
    }
}

#[cfg(test)]
mod tests;
