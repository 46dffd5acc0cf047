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

/// The random stream of one pixel: `draw(k)` is the k-th 64-bit number of that pixel.
#[derive(Clone, Copy)]
pub(crate) struct PixelRng(u64);

impl PixelRng {
    /// The stream of pixel `index` in the frame of `seed`.
    #[inline(always)]
    pub fn new(seed: u64, index: u64) -> Self {
        Self(mix64(
            seed ^ mix64(index.wrapping_mul(0xD1B5_4A32_D192_ED03)),
        ))
    }

    #[inline(always)]
    fn draw(&self, k: u64) -> u64 {
        mix64(self.0.wrapping_add(k.wrapping_mul(0x9E37_79B9_7F4A_7C15)))
    }

    /// Uniform in [0, 1).
    #[inline(always)]
    pub fn uniform(&self, k: u64) -> f32 {
        (self.draw(k) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Approximately standard normal: the Irwin–Hall sum of four 16-bit uniforms, scaled
    /// to unit variance. Bounded at ±3.46 sigma, which suits sensor noise.
    #[inline(always)]
    pub fn normal(&self, k: u64) -> f32 {
        let r = self.draw(k);
        let s = (r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48);
        // Mean 2 * 65535, variance 4 / 12 (in units of 65536²).
        (s as f32 * (1.0 / 65536.0) - 2.0) * 1.732_050_8
    }
}

/// A lattice hash in [0, 1) for value noise: a cheap 32-bit integer mix (value noise
/// needs eight per sample, and a full SplitMix64 each was the renderer's largest cost).
#[inline(always)]
fn lattice(x: i32, y: i32, z: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8DA6_B343)
        ^ (y as u32).wrapping_mul(0xD816_3841)
        ^ (z as u32).wrapping_mul(0xCB1A_B31F);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// `floor(x)` as an integer without a libm call (the x86-64 baseline has no SSE4.1
/// rounding instruction, so `f32::floor` is a function call per component).
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from((i as f32) > x)
}

/// Trilinear value noise with smoothstep weights, in [0, 1).
#[inline]
pub(crate) fn value_noise(p: Vec3A) -> f32 {
    let (x, y, z) = (floor_i32(p.x), floor_i32(p.y), floor_i32(p.z));
    let t = p - Vec3A::new(x as f32, y as f32, z as f32);
    let w = t * t * (Vec3A::splat(3.0) - 2.0 * t);
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c = |dx, dy, dz| lattice(x + dx, y + dy, z + dz);
    let x00 = lerp(c(0, 0, 0), c(1, 0, 0), w.x);
    let x10 = lerp(c(0, 1, 0), c(1, 1, 0), w.x);
    let x01 = lerp(c(0, 0, 1), c(1, 0, 1), w.x);
    let x11 = lerp(c(0, 1, 1), c(1, 1, 1), w.x);
    lerp(lerp(x00, x10, w.y), lerp(x01, x11, w.y), w.z)
}

/// The brightness factor of a texture at a point in the part's own frame (about 1).
pub(crate) fn texture_factor(texture: &Texture, p: Vec3A) -> f32 {
    match *texture {
        Texture::Plain => 1.0,
        Texture::Stripes { period_m, contrast } => {
            // Wood-like: bands across x, bent a little by noise so they are not ruler lines.
            let period = period_m.max(1e-3);
            let bend = value_noise(p * (2.0 / period)) * 0.6;
            let phase = (p.x / period + bend) * std::f32::consts::TAU;
            1.0 + 0.5 * contrast * phase.sin()
        }
        Texture::Checker { cell_m, contrast } => {
            let c = (p / cell_m.max(1e-3)).floor();
            let parity = (c.x as i32 + c.y as i32 + c.z as i32) & 1;
            1.0 + 0.5 * contrast * if parity == 0 { 1.0 } else { -1.0 }
        }
        Texture::Noise { scale_m, contrast } => {
            let q = p / scale_m.max(1e-3);
            // Two octaves: blotches plus finer grain.
            let n = 0.65 * value_noise(q) + 0.35 * value_noise(q * 2.7 + Vec3A::splat(17.0));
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

    /// The sRGB byte of a linear value (clamped to [0, 1]).
    #[inline(always)]
    pub fn encode(&self, linear: f32) -> u8 {
        self.0[(linear.clamp(0.0, 1.0) * 4095.0) as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_draws_have_unit_variance() {
        let n = 20_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for i in 0..n {
            let x = PixelRng::new(3, i).normal(0) as f64;
            sum += x;
            sq += x * x;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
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
        assert_eq!(SrgbTable::new().encode(1.0), 255);
        assert_eq!(SrgbTable::new().encode(-1.0), 0);
    }
}
