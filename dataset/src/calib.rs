//! `calib/ID.txt`: the tilt rotation `Rtilt` and the intrinsic matrix `K` of one frame.
//!
//! The file holds two lines of 9 floats, each matrix column-major (MATLAB's `M(:)`,
//! numpy's Fortran order), which is exactly `glam::Mat3`'s array order.
//!
//! Coordinate chain (SUN RGB-D): a point in the *depth camera* frame (x right, y along
//! the optical axis, z up of the camera body) times `Rtilt` is in *upright depth*
//! (x right, y forward, z up, gravity-aligned). Projection goes the other way:
//! `Rtilt^T`, then (x, y, z) -> (x, -z, y) into optical axes, then `K`. Pixel
//! coordinates from `K` follow MATLAB: the first pixel's centre is at (1, 1).

use crate::error::{DatasetError, Result};
use crate::text::{finite_f32s, push_floats, token_lines};
use glam::{Mat3, Vec2, Vec3};
use std::path::Path;

/// The calibration of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calib {
    /// Rotation from the depth camera frame into upright depth coordinates.
    pub rtilt: Mat3,
    /// Pinhole intrinsics: `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (row-major notation).
    pub k: Mat3,
}

impl Calib {
    /// A calibration from `Rtilt` and the four pinhole numbers (pixels, 1-based centre).
    pub fn from_pinhole(rtilt: Mat3, fx: f32, fy: f32, cx: f32, cy: f32) -> Self {
        Self {
            rtilt,
            k: Mat3::from_cols(
                Vec3::new(fx, 0.0, 0.0),
                Vec3::new(0.0, fy, 0.0),
                Vec3::new(cx, cy, 1.0),
            ),
        }
    }

    /// Focal length along image x, pixels: `K[0,0]`.
    pub fn fx(&self) -> f32 {
        self.k.x_axis.x
    }

    /// Focal length along image y, pixels: `K[1,1]`.
    pub fn fy(&self) -> f32 {
        self.k.y_axis.y
    }

    /// Principal point x, pixels: `K[0,2]`.
    pub fn cx(&self) -> f32 {
        self.k.z_axis.x
    }

    /// Principal point y, pixels: `K[1,2]`.
    pub fn cy(&self) -> f32 {
        self.k.z_axis.y
    }

    /// Projects a point in upright depth coordinates to pixel coordinates (1-based, as
    /// SUN RGB-D's `K` is) and its depth along the optical axis in metres.
    ///
    /// Points behind the camera give a non-positive depth; callers drop them.
    pub fn project_upright_depth(&self, p: Vec3) -> (Vec2, f32) {
        let cam = self.rtilt.transpose() * p;
        let optical = Vec3::new(cam.x, -cam.z, cam.y);
        let uvw = self.k * optical;
        (Vec2::new(uvw.x / uvw.z, uvw.y / uvw.z), optical.z)
    }

    /// Back-projects a pixel (1-based coordinates) at `depth_m` along the optical axis
    /// into upright depth coordinates, as the SUN RGB-D toolbox's `read3dPoints` does:
    /// `x = (u - cx) d / fx`, `y = (v - cy) d / fy`, point = `Rtilt [x, d, -y]`.
    pub fn back_project(&self, u: f32, v: f32, depth_m: f32) -> Vec3 {
        let x = (u - self.cx()) * depth_m / self.fx();
        let y = (v - self.cy()) * depth_m / self.fy();
        self.rtilt * Vec3::new(x, depth_m, -y)
    }

    /// Parses the text of a calib file; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let lines: Vec<_> = token_lines(text).collect();
        if lines.len() != 2 {
            let line = lines.get(2).map(|(n, _)| *n).unwrap_or(lines.len().max(1));
            return Err(DatasetError::parse(
                path,
                line,
                None,
                format!(
                    "a calib file has 2 lines (Rtilt, then K, each 9 numbers column-major), found {}",
                    lines.len()
                ),
            ));
        }
        let mut mats = [Mat3::IDENTITY; 2];
        for (m, (line, tokens)) in mats.iter_mut().zip(&lines) {
            if tokens.len() != 9 {
                return Err(DatasetError::parse(
                    path,
                    *line,
                    None,
                    format!(
                        "expected 9 numbers ({} column-major), found {}",
                        if *line == lines[0].0 { "Rtilt" } else { "K" },
                        tokens.len()
                    ),
                ));
            }
            *m = Mat3::from_cols_array(&finite_f32s::<9>(path, *line, tokens, 0)?);
        }
        let calib = Calib {
            rtilt: mats[0],
            k: mats[1],
        };
        if calib.fx() <= 0.0 || calib.fy() <= 0.0 {
            return Err(DatasetError::parse(
                path,
                lines[1].0,
                None,
                format!(
                    "K has focal lengths fx = {}, fy = {}; both must be positive",
                    calib.fx(),
                    calib.fy()
                ),
            ));
        }
        Ok(calib)
    }

    /// The text of a calib file (bit-exact on reading back).
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(256);
        push_floats(&mut s, &self.rtilt.to_cols_array());
        s.push('\n');
        push_floats(&mut s, &self.k.to_cols_array());
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_toolbox_style_file_column_major() {
        // A kv2 frame: Rtilt tilted a little about x, K with fx = fy = 529.5, cx 365, cy 265.
        let text = "0.999 0.000 0.044 0.000 1.000 0.000 -0.044 0.000 0.999\n\
                    529.5 0 0 0 529.5 0 365 265 1\n";
        let c = Calib::parse(text, Path::new("calib/000001.txt")).unwrap();
        assert_eq!(c.fx(), 529.5);
        assert_eq!(c.fy(), 529.5);
        assert_eq!(c.cx(), 365.0);
        assert_eq!(c.cy(), 265.0);
        // Column-major: the third number is Rtilt[2,0], the seventh Rtilt[0,2].
        assert_eq!(c.rtilt.x_axis.z, 0.044);
        assert_eq!(c.rtilt.z_axis.x, -0.044);
    }

    #[test]
    fn projection_inverts_back_projection() {
        let rtilt = Mat3::from_rotation_x(0.2);
        let c = Calib::from_pinhole(rtilt, 520.0, 521.0, 320.5, 240.5);
        let p = c.back_project(100.0, 50.0, 2.5);
        let (uv, d) = c.project_upright_depth(p);
        assert!(
            (uv.x - 100.0).abs() < 1e-3 && (uv.y - 50.0).abs() < 1e-3,
            "{uv}"
        );
        assert!((d - 2.5).abs() < 1e-5);
        // The principal point at depth d is straight ahead of a level camera.
        let level = Calib::from_pinhole(Mat3::IDENTITY, 520.0, 520.0, 320.0, 240.0);
        assert_eq!(
            level.back_project(320.0, 240.0, 3.0),
            Vec3::new(0.0, 3.0, 0.0)
        );
        // Image up (smaller v) is +z.
        assert!(level.back_project(320.0, 100.0, 3.0).z > 0.0);
    }

    #[test]
    fn bad_files_name_line_and_token() {
        let p = Path::new("calib/000007.txt");
        let e = Calib::parse("1 0 0 0 1 0 0 0 1\n", p)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("calib/000007.txt:1:") && e.contains("2 lines"),
            "{e}"
        );
        let e = Calib::parse("1 0 0 0 1 0 0 0 1\n1 0 0 0 1 0 0 0\n", p)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("calib/000007.txt:2:") && e.contains("found 8"),
            "{e}"
        );
        let e = Calib::parse("1 0 0 0 1 0 0 0 1\n1 0 0 0 nan 0 0 0 1\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("calib/000007.txt:2: token 5:"), "{e}");
        assert!(e.contains("finite"), "{e}");
        let e = Calib::parse("1 0 0 0 1 0 0 x 1\n1 0 0 0 1 0 0 0 1\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("calib/000007.txt:1: token 8:"), "{e}");
        let e = Calib::parse("1 0 0 0 1 0 0 0 1\n0 0 0 0 1 0 0 0 1\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("focal"), "{e}");
    }

    #[test]
    fn text_round_trips_bit_exactly() {
        let c = Calib::from_pinhole(
            Mat3::from_rotation_x(0.123_456_79) * Mat3::from_rotation_z(-1e-7),
            527.123_4,
            527.987_7,
            320.5,
            180.25,
        );
        let back = Calib::parse(&c.to_text(), Path::new("x")).unwrap();
        assert_eq!(
            back.rtilt.to_cols_array().map(f32::to_bits),
            c.rtilt.to_cols_array().map(f32::to_bits)
        );
        assert_eq!(
            back.k.to_cols_array().map(f32::to_bits),
            c.k.to_cols_array().map(f32::to_bits)
        );
    }
}
