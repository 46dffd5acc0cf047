//! Depth points: the `depth/ID.txt` point files of the layout, and the raw 16-bit depth
//! PNGs of the real SUN RGB-D turned into the same points.
//!
//! `depth/ID.txt` holds one point per line, `x y z r g b`: position in upright depth
//! coordinates (x right, y forward, z up, metres) and colour in 0..1. Invalid (NaN)
//! points are not written; a non-finite number in the file is an error.
//!
//! Raw SUN RGB-D depth (`depth_bfx/*.png` or `depth/*.png`): 16-bit values whose bits are
//! rotated by 3 (`d = (v >> 3) | (v << 13)`), in millimetres, clamped at 8 m; 0 is no
//! measurement. Back-projection uses 1-based pixel coordinates and `Rtilt` (see
//! [`Calib::back_project`]).

use crate::calib::Calib;
use crate::error::{DatasetError, Result};
use crate::skips::SkipReport;
use crate::text::{finite_f32s, push_floats, token_lines};
use glam::Vec3;
use std::path::Path;

/// The far clamp the SUN RGB-D toolbox applies to raw depth, metres.
pub const RAW_DEPTH_MAX_M: f32 = 8.0;

/// One coloured point of a frame's depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthPoint {
    /// Position in upright depth coordinates, metres.
    pub position: Vec3,
    /// Colour, red, green, blue in 0..1.
    pub rgb: Vec3,
}

/// Parses a depth point file; `path` names it in errors.
pub fn parse_depth(text: &str, path: &Path) -> Result<Vec<DepthPoint>> {
    let mut out = Vec::with_capacity(text.len() / 48);
    for (line, tokens) in token_lines(text) {
        out.push(parse_depth_row(&tokens, path, line)?);
    }
    Ok(out)
}

/// Parses a depth point file, leaving out the rows that are not 6 finite numbers (some
/// exports keep the NaN points): each is counted in `skips` with its file and line.
pub fn parse_depth_lenient(text: &str, path: &Path, skips: &mut SkipReport) -> Vec<DepthPoint> {
    let mut out = Vec::with_capacity(text.len() / 48);
    for (line, tokens) in token_lines(text) {
        match parse_depth_row(&tokens, path, line) {
            Ok(p) => out.push(p),
            Err(e) => skips.bad_depth_row(&e),
        }
    }
    out
}

fn parse_depth_row(tokens: &[&str], path: &Path, line: usize) -> Result<DepthPoint> {
    if tokens.len() != 6 {
        return Err(DatasetError::parse(
            path,
            line,
            None,
            format!("expected 6 numbers (x y z r g b), found {}", tokens.len()),
        ));
    }
    let v = finite_f32s::<6>(path, line, tokens, 0)?;
    Ok(DepthPoint {
        position: Vec3::new(v[0], v[1], v[2]),
        rgb: Vec3::new(v[3], v[4], v[5]),
    })
}

/// The text of a depth point file (bit-exact on reading back).
pub fn depth_to_text(points: &[DepthPoint]) -> String {
    let mut s = String::with_capacity(points.len() * 56);
    for p in points {
        push_floats(
            &mut s,
            &[
                p.position.x,
                p.position.y,
                p.position.z,
                p.rgb.x,
                p.rgb.y,
                p.rgb.z,
            ],
        );
        s.push('\n');
    }
    s
}

/// One raw SUN RGB-D depth value in metres: the 16-bit rotate, /1000, clamped at 8 m.
/// Returns 0 for "no measurement".
pub fn decode_raw_depth(v: u16) -> f32 {
    // (v >> 3) | (v << 13) on 16 bits is a rotate right by 3.
    (f32::from(v.rotate_right(3)) / 1000.0).min(RAW_DEPTH_MAX_M)
}

/// The inverse of [`decode_raw_depth`] for depths below 8 m (nearest millimetre); for
/// writing test files and synthetic raw depth.
pub fn encode_raw_depth(depth_m: f32) -> u16 {
    let mm = (depth_m * 1000.0).round().clamp(0.0, 8191.0) as u16;
    mm.rotate_left(3)
}

/// Back-projects a decoded depth image (row-major, `width * height` metres, 0 or
/// non-finite = invalid) into upright depth points with their 0-based pixel index.
///
/// Pixel `(col, row)` (0-based) is back-projected at `(col + 1, row + 1)`, the toolbox's
/// 1-based coordinates.
pub fn back_project_depth(depth_m: &[f32], width: usize, calib: &Calib) -> Vec<(usize, Vec3)> {
    depth_m
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_finite() && **d > 0.0)
        .map(|(i, d)| {
            let (col, row) = (i % width, i / width);
            (
                i,
                calib.back_project(col as f32 + 1.0, row as f32 + 1.0, *d),
            )
        })
        .collect()
}

/// Reads a raw SUN RGB-D depth PNG (16-bit grey) into metres, row-major, with its size.
pub fn read_raw_depth_png(path: &Path) -> Result<(Vec<f32>, u32, u32)> {
    let img = image::open(path).map_err(|e| match e {
        image::ImageError::IoError(io) => DatasetError::io(path, "raw depth PNG", io),
        other => DatasetError::Image {
            path: path.into(),
            message: other.to_string(),
        },
    })?;
    if !matches!(img, image::DynamicImage::ImageLuma16(_)) {
        return Err(DatasetError::Image {
            path: path.into(),
            message: format!(
                "raw depth must be a 16-bit grey PNG, found {:?}",
                img.color()
            ),
        });
    }
    let grey = img.into_luma16();
    let (w, h) = grey.dimensions();
    Ok((
        grey.into_raw().into_iter().map(decode_raw_depth).collect(),
        w,
        h,
    ))
}

/// The coloured depth points of a raw SUN RGB-D frame, as `read3dPoints` makes them:
/// decode, back-project, and take each point's colour from the registered RGB image.
pub fn raw_depth_points(
    depth_m: &[f32],
    width: u32,
    image: Option<&image::RgbImage>,
    calib: &Calib,
) -> Vec<DepthPoint> {
    back_project_depth(depth_m, width as usize, calib)
        .into_iter()
        .map(|(i, position)| {
            let rgb = image
                .and_then(|im| {
                    let (x, y) = ((i % width as usize) as u32, (i / width as usize) as u32);
                    (x < im.width() && y < im.height()).then(|| {
                        let p = im.get_pixel(x, y).0;
                        Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0
                    })
                })
                .unwrap_or(Vec3::ZERO);
            DepthPoint { position, rgb }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat3;

    // The toolbox's shift-and-or formula is spelt out on purpose, to check our rotate.
    #[allow(clippy::manual_rotate, clippy::identity_op)]
    #[test]
    fn raw_values_rotate_scale_and_clamp() {
        // 1234 mm stored rotated left by 3 bits.
        let stored: u16 = 1234u16.rotate_left(3);
        assert_eq!(stored, (1234u16 << 3) | (1234u16 >> 13));
        assert_eq!(decode_raw_depth(stored), 1.234);
        // The toolbox formula, written out.
        let v: u16 = 0b1010_0000_0000_0111;
        let d = (v >> 3) | (v << 13);
        assert_eq!(decode_raw_depth(v), (f32::from(d) / 1000.0).min(8.0));
        // 9.5 m clamps to 8 m; 0 stays 0 (invalid).
        assert_eq!(decode_raw_depth(9500u16.rotate_left(3)), 8.0);
        assert_eq!(decode_raw_depth(0), 0.0);
        assert_eq!(decode_raw_depth(encode_raw_depth(2.5)), 2.5);
    }

    #[test]
    fn back_projection_uses_one_based_pixels_and_rtilt() {
        // 3x2 image, principal point at the 1-based centre of pixel (col 1, row 0).
        let calib = Calib::from_pinhole(Mat3::IDENTITY, 100.0, 100.0, 2.0, 1.0);
        let depth = [0.0, 2.0, 2.0, f32::NAN, 1.0, 4.0];
        let pts = back_project_depth(&depth, 3, &calib);
        assert_eq!(pts.len(), 4, "zero and NaN are dropped");
        assert_eq!(pts[0], (1, Vec3::new(0.0, 2.0, 0.0)));
        // col 2 -> u = 3: x = (3 - 2) * 2 / 100
        assert_eq!(pts[1], (2, Vec3::new(0.02, 2.0, 0.0)));
        // row 1 -> v = 2, below the centre: z = -(2 - 1) * 1 / 100
        assert_eq!(pts[2], (4, Vec3::new(0.0, 1.0, -0.01)));
        // A tilted camera: Rtilt multiplies the point.
        let tilt = Mat3::from_rotation_x(0.3);
        let tilted = Calib::from_pinhole(tilt, 100.0, 100.0, 2.0, 1.0);
        let p = back_project_depth(&depth, 3, &tilted)[0].1;
        assert!(p.distance(tilt * Vec3::new(0.0, 2.0, 0.0)) < 1e-6);
    }

    #[test]
    fn raw_png_decodes_to_coloured_points() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.png");
        let raw: Vec<u16> = [1.5f32, 0.0, 3.0, 9.0]
            .iter()
            .map(|d| encode_raw_depth(*d))
            .collect();
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 2, raw)
            .unwrap()
            .save(&path)
            .unwrap();
        let (depth, w, h) = read_raw_depth_png(&path).unwrap();
        assert_eq!((w, h), (2, 2));
        assert_eq!(depth, vec![1.5, 0.0, 3.0, 8.0]);
        let rgb =
            image::RgbImage::from_fn(2, 2, |x, y| image::Rgb([x as u8 * 255, y as u8 * 255, 51]));
        let calib = Calib::from_pinhole(Mat3::IDENTITY, 50.0, 50.0, 1.0, 1.0);
        let pts = raw_depth_points(&depth, w, Some(&rgb), &calib);
        assert_eq!(pts.len(), 3);
        assert_eq!(pts[0].position, Vec3::new(0.0, 1.5, 0.0));
        assert_eq!(pts[0].rgb, Vec3::new(0.0, 0.0, 0.2));
        assert_eq!(pts[2].rgb, Vec3::new(1.0, 1.0, 0.2));
        // An 8-bit PNG is refused with the file named.
        let bad = dir.path().join("rgb.png");
        rgb.save(&bad).unwrap();
        let e = read_raw_depth_png(&bad).unwrap_err().to_string();
        assert!(e.contains("rgb.png") && e.contains("16-bit"), "{e}");
        let e = read_raw_depth_png(&dir.path().join("none.png"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.png") && e.contains("missing"), "{e}");
    }

    #[test]
    fn point_files_round_trip_and_reject_bad_lines() {
        let pts = vec![
            DepthPoint {
                position: Vec3::new(0.1, 2.000_000_2, -1.3),
                rgb: Vec3::new(1.0, 0.5, 1.0 / 3.0),
            },
            DepthPoint {
                position: Vec3::new(-7.777_777, 1e-8, 0.0),
                rgb: Vec3::ZERO,
            },
        ];
        let back = parse_depth(&depth_to_text(&pts), Path::new("x")).unwrap();
        assert_eq!(back, pts);
        let p = Path::new("depth/000003.txt");
        let e = parse_depth("1 2 3 0 0 0\n1 2 3 0 0\n", p)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("depth/000003.txt:2:") && e.contains("found 5"),
            "{e}"
        );
        let e = parse_depth("1 2 nan 0 0 0\n", p).unwrap_err().to_string();
        assert!(e.starts_with("depth/000003.txt:1: token 3:"), "{e}");
    }

    #[test]
    fn lenient_parsing_skips_nan_rows_and_counts_them() {
        let p = Path::new("depth/000004.txt");
        let text = "1 2 3 0 0 0\nNaN NaN NaN 0 0 0\n4 5 6 1 1 1\nnan nan nan nan nan nan\n7 8\n";
        let mut skips = SkipReport::default();
        let pts = parse_depth_lenient(text, p, &mut skips);
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[1].position, Vec3::new(4.0, 5.0, 6.0));
        assert_eq!(skips.bad_depth_rows.count, 3);
        let first = &skips.bad_depth_rows.first;
        assert!(first.starts_with("depth/000004.txt:2: token 1:"), "{first}");
    }
}
