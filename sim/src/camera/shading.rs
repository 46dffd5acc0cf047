//! Surface appearance: procedural textures evaluated in a part's own coordinates,
//! Lambertian shading, the linear-to-sRGB conversion, and the counter-based random
//! numbers that make noise deterministic per (seed, pixel) whatever the thread split.

use crate::world::{Material, Texture};
use glam::Vec3A;

/// SplitMix64: a fast, well-mixed hash of one 64-bit counter.
#[inline(always)]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 64 random bits for pixel `index` of the frame of `seed`: one mix, since this runs twice
/// per pixel (image noise, depth noise) and a chained second mix showed in frame times.
#[inline(always)]
pub(crate) fn pixel_bits(seed: u64, index: u64) -> u64 {
    mix64(seed.wrapping_mul(0xA076_1D64_78BD_642F) ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// The random stream of one pixel: `draw(k)` is the k-th 64-bit number of that pixel.
#[derive(Clone, Copy)]
pub(crate) struct PixelRng(u64);

impl PixelRng {
    /// The stream of pixel `index` in the frame of `seed`.
    #[inline(always)]
    pub fn new(seed: u64, index: u64) -> Self {
        Self(pixel_bits(seed, index))
    }

    /// The k-th 64-bit number of the stream.
    #[inline(always)]
    pub fn draw(&self, k: u64) -> u64 {
        mix64(self.0.wrapping_add(k.wrapping_mul(0x9E37_79B9_7F4A_7C15)))
    }

    /// Uniform in [0, 1).
    #[inline(always)]
    pub fn uniform(&self, k: u64) -> f32 {
        (self.draw(k) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

/// Three approximately standard normal numbers from one 64-bit draw: each the Irwin–Hall
/// sum of three 7-bit uniforms, scaled to unit variance (bounded at ±3 sigma). One draw
/// instead of three is what makes per-channel image noise cheap.
#[inline(always)]
pub(crate) fn normal3(r: u64) -> [f32; 3] {
    let one = |r: u64| {
        let s = (r & 0x7F) + ((r >> 7) & 0x7F) + ((r >> 14) & 0x7F);
        // Mean 3 * 127 / 2, variance 3 * (128² - 1) / 12.
        (s as f32 - 190.5) * (1.0 / 63.996_09)
    };
    [one(r), one(r >> 21), one(r >> 42)]
}

/// Value-noise lattice values in [0, 1), a 16 x 16 x 16 tile (16 KB, so it stays in L1):
/// a table read per lattice corner instead of a hash was a third of the shading cost.
/// The tile repeats every 16 noise cells; the two octaves of `Texture::Noise` (2.7 apart
/// and offset) never line their repeats up, so no pattern shows.
const LATTICE_SIDE: usize = 16;
static LATTICE: [f32; LATTICE_SIDE * LATTICE_SIDE * LATTICE_SIDE] = lattice_table();

const fn lattice_table() -> [f32; LATTICE_SIDE * LATTICE_SIDE * LATTICE_SIDE] {
    let mut t = [0.0f32; LATTICE_SIDE * LATTICE_SIDE * LATTICE_SIDE];
    let mut i = 0;
    while i < t.len() {
        let mut h = (i as u32).wrapping_mul(0x8DA6_B343) ^ 0xCB1A_B31F;
        h ^= h >> 15;
        h = h.wrapping_mul(0x2C1B_3C6D);
        h ^= h >> 12;
        h = h.wrapping_mul(0x297A_2D39);
        h ^= h >> 15;
        t[i] = (h >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
        i += 1;
    }
    t
}

/// `floor(x)` as an integer without a libm call (the x86-64 baseline has no SSE4.1
/// rounding instruction, so `f32::floor` is a function call per component).
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from((i as f32) > x)
}

/// `floor` of each component of `p`, as integers and as floats. One SSE2 conversion for
/// all three lanes: the saturating `as i32` per component was a tenth of the shading.
/// Components beyond ±2³¹ give garbage lattice cells, which only texture looks at.
#[inline(always)]
fn floor3(p: Vec3A) -> ([i32; 3], Vec3A) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            __m128, __m128i, _mm_add_epi32, _mm_castps_si128, _mm_cmpgt_ps, _mm_cvtepi32_ps,
            _mm_cvttps_epi32,
        };
        let v: __m128 = p.into();
        // SAFETY: SSE2 is part of the x86-64 baseline, so these intrinsics are available;
        // __m128i and [i32; 4] have the same size and every bit pattern is valid.
        unsafe {
            let t = _mm_cvttps_epi32(v);
            // Truncation rounds negative non-integers up: subtract one there (mask = -1).
            let fl = _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), v)));
            let lanes = std::mem::transmute::<__m128i, [i32; 4]>(fl);
            (
                [lanes[0], lanes[1], lanes[2]],
                Vec3A::from(_mm_cvtepi32_ps(fl)),
            )
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let i = [floor_i32(p.x), floor_i32(p.y), floor_i32(p.z)];
        (i, Vec3A::new(i[0] as f32, i[1] as f32, i[2] as f32))
    }
}

/// Trilinear value noise with smoothstep weights, in [0, 1).
#[inline]
pub(crate) fn value_noise(p: Vec3A) -> f32 {
    const M: i32 = LATTICE_SIDE as i32 - 1;
    let ([x, y, z], cell) = floor3(p);
    let t = p - cell;
    let w = t * t * (Vec3A::splat(3.0) - 2.0 * t);
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    // Row offsets of the two lattice planes on each axis (wrapping in the tile).
    let (x0, x1) = ((x & M) as usize, ((x + 1) & M) as usize);
    let (y0, y1) = (((y & M) as usize) << 4, (((y + 1) & M) as usize) << 4);
    let (z0, z1) = (((z & M) as usize) << 8, (((z + 1) & M) as usize) << 8);
    let c = |x: usize, y: usize, z: usize| LATTICE[x | y | z];
    let x00 = lerp(c(x0, y0, z0), c(x1, y0, z0), w.x);
    let x10 = lerp(c(x0, y1, z0), c(x1, y1, z0), w.x);
    let x01 = lerp(c(x0, y0, z1), c(x1, y0, z1), w.x);
    let x11 = lerp(c(x0, y1, z1), c(x1, y1, z1), w.x);
    lerp(lerp(x00, x10, w.y), lerp(x01, x11, w.y), w.z)
}

/// `sin(2 pi x)` to about 0.001: a parabola refined once (`f32::sin` is a libm call per
/// pixel, and wood grain does not need more).
#[inline(always)]
pub(crate) fn sin_turns(x: f32) -> f32 {
    // t in [-1, 1): sin(2 pi x) = -sin(pi t) with t = 2 frac(x) - 1.
    let f = x - floor_i32(x) as f32;
    let t = 2.0 * f - 1.0;
    let y = 4.0 * t * (1.0 - t.abs());
    -(0.225 * (y * y.abs() - y) + y)
}

/// Below this noise contrast the fine octave (at most 0.35 x contrast of brightness: 2%
/// on walls) is left out.
const SUBTLE_CONTRAST: f32 = 0.1;

/// The brightness factor of a texture at a point in the part's own frame (about 1).
pub(crate) fn texture_factor(texture: &Texture, p: Vec3A) -> f32 {
    match *texture {
        Texture::Plain => 1.0,
        Texture::Stripes { period_m, contrast } => {
            // Wood-like: bands across x, bent a little by noise so they are not ruler lines.
            let period = period_m.max(1e-3);
            let bend = value_noise(p * (2.0 / period)) * 0.6;
            1.0 + 0.5 * contrast * sin_turns(p.x / period + bend)
        }
        Texture::Checker { cell_m, contrast } => {
            let ([x, y, z], _) = floor3(p / cell_m.max(1e-3));
            let parity = (x + y + z) & 1;
            1.0 + 0.5 * contrast * if parity == 0 { 1.0 } else { -1.0 }
        }
        Texture::Noise { scale_m, contrast } => {
            let q = p / scale_m.max(1e-3);
            // Two octaves: blotches plus finer grain. Subtle textures (walls, most of a
            // frame, are at 0.06) take the grain's mean instead: half the shading cost.
            let grain = if contrast >= SUBTLE_CONTRAST {
                value_noise(q * 2.7 + Vec3A::splat(17.0))
            } else {
                0.5
            };
            let n = 0.65 * value_noise(q) + 0.35 * grain;
            1.0 + contrast * (n - 0.5) * 2.0
        }
    }
}

/// Linear albedo times texture at a local point, per channel.
#[inline]
pub(crate) fn surface_colour(material: &Material, local: Vec3A) -> Vec3A {
    Vec3A::from_array(material.albedo) * texture_factor(&material.texture, local)
}

/// Linear [0, 1] to 8-bit sRGB through a table (a powf per channel is too slow per pixel).
pub(crate) struct SrgbTable([u8; 4096]);

impl SrgbTable {
    /// The table.
    pub fn new() -> Self {
        let mut t = [0u8; 4096];
        for (i, v) in t.iter_mut().enumerate() {
            let l = i as f32 / 4095.0;
            let s = if l <= 0.003_130_8 {
                12.92 * l
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            };
            *v = (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
        }
        Self(t)
    }

    /// The sRGB bytes of a linear colour (clamped to [0, 1]), as floats.
    #[inline(always)]
    pub fn encode3(&self, linear: Vec3A) -> Vec3A {
        let ([r, g, b], _) = floor3(linear.clamp(Vec3A::ZERO, Vec3A::ONE) * 4095.0);
        // The clamp keeps every index in 0..=4095; `& 4095` lets the bounds checks go.
        let at = |i: i32| self.0[i as usize & 4095] as f32;
        Vec3A::new(at(r), at(g), at(b))
    }
}

/// Rounds each component of `v` (already within [0, 255]) half up to a byte.
#[inline(always)]
pub(crate) fn round_bytes(v: Vec3A) -> [u8; 3] {
    let ([r, g, b], _) = floor3(v + 0.5);
    [r as u8, g as u8, b as u8]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_normals_per_draw_have_unit_variance_and_are_independent() {
        let n = 30_000;
        let mut sum = [0.0f64; 3];
        let mut sq = [0.0f64; 3];
        let mut cross = 0.0f64;
        for i in 0..n {
            let v = normal3(pixel_bits(5, i));
            for c in 0..3 {
                sum[c] += v[c] as f64;
                sq[c] += (v[c] * v[c]) as f64;
            }
            cross += (v[0] * v[2]) as f64;
        }
        for c in 0..3 {
            let mean = sum[c] / n as f64;
            let var = sq[c] / n as f64 - mean * mean;
            assert!(
                mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
                "{c}: {mean} {var}"
            );
        }
        assert!((cross / n as f64).abs() < 0.03, "{cross}");
    }

    #[test]
    fn fast_sine_matches_libm() {
        for i in -2000..2000 {
            let x = i as f32 * 0.00137;
            let want = (x * std::f32::consts::TAU).sin();
            assert!(
                (sin_turns(x) - want).abs() < 2e-3,
                "{x}: {} vs {want}",
                sin_turns(x)
            );
        }
    }

    #[test]
    fn value_noise_is_continuous_across_the_tile() {
        // Across a lattice plane and across the tile's wrap the noise moves smoothly.
        for k in [0.999f32, 15.999, 16.0, 31.999] {
            let a = value_noise(Vec3A::new(k, 3.3, 7.1));
            let b = value_noise(Vec3A::new(k + 0.002, 3.3, 7.1));
            assert!((a - b).abs() < 0.01, "{k}: {a} {b}");
        }
        let v: Vec<f32> = (0..4000)
            .map(|i| value_noise(Vec3A::new(i as f32 * 0.37, i as f32 * 0.11, 0.5)))
            .collect();
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        assert!((0.4..0.6).contains(&mean) && v.iter().all(|x| (0.0..1.0).contains(x)));
    }

    #[test]
    fn textures_vary_around_one() {
        let t = Texture::Noise {
            scale_m: 0.1,
            contrast: 0.3,
        };
        let v: Vec<f32> = (0..200)
            .map(|i| texture_factor(&t, Vec3A::new(i as f32 * 0.013, 0.2, 0.1)))
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(lo >= 0.7 && hi <= 1.3 && hi - lo > 0.1, "{lo} {hi}");
        let srgb = SrgbTable::new();
        assert_eq!(
            srgb.encode3(Vec3A::new(1.0, -1.0, 2.0)),
            Vec3A::new(255.0, 0.0, 255.0)
        );
        assert_eq!(round_bytes(Vec3A::new(0.49, 0.5, 254.6)), [0, 1, 255]);
    }
}
