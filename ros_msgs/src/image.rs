//! Conversions between ROS images and garvey's frame buffers, with the checks that keep a
//! bad message from turning into a bad frame.
//!
//! RGB comes in as `rgb8`, `bgr8`, `bgra8` or `rgba8` and leaves as RGB8. Depth comes in as
//! `32FC1` metres or `16UC1`/`mono16` millimetres and leaves as f32 metres, NaN where the
//! sensor had nothing (0 mm, NaN, inf or negative). Sizes, steps and focal lengths are
//! checked; a failure is a [`FrameError`] saying what was wrong, and the caller drops
//! the frame.

use crate::msgs::{CameraInfo, Header, Image};
use garvey_core::ecs::CameraIntrinsics;

/// Why an image or camera_info cannot become a frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// The encoding string is not one this channel accepts.
    #[error("encoding `{got}` is not supported here (expected one of {expected})")]
    Encoding {
        /// What the message said.
        got: String,
        /// What would have been accepted.
        expected: &'static str,
    },
    /// The image has no pixels.
    #[error("empty image ({width}x{height}, {bytes} bytes)")]
    Empty {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Data length.
        bytes: usize,
    },
    /// `step` or the data length do not fit width, height and encoding.
    #[error(
        "size mismatch: {width}x{height} {encoding} needs step >= {min_step} and {need} bytes, got step {step} and {bytes} bytes"
    )]
    Size {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Encoding.
        encoding: String,
        /// Smallest valid step.
        min_step: usize,
        /// Step given.
        step: u32,
        /// Bytes needed (`step * height`).
        need: usize,
        /// Bytes given.
        bytes: usize,
    },
    /// camera_info with a zero, negative or non-finite focal length (as f32), a principal
    /// point that is not finite, or no size.
    #[error("camera_info is unusable: fx {fx}, fy {fy}, size {width}x{height}")]
    Intrinsics {
        /// fx.
        fx: f64,
        /// fy.
        fy: f64,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// RGB and depth (or camera_info) disagree on the size.
    #[error("RGB is {rgb_w}x{rgb_h} but {other} is {w}x{h}")]
    Mismatch {
        /// RGB width.
        rgb_w: u32,
        /// RGB height.
        rgb_h: u32,
        /// What disagrees (depth, camera_info).
        other: &'static str,
        /// Its width.
        w: u32,
        /// Its height.
        h: u32,
    },
}

impl FrameError {
    /// A short stable name for counting ("encoding", "size", ...).
    pub fn kind(&self) -> &'static str {
        match self {
            FrameError::Encoding { .. } => "encoding",
            FrameError::Empty { .. } => "empty",
            FrameError::Size { .. } => "size",
            FrameError::Intrinsics { .. } => "intrinsics",
            FrameError::Mismatch { .. } => "mismatch",
        }
    }
}

/// A decoded colour image.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    /// Exposure time, seconds (the header stamp).
    pub stamp_s: f64,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// RGB8 row-major, no padding.
    pub rgb: Vec<u8>,
}

/// A decoded depth image.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Exposure time, seconds (the header stamp).
    pub stamp_s: f64,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Metres, NaN where invalid.
    pub depth_m: Vec<f32>,
}

fn check_size(img: &Image, bytes_per_pixel: usize) -> Result<(), FrameError> {
    if img.width == 0 || img.height == 0 || img.data.is_empty() {
        return Err(FrameError::Empty {
            width: img.width,
            height: img.height,
            bytes: img.data.len(),
        });
    }
    let min_step = img.width as usize * bytes_per_pixel;
    let need = img.step as usize * img.height as usize;
    if (img.step as usize) < min_step || img.data.len() < need {
        return Err(FrameError::Size {
            width: img.width,
            height: img.height,
            encoding: img.encoding.clone(),
            min_step,
            step: img.step,
            need,
            bytes: img.data.len(),
        });
    }
    Ok(())
}

/// Decodes an RGB image (`rgb8`, `bgr8`, `bgra8`, `rgba8`) into RGB8.
pub fn decode_rgb(img: &Image) -> Result<RgbImage, FrameError> {
    // (bytes per pixel, index of r, g, b)
    let (bpp, order) = match img.encoding.as_str() {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "bgra8" => (4, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        _ => {
            return Err(FrameError::Encoding {
                got: img.encoding.clone(),
                expected: "rgb8, bgr8, bgra8, rgba8",
            });
        }
    };
    check_size(img, bpp)?;
    let (w, h) = (img.width as usize, img.height as usize);
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in img.data.chunks_exact(img.step as usize).take(h) {
        let row = &row[..w * bpp];
        if bpp == 3 && order == [0, 1, 2] {
            rgb.extend_from_slice(row);
        } else {
            for px in row.chunks_exact(bpp) {
                rgb.extend_from_slice(&[px[order[0]], px[order[1]], px[order[2]]]);
            }
        }
    }
    Ok(RgbImage {
        stamp_s: img.header.stamp.as_secs_f64(),
        width: img.width,
        height: img.height,
        rgb,
    })
}

/// Decodes a depth image (`32FC1` metres, `16UC1`/`mono16` millimetres) into metres.
pub fn decode_depth(img: &Image) -> Result<DepthImage, FrameError> {
    let millimetres = match img.encoding.as_str() {
        "32FC1" => false,
        "16UC1" | "mono16" => true,
        _ => {
            return Err(FrameError::Encoding {
                got: img.encoding.clone(),
                expected: "32FC1, 16UC1, mono16",
            });
        }
    };
    let bpp = if millimetres { 2 } else { 4 };
    check_size(img, bpp)?;
    let (w, h) = (img.width as usize, img.height as usize);
    let big = img.is_bigendian != 0;
    let mut depth_m = Vec::with_capacity(w * h);
    for row in img.data.chunks_exact(img.step as usize).take(h) {
        for px in row[..w * bpp].chunks_exact(bpp) {
            let d = if millimetres {
                let v = if big {
                    u16::from_be_bytes([px[0], px[1]])
                } else {
                    u16::from_le_bytes([px[0], px[1]])
                };
                if v == 0 { f32::NAN } else { v as f32 * 1e-3 }
            } else {
                let b = [px[0], px[1], px[2], px[3]];
                let v = if big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                };
                if v.is_finite() && v > 0.0 {
                    v
                } else {
                    f32::NAN
                }
            };
            depth_m.push(d);
        }
    }
    Ok(DepthImage {
        stamp_s: img.header.stamp.as_secs_f64(),
        width: img.width,
        height: img.height,
        depth_m,
    })
}

/// Intrinsics from camera_info (`k` row-major: fx = k[0], cx = k[2], fy = k[4], cy = k[5]).
/// The focal lengths are checked as the f32s garvey uses: 1e-50 and 1e40 are positive,
/// finite f64s that become 0 and infinity. A principal point that is not finite (as f32)
/// is refused too.
pub fn intrinsics(info: &CameraInfo) -> Result<CameraIntrinsics, FrameError> {
    let (fx, fy) = (info.k[0], info.k[4]);
    let k = CameraIntrinsics {
        fx: fx as f32,
        fy: fy as f32,
        cx: info.k[2] as f32,
        cy: info.k[5] as f32,
        width: info.width,
        height: info.height,
    };
    if !k.is_valid() || !k.cx.is_finite() || !k.cy.is_finite() {
        return Err(FrameError::Intrinsics {
            fx,
            fy,
            width: info.width,
            height: info.height,
        });
    }
    Ok(k)
}

/// An `rgb8` Image of an RGB8 buffer.
pub fn rgb_image(header: Header, width: u32, height: u32, rgb: &[u8]) -> Image {
    Image {
        header,
        height,
        width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: width * 3,
        data: rgb.to_vec(),
    }
}

/// A `32FC1` Image of a depth buffer in metres.
pub fn depth_image(header: Header, width: u32, height: u32, depth_m: &[f32]) -> Image {
    // One pass over a pre-sized buffer (pushing 4 bytes at a time was a measurable part
    // of recording a frame).
    let mut data = vec![0u8; depth_m.len() * 4];
    for (out, d) in data.chunks_exact_mut(4).zip(depth_m) {
        out.copy_from_slice(&d.to_le_bytes());
    }
    Image {
        header,
        height,
        width,
        encoding: "32FC1".into(),
        is_bigendian: 0,
        step: width * 4,
        data,
    }
}

/// A plumb_bob camera_info for pinhole intrinsics without distortion.
pub fn camera_info(header: Header, k: &CameraIntrinsics) -> CameraInfo {
    let (fx, fy, cx, cy) = (k.fx as f64, k.fy as f64, k.cx as f64, k.cy as f64);
    CameraInfo {
        header,
        height: k.height,
        width: k.width,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(encoding: &str, w: u32, h: u32, step: u32, data: Vec<u8>) -> Image {
        Image {
            header: Header::default(),
            height: h,
            width: w,
            encoding: encoding.into(),
            is_bigendian: 0,
            step,
            data,
        }
    }

    #[test]
    fn bgra_and_bgr_become_rgb_with_row_padding_dropped() {
        // 2x1 bgra8 with 2 bytes of row padding.
        let i = img("bgra8", 2, 1, 10, vec![3, 2, 1, 255, 6, 5, 4, 255, 0, 0]);
        assert_eq!(decode_rgb(&i).unwrap().rgb, [1, 2, 3, 4, 5, 6]);
        let i = img("bgr8", 1, 2, 3, vec![3, 2, 1, 6, 5, 4]);
        assert_eq!(decode_rgb(&i).unwrap().rgb, [1, 2, 3, 4, 5, 6]);
        let i = img("rgb8", 1, 1, 3, vec![9, 8, 7]);
        assert_eq!(decode_rgb(&i).unwrap().rgb, [9, 8, 7]);
    }

    #[test]
    fn depth_in_millimetres_and_metres() {
        let i = img(
            "16UC1",
            2,
            1,
            4,
            [1500u16, 0].iter().flat_map(|v| v.to_le_bytes()).collect(),
        );
        let d = decode_depth(&i).unwrap().depth_m;
        assert!((d[0] - 1.5).abs() < 1e-6 && d[1].is_nan());
        let i = img("mono16", 1, 1, 2, 2000u16.to_le_bytes().to_vec());
        assert!((decode_depth(&i).unwrap().depth_m[0] - 2.0).abs() < 1e-6);
        let i = depth_image(Header::default(), 3, 1, &[1.0, f32::INFINITY, -1.0]);
        let d = decode_depth(&i).unwrap().depth_m;
        assert_eq!(d[0], 1.0);
        assert!(d[1].is_nan() && d[2].is_nan());
    }

    #[test]
    fn bad_images_say_what_is_wrong() {
        let e = decode_rgb(&img("yuv422", 1, 1, 2, vec![0, 0])).unwrap_err();
        assert_eq!(e.kind(), "encoding");
        assert!(e.to_string().contains("yuv422"));
        assert_eq!(
            decode_rgb(&img("rgb8", 0, 0, 0, vec![]))
                .unwrap_err()
                .kind(),
            "empty"
        );
        assert_eq!(
            decode_rgb(&img("rgb8", 4, 2, 12, vec![0; 20]))
                .unwrap_err()
                .kind(),
            "size"
        );
        assert_eq!(
            decode_rgb(&img("rgb8", 4, 2, 8, vec![0; 24]))
                .unwrap_err()
                .kind(),
            "size"
        );
        assert_eq!(
            decode_depth(&img("rgb8", 1, 1, 3, vec![0; 3]))
                .unwrap_err()
                .kind(),
            "encoding"
        );
    }

    #[test]
    fn camera_info_round_trip_and_zero_focal_length() {
        let k = CameraIntrinsics::zed2_like(640, 480);
        let info = camera_info(Header::default(), &k);
        assert_eq!(intrinsics(&info).unwrap(), k);
        let mut bad = info.clone();
        bad.k[0] = 0.0;
        assert_eq!(intrinsics(&bad).unwrap_err().kind(), "intrinsics");
        // Positive and finite as f64, but 0 and infinity as the f32s garvey uses.
        for fx in [1e-50, 1e40] {
            let mut bad = info.clone();
            bad.k[0] = fx;
            assert_eq!(intrinsics(&bad).unwrap_err().kind(), "intrinsics", "{fx}");
        }
        for i in [2, 5] {
            let mut bad = info.clone();
            bad.k[i] = f64::NAN;
            assert_eq!(intrinsics(&bad).unwrap_err().kind(), "intrinsics", "k[{i}]");
        }
    }
}
