//! Drawing detections on an image for `garvey perception run`: 2D proposals as
//! rectangles, 3D boxes as their 12 projected edges (edges behind the camera skipped).

use crate::detector::FrameDetections;
use garvey_core::ecs::RgbdFrame;
use glam::Vec3;

/// Class colours, cycled by class id.
const PALETTE: [[u8; 3]; 8] = [
    [230, 25, 75],
    [60, 180, 75],
    [255, 225, 25],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
];

fn put(img: &mut [u8], w: usize, h: usize, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
        let i = (y as usize * w + x as usize) * 3;
        img[i..i + 3].copy_from_slice(&c);
    }
}

/// Draws a line (Bresenham), clipped to the image.
pub fn line(img: &mut [u8], w: usize, h: usize, a: (f32, f32), b: (f32, f32), c: [u8; 3]) {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return;
    }
    let lim = 4.0 * (w + h) as f32;
    let (mut x0, mut y0) = (a.0.clamp(-lim, lim) as i64, a.1.clamp(-lim, lim) as i64);
    let (x1, y1) = (b.0.clamp(-lim, lim) as i64, b.1.clamp(-lim, lim) as i64);
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let mut err = dx + dy;
    loop {
        put(img, w, h, x0, y0, c);
        if x0 == x1 && y0 == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x0 += sx;
        }
        if e2 <= dx {
            err += dx;
            y0 += sy;
        }
    }
}

/// The frame's RGB with proposals (thin rectangles) and projected 3D boxes drawn on it.
pub fn draw_detections(frame: &RgbdFrame, detections: &FrameDetections) -> Vec<u8> {
    let k = frame.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let mut img = frame.rgb.clone();
    for p in &detections.proposals {
        let c = PALETTE[p.class.0 as usize % PALETTE.len()];
        let [x1, y1, x2, y2] = p.bbox;
        let (x2, y2) = (x2 - 1.0, y2 - 1.0);
        for (a, b) in [
            ((x1, y1), (x2, y1)),
            ((x2, y1), (x2, y2)),
            ((x2, y2), (x1, y2)),
            ((x1, y2), (x1, y1)),
        ] {
            line(&mut img, w, h, a, b, c);
        }
    }
    let optical_from_map = frame.frames.map_from_optical().inverse();
    for d in &detections.detections {
        let c = PALETTE[d.class.0 as usize % PALETTE.len()];
        let corners: Vec<Option<(f32, f32)>> = d
            .box_map
            .corners()
            .iter()
            .map(|p| {
                let q: Vec3 = optical_from_map.transform_point(*p);
                (q.z > 0.05).then(|| (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy))
            })
            .collect();
        for (i, j) in [
            (0, 1),
            (1, 2),
            (2, 3),
            (3, 0),
            (4, 5),
            (5, 6),
            (6, 7),
            (7, 4),
            (0, 4),
            (1, 5),
            (2, 6),
            (3, 7),
        ] {
            if let (Some(a), Some(b)) = (corners[i], corners[j]) {
                line(&mut img, w, h, a, b, c);
                // thicker: a second pass one pixel down
                line(&mut img, w, h, (a.0, a.1 + 1.0), (b.0, b.1 + 1.0), c);
            }
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_stay_in_the_image() {
        let mut img = vec![0u8; 10 * 10 * 3];
        line(&mut img, 10, 10, (-5.0, -5.0), (20.0, 20.0), [255, 0, 0]);
        // the diagonal is red
        for i in 0..10 {
            assert_eq!(img[(i * 10 + i) * 3], 255);
        }
        line(&mut img, 10, 10, (f32::NAN, 0.0), (1.0, 1.0), [0, 255, 0]);
    }
}
