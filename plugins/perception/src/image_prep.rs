//! Image preparation for the 2D detector: check an RGB-D frame's buffers, resize the RGB
//! image to the detector's fixed input size (bilinear, half-pixel centres like
//! `torch.nn.functional.interpolate(align_corners=False)`), write it as float32 CHW in
//! 0..1 (the detector graph normalises itself), and map boxes back to the original image.

use crate::error::PerceptionError;
use garvey_core::ecs::RgbdFrame;

/// A fixed network input size, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InputSize {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

impl InputSize {
    /// Number of float values of a CHW RGB tensor of this size.
    pub fn tensor_len(&self) -> usize {
        3 * self.width as usize * self.height as usize
    }
}

/// Checks that a frame's RGB and depth buffers match its intrinsics.
pub fn validate_frame(frame: &RgbdFrame) -> Result<(), PerceptionError> {
    let k = &frame.intrinsics;
    if !k.is_valid() || !k.cx.is_finite() || !k.cy.is_finite() {
        return Err(PerceptionError::Intrinsics(format!(
            "fx {} fy {} cx {} cy {} size {}x{}",
            k.fx, k.fy, k.cx, k.cy, k.width, k.height
        )));
    }
    let pixels = k.width as usize * k.height as usize;
    if frame.rgb.len() != pixels * 3 {
        return Err(PerceptionError::ImageSize {
            what: "rgb",
            width: k.width,
            height: k.height,
            encoding: "rgb8",
            expected: pixels * 3,
            actual: frame.rgb.len(),
        });
    }
    if frame.depth_m.len() != pixels {
        return Err(PerceptionError::ImageSize {
            what: "depth",
            width: k.width,
            height: k.height,
            encoding: "32FC1",
            expected: pixels,
            actual: frame.depth_m.len(),
        });
    }
    Ok(())
}

/// Accepts the RGB encodings the pipeline reads (ROS names); anything else is an error.
pub fn check_rgb_encoding(encoding: &str) -> Result<(), PerceptionError> {
    match encoding {
        "rgb8" => Ok(()),
        other => Err(PerceptionError::Encoding {
            what: "rgb",
            encoding: other.to_string(),
            expected: "rgb8 (convert bgra8/bgr8 at the bridge)",
        }),
    }
}

/// How boxes in the network input map back to the original image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageScale {
    /// Original width / input width.
    pub sx: f32,
    /// Original height / input height.
    pub sy: f32,
    /// Original width, pixels (boxes are clamped to it).
    pub width: f32,
    /// Original height, pixels.
    pub height: f32,
}

impl ImageScale {
    /// The scale from `input` back to an original image of `width` x `height`.
    pub fn new(width: u32, height: u32, input: InputSize) -> Self {
        Self {
            sx: width as f32 / input.width as f32,
            sy: height as f32 / input.height as f32,
            width: width as f32,
            height: height as f32,
        }
    }

    /// A box x1 y1 x2 y2 in input pixels to original pixels, clamped to the image.
    pub fn to_original(&self, b: [f32; 4]) -> [f32; 4] {
        [
            (b[0] * self.sx).clamp(0.0, self.width),
            (b[1] * self.sy).clamp(0.0, self.height),
            (b[2] * self.sx).clamp(0.0, self.width),
            (b[3] * self.sy).clamp(0.0, self.height),
        ]
    }

    /// A box in original pixels to input pixels.
    pub fn to_input(&self, b: [f32; 4]) -> [f32; 4] {
        [
            b[0] / self.sx,
            b[1] / self.sy,
            b[2] / self.sx,
            b[3] / self.sy,
        ]
    }
}

/// Resizes an RGB8 image (row-major, `width * height * 3` bytes) to `input` and writes it
/// into `out` as float32 CHW in 0..1. `out` is resized to [`InputSize::tensor_len`].
pub fn resize_to_chw(
    rgb: &[u8],
    width: u32,
    height: u32,
    input: InputSize,
    out: &mut Vec<f32>,
) -> Result<ImageScale, PerceptionError> {
    let (w, h) = (width as usize, height as usize);
    if w == 0 || h == 0 || rgb.len() != w * h * 3 {
        return Err(PerceptionError::ImageSize {
            what: "rgb",
            width,
            height,
            encoding: "rgb8",
            expected: w * h * 3,
            actual: rgb.len(),
        });
    }
    if input.width == 0 || input.height == 0 {
        return Err(PerceptionError::Config {
            origin: "detector input size".into(),
            message: format!("{}x{} is empty", input.width, input.height),
        });
    }
    let (ow, oh) = (input.width as usize, input.height as usize);
    let plane = ow * oh;
    out.clear();
    out.resize(3 * plane, 0.0);
    const INV: f32 = 1.0 / 255.0;
    if ow == w && oh == h {
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            out[i] = px[0] as f32 * INV;
            out[plane + i] = px[1] as f32 * INV;
            out[2 * plane + i] = px[2] as f32 * INV;
        }
        return Ok(ImageScale::new(width, height, input));
    }
    let (sx, sy) = (w as f32 / ow as f32, h as f32 / oh as f32);
    // Precompute the horizontal taps once per column.
    let cols: Vec<(usize, usize, f32)> = (0..ow)
        .map(|x| {
            let fx = ((x as f32 + 0.5) * sx - 0.5).max(0.0);
            let x0 = (fx as usize).min(w - 1);
            let x1 = (x0 + 1).min(w - 1);
            (x0, x1, fx - x0 as f32)
        })
        .collect();
    for y in 0..oh {
        let fy = ((y as f32 + 0.5) * sy - 0.5).max(0.0);
        let y0 = (fy as usize).min(h - 1);
        let y1 = (y0 + 1).min(h - 1);
        let wy = fy - y0 as f32;
        let (r0, r1) = (
            &rgb[y0 * w * 3..(y0 + 1) * w * 3],
            &rgb[y1 * w * 3..(y1 + 1) * w * 3],
        );
        for (x, &(x0, x1, wx)) in cols.iter().enumerate() {
            for c in 0..3 {
                let a = r0[x0 * 3 + c] as f32 * (1.0 - wx) + r0[x1 * 3 + c] as f32 * wx;
                let b = r1[x0 * 3 + c] as f32 * (1.0 - wx) + r1[x1 * 3 + c] as f32 * wx;
                out[c * plane + y * ow + x] = (a * (1.0 - wy) + b * wy) * INV;
            }
        }
    }
    Ok(ImageScale::new(width, height, input))
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};

    fn frame(w: u32, h: u32) -> RgbdFrame {
        RgbdFrame {
            stamp_s: 0.0,
            intrinsics: CameraIntrinsics::zed2_like(w, h),
            frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, 0.0),
            rgb: vec![0; (w * h * 3) as usize],
            depth_m: vec![1.0; (w * h) as usize],
        }
    }

    #[test]
    fn same_size_is_a_plain_layout_change() {
        let rgb: Vec<u8> = (0..2 * 2 * 3).map(|i| (i * 10) as u8).collect();
        let mut out = Vec::new();
        let s = resize_to_chw(
            &rgb,
            2,
            2,
            InputSize {
                width: 2,
                height: 2,
            },
            &mut out,
        )
        .unwrap();
        assert_eq!(out.len(), 12);
        // red plane = bytes 0, 3, 6, 9
        for (got, want) in out[0..4].iter().zip([0.0, 30.0, 60.0, 90.0]) {
            assert!((got - want / 255.0).abs() < 1e-6);
        }
        // green plane starts at byte 1
        assert!((out[4] - 10.0 / 255.0).abs() < 1e-6);
        assert_eq!(s.sx, 1.0);
    }

    #[test]
    fn downscale_by_two_averages_pixel_pairs() {
        // 4x2 image, one row of 0 and one of 255 -> a 2x1 image of mid grey.
        let mut rgb = vec![0u8; 4 * 2 * 3];
        rgb[12..].fill(255);
        let mut out = Vec::new();
        let s = resize_to_chw(
            &rgb,
            4,
            2,
            InputSize {
                width: 2,
                height: 1,
            },
            &mut out,
        )
        .unwrap();
        assert!(out.iter().all(|v| (v - 0.5).abs() < 1e-6), "{out:?}");
        assert_eq!((s.sx, s.sy), (2.0, 2.0));
        let b = s.to_original([1.0, 0.0, 2.0, 1.0]);
        assert_eq!(b, [2.0, 0.0, 4.0, 2.0]);
        assert_eq!(s.to_input(b), [1.0, 0.0, 2.0, 1.0]);
        // clamped to the image
        assert_eq!(s.to_original([-3.0, 0.0, 9.0, 9.0]), [0.0, 0.0, 4.0, 2.0]);
    }

    #[test]
    fn constant_images_stay_constant_at_any_scale() {
        let rgb = vec![51u8; 7 * 5 * 3];
        let mut out = Vec::new();
        for (w, h) in [(3, 2), (14, 10), (11, 3)] {
            resize_to_chw(
                &rgb,
                7,
                5,
                InputSize {
                    width: w,
                    height: h,
                },
                &mut out,
            )
            .unwrap();
            assert!(out.iter().all(|v| (v - 0.2).abs() < 1e-6));
        }
    }

    #[test]
    fn wrong_buffer_sizes_are_clear_errors() {
        let mut out = Vec::new();
        let err = resize_to_chw(
            &[0; 10],
            2,
            2,
            InputSize {
                width: 2,
                height: 2,
            },
            &mut out,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("expected 12 bytes") && err.contains("got 10"),
            "{err}"
        );
        let mut f = frame(8, 6);
        assert!(validate_frame(&f).is_ok());
        f.depth_m.pop();
        let err = validate_frame(&f).unwrap_err().to_string();
        assert!(err.contains("depth") && err.contains("32FC1"), "{err}");
        f.rgb.push(0);
        assert!(validate_frame(&f).unwrap_err().to_string().contains("rgb"));
        assert!(check_rgb_encoding("rgb8").is_ok());
        let err = check_rgb_encoding("bgra8").unwrap_err().to_string();
        assert!(err.contains("bgra8") && err.contains("rgb8"), "{err}");
    }
}
