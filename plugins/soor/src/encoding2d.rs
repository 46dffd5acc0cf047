//! 2D SOOR (Song et al. 2020): the same pair words computed from image boxes in pixel
//! space, for the 2D-vs-3D comparison.
//!
//! Our reading, written into `SOOR.md`: an image box (x1, y1, x2, y2) in pixels is
//! normalised by the image width and height to [0, 1] (x right, y down) so thresholds
//! carry across sensors, and given the unit depth extent z in [0, 1]. Then the 3D encoder
//! applies unchanged: the "volume" is the box's fraction of the image area (size classes
//! from class means of that fraction), the x and y bits of V are Song's pixel relations,
//! the z bits are constant, and the distances are image-plane distances (d_max grows to
//! sqrt(d^2 + 1), a monotone change its tuned threshold absorbs). Pair order is by
//! descending image area.

use crate::encoding::SceneObject;

/// An image box as a scene object for the 2D encoding. `xywh` is left, top, width,
/// height in pixels (the `label_dimension` layout); `width` x `height` is the image size.
pub fn image_box_object(class: u16, xywh: [f64; 4], width: f64, height: f64) -> SceneObject {
    let [x, y, w, h] = xywh;
    SceneObject {
        class,
        min: [x / width, y / height, 0.0],
        max: [(x + w) / width, (y + h) / height, 1.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoding::relation_v;

    #[test]
    fn image_boxes_keep_song_pixel_relations() {
        let monitor = image_box_object(38, [100.0, 50.0, 200.0, 100.0], 640.0, 480.0);
        let keyboard = image_box_object(40, [150.0, 200.0, 100.0, 30.0], 640.0, 480.0);
        assert!((monitor.volume_m3() - 200.0 * 100.0 / (640.0 * 480.0)).abs() < 1e-12);
        // keyboard below (larger y) and inside the monitor's columns.
        let v = relation_v(&keyboard, &monitor);
        // Va: x1k>x1m, y1k>y1m, z 0, x2k>x2m? 250<300 no, y2k>y2m yes, z 0.
        // Vb: x1k>x2m no, y1k>y2m yes, z1>z2 no, x2k>x1m yes, y2k>y1m yes, z2>z1 yes.
        assert_eq!(format!("{v:012b}"), "110010010111");
    }
}
