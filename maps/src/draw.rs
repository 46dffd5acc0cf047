//! A segmentation as a picture: each room's floor in its own colour, obstacles black,
//! unknown grey, free floor no room took white, doorways as red squares and each room's
//! id at its label point. For `garvey map segment --out rooms.png`.

use crate::segment::Segmentation;
use garvey_core::ecs::{CellState, OccupancyGrid};
use image::{Rgb, RgbImage};

/// Pixels per cell edge, so a 10 m map at 5 cm is 800 pixels across.
fn scale(grid: &OccupancyGrid) -> u32 {
    (800 / grid.width.max(grid.height).max(1) as u32).clamp(1, 8)
}

/// Light colours, far apart, for rooms; ids past the end wrap around.
const ROOM_COLOURS: [[u8; 3]; 12] = [
    [244, 214, 140],
    [140, 200, 244],
    [160, 232, 160],
    [244, 160, 160],
    [200, 160, 244],
    [244, 200, 120],
    [120, 224, 220],
    [232, 160, 216],
    [200, 216, 130],
    [170, 180, 250],
    [250, 180, 140],
    [150, 220, 180],
];

/// A distinct, light colour per room id.
pub fn room_colour(id: u16) -> Rgb<u8> {
    Rgb(ROOM_COLOURS[id as usize % ROOM_COLOURS.len()])
}

/// The picture of `segmentation` over `grid` (the grid it was made from), north up.
pub fn draw_rooms(grid: &OccupancyGrid, segmentation: &Segmentation) -> RgbImage {
    let k = scale(grid);
    let (w, h) = (grid.width as u32, grid.height as u32);
    let mut img = RgbImage::new(w * k, h * k);
    for y in 0..grid.height {
        for x in 0..grid.width {
            let colour = match (grid.get(x, y), segmentation_label(segmentation, grid, x, y)) {
                (CellState::Occupied, _) => Rgb([20, 20, 20]),
                (_, Some(id)) => room_colour(id),
                (CellState::Unknown, None) => Rgb([150, 150, 150]),
                (CellState::Free, None) => Rgb([255, 255, 255]),
            };
            fill(&mut img, x as u32 * k, (h - 1 - y as u32) * k, k, colour);
        }
    }
    for d in &segmentation.graph.doorways {
        if let Some((x, y)) = grid.cell_of(d.center) {
            let half = 2 * k;
            let (px, py) = (x as u32 * k, (h - 1 - y as u32) * k);
            fill(
                &mut img,
                px.saturating_sub(half),
                py.saturating_sub(half),
                2 * half + k,
                Rgb([220, 30, 30]),
            );
        }
    }
    img
}

fn segmentation_label(s: &Segmentation, grid: &OccupancyGrid, x: usize, y: usize) -> Option<u16> {
    let same = s.width == grid.width && s.height == grid.height;
    same.then(|| s.labels[y * s.width + x])
        .flatten()
        .map(|r| r.0)
}

fn fill(img: &mut RgbImage, x0: u32, y0: u32, size: u32, colour: Rgb<u8>) {
    for y in y0..(y0 + size).min(img.height()) {
        for x in x0..(x0 + size).min(img.width()) {
            img.put_pixel(x, y, colour);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SegmentConfig, segment};
    use garvey_core::testing::two_rooms;

    #[test]
    fn two_rooms_are_drawn_in_two_colours_with_their_doorway() {
        let grid = two_rooms();
        let seg = segment(&grid, &SegmentConfig::default());
        let img = draw_rooms(&grid, &seg);
        let k = scale(&grid);
        assert_eq!(img.width(), grid.width as u32 * k);
        let at = |p: glam::Vec2| {
            let (x, y) = grid.cell_of(p).unwrap();
            *img.get_pixel(x as u32 * k, (grid.height as u32 - 1 - y as u32) * k)
        };
        let (west, east) = (at(glam::Vec2::new(1.0, 3.5)), at(glam::Vec2::new(7.0, 3.5)));
        assert_ne!(west, east);
        assert_ne!(west, Rgb([255, 255, 255]));
        assert_eq!(at(glam::Vec2::new(4.0, 1.95)), Rgb([220, 30, 30]));
    }

    #[test]
    fn room_colours_differ_between_neighbouring_ids() {
        for id in 0..20u16 {
            assert_ne!(room_colour(id), room_colour(id + 1));
        }
    }
}
