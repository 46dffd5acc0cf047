//! A picture of one rendered frame for people (`garvey sim render`): the RGB image, the
//! depth image colour-mapped (near = warm, far = cool, invalid = black), and the RGB image
//! with the ground-truth 2D boxes and class labels, side by side under a title line.

use super::RenderedFrame;
use crate::ground_truth::FrameTruth;
use garvey_core::taxonomy::Taxonomy;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans (license in `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const FONT_NAME: &str = "dejavu-sans-preview";
/// Height of the title strip above the panels, pixels.
const TITLE_H: u32 = 28;

/// Why a preview could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("writing the preview {path}: {message}")]
pub struct PreviewError {
    /// The output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// A colour map for depth: turbo-like, from red (near) through yellow and green to blue.
fn depth_colour(z: f32, max_m: f32) -> [u8; 3] {
    if !z.is_finite() {
        return [0, 0, 0];
    }
    let t = (z / max_m).clamp(0.0, 1.0);
    // Piecewise-linear through red, yellow, green, cyan, blue.
    let stops: [(f32, [f32; 3]); 5] = [
        (0.0, [0.85, 0.1, 0.1]),
        (0.25, [0.95, 0.85, 0.15]),
        (0.5, [0.2, 0.8, 0.3]),
        (0.75, [0.15, 0.7, 0.9]),
        (1.0, [0.15, 0.15, 0.6]),
    ];
    let k = stops.iter().rposition(|s| s.0 <= t).unwrap_or(0).min(3);
    let (a, b) = (stops[k], stops[k + 1]);
    let f = (t - a.0) / (b.0 - a.0);
    std::array::from_fn(|c| ((a.1[c] + (b.1[c] - a.1[c]) * f) * 255.0) as u8)
}

/// A distinct colour per class for box outlines.
fn class_colour(class: u16) -> RGBColor {
    let h = (class as f32 * 0.618_034).fract();
    let (r, g, b) = hsv(h, 0.85, 1.0);
    RGBColor(r, g, b)
}

fn hsv(h: f32, s: f32, v: f32) -> (u8, u8, u8) {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    let (r, g, b) = match i as i32 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    ((r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8)
}

/// Draws the three panels into an RGB8 buffer of `3 * width` by `height + TITLE_H`.
pub fn preview_rgb(
    frame: &RenderedFrame,
    truth: &FrameTruth,
    taxonomy: &Taxonomy,
    title: &str,
    max_range_m: f32,
) -> Result<(u32, u32, Vec<u8>), String> {
    static FONT_OK: OnceLock<bool> = OnceLock::new();
    if !*FONT_OK.get_or_init(|| register_font(FONT_NAME, FontStyle::Normal, FONT).is_ok()) {
        return Err("the embedded font could not be loaded".into());
    }
    let (w, h) = (frame.width, frame.height);
    let (cw, ch) = (3 * w, h + TITLE_H);
    let mut buf = vec![255u8; (cw * ch * 3) as usize];
    for v in 0..h {
        for u in 0..w {
            let i = (v * w + u) as usize;
            let rgb = [frame.rgb[i * 3], frame.rgb[i * 3 + 1], frame.rgb[i * 3 + 2]];
            let row = ((v + TITLE_H) * cw) as usize;
            let put = |buf: &mut [u8], x: u32, c: [u8; 3]| {
                let o = (row + x as usize) * 3;
                buf[o..o + 3].copy_from_slice(&c);
            };
            put(&mut buf, u, rgb);
            put(&mut buf, w + u, depth_colour(frame.depth_m[i], max_range_m));
            put(&mut buf, 2 * w + u, rgb);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (cw, ch)).into_drawing_area();
        let e = |x: &dyn std::fmt::Display| x.to_string();
        let font = |size: f64| (FONT_NAME, size).into_font();
        root.draw(&Text::new(
            title.to_string(),
            (6, 5),
            font(16.0).color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
        let label = |s: &str, x: u32| {
            Text::new(
                s.to_string(),
                (x as i32 + 4, TITLE_H as i32 + 3),
                font(13.0).color(&WHITE),
            )
        };
        root.draw(&label("RGB", 0)).map_err(|x| e(&x))?;
        root.draw(&label(
            &format!("depth 0–{max_range_m:.0} m (black: invalid)"),
            w,
        ))
        .map_err(|x| e(&x))?;
        root.draw(&label("ground truth: 2D boxes, class, visibility", 2 * w))
            .map_err(|x| e(&x))?;
        let x0 = 2 * w as i32;
        let y0 = TITLE_H as i32;
        for o in &truth.objects {
            let b = o.bbox_2d;
            let c = class_colour(o.class.0);
            let (x1, y1, x2, y2) = (
                x0 + b[0] as i32,
                y0 + b[1] as i32,
                x0 + b[2] as i32 - 1,
                y0 + b[3] as i32 - 1,
            );
            root.draw(&Rectangle::new([(x1, y1), (x2, y2)], c.stroke_width(2)))
                .map_err(|x| e(&x))?;
            let text = format!(
                "{} {:.0}%",
                taxonomy.object_name(o.class),
                o.visibility * 100.0
            );
            let ty = if y1 - 14 >= y0 { y1 - 14 } else { y1 + 2 };
            let tw = 7 * text.len() as i32;
            root.draw(&Rectangle::new([(x1, ty), (x1 + tw, ty + 13)], c.filled()))
                .map_err(|x| e(&x))?;
            root.draw(&Text::new(text, (x1 + 2, ty), font(11.0).color(&BLACK)))
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok((cw, ch, buf))
}

/// Draws the preview and writes it as a PNG.
pub fn save_preview(
    path: &Path,
    frame: &RenderedFrame,
    truth: &FrameTruth,
    taxonomy: &Taxonomy,
    title: &str,
    max_range_m: f32,
) -> Result<(), PreviewError> {
    let err = |message: String| PreviewError {
        path: path.display().to_string(),
        message,
    };
    let (w, h, buf) = preview_rgb(frame, truth, taxonomy, title, max_range_m).map_err(err)?;
    image::save_buffer(path, &buf, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| err(e.to_string()))
}
