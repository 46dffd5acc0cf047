//! SUN RGB-D-layout frames (as `garvey sim export` writes them, read by `garvey-dataset`)
//! turned into the [`RgbdFrame`]s the pipeline runs on.
//!
//! The frame's "map" is the frame's own upright depth coordinates: the camera sits at the
//! origin with its heading along +y, so `CameraFrames::map_from_upright_depth` is the
//! identity and a box in the map is a box in the label frame. The depth image is rebuilt
//! by projecting each depth point back onto its pixel (the exporter back-projected pixels
//! exactly, so each lands where it came from); pixels without a point are NaN. `K` is
//! 1-based in the files and 0-based in [`CameraIntrinsics`].
//!
//! Labels and depth are read leniently: a class the taxonomy lacks after the alias table,
//! a label line or a depth row (NaN points) that does not parse is left out and counted
//! in a [`SkipReport`], so one bad line of a real dataset does not stop an evaluation.

use crate::error::PerceptionError;
use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
use garvey_core::frames::{CameraFrames, RigidTransform};
use garvey_core::geometry::OrientedBox;
use garvey_dataset::{Calib, ClassMapper, DatasetReader, NumberedLabel, ObjectLabel, SkipReport};
use glam::{Mat3, Quat, Vec3};
use std::path::Path;

/// One evaluation frame: the pipeline's input and the labels.
#[derive(Debug, Clone)]
pub struct LabelledFrame {
    /// Frame id.
    pub id: u32,
    /// The RGB-D frame.
    pub frame: RgbdFrame,
    /// Labels of taxonomy classes (after aliasing): class name, 0-based pixel-edge 2D box
    /// x1 y1 x2 y2, 3D box (upright depth).
    pub labels: Vec<(String, [f32; 4], OrientedBox)>,
    /// Visible fraction of each label, same order, when the dataset's `meta/` has it
    /// (garvey exports do; real SUN RGB-D does not).
    pub visibility: Option<Vec<f32>>,
}

/// CameraFrames whose map is the upright depth frame of a SUN RGB-D calib.
pub fn frames_from_calib(calib: &Calib) -> CameraFrames {
    // map_from_optical = Rtilt * depth_cam_from_optical; camera_link from optical axes.
    let depth_cam_from_optical = Mat3::from_cols(Vec3::X, -Vec3::Z, Vec3::Y);
    let optical_from_link = Mat3::from_cols(Vec3::Z, -Vec3::X, -Vec3::Y);
    let map_from_link = calib.rtilt * depth_cam_from_optical * optical_from_link;
    let link = RigidTransform::new(Quat::from_mat3(&map_from_link).normalize(), Vec3::ZERO);
    CameraFrames::from_camera_link(RigidTransform::IDENTITY, link)
}

/// The label's 2D box as 0-based pixel edges (the file's is 1-based `x y w h`).
pub fn label_box_2d(l: &ObjectLabel) -> [f32; 4] {
    let [x, y, w, h] = l.bbox_2d;
    [x - 1.0, y - 1.0, x - 1.0 + w, y - 1.0 + h]
}

/// Reads frame `id` from a dataset into a pipeline frame; what it leaves out is counted
/// in `skips`.
pub fn read_labelled_frame(
    reader: &DatasetReader,
    id: u32,
    mapper: &ClassMapper<'_>,
    skips: &mut SkipReport,
) -> Result<LabelledFrame, PerceptionError> {
    let ds = |e: garvey_dataset::DatasetError| PerceptionError::Config {
        origin: reader.root().display().to_string(),
        message: e.to_string(),
    };
    let calib = reader.read_calib(id).map_err(ds)?;
    let image = reader.read_image(id).map_err(ds)?;
    let points = reader.read_depth_lenient(id, skips).map_err(ds)?;
    let numbered = reader.read_labels_lenient(id, skips).map_err(ds)?;
    // One visible fraction per label line: usable only when every line parsed.
    let visibility = reader
        .read_meta(id)
        .map_err(ds)?
        .map(|m| m.label_visibility)
        .filter(|v| v.len() == numbered.len());
    let (labels, visibility) =
        known_labels(numbered, visibility, &reader.label_path(id), mapper, skips);
    let (w, h) = image.dimensions();
    let intrinsics = CameraIntrinsics {
        fx: calib.fx(),
        fy: calib.fy(),
        cx: calib.cx() - 1.0,
        cy: calib.cy() - 1.0,
        width: w,
        height: h,
    };
    let mut depth = vec![f32::NAN; (w * h) as usize];
    for p in &points {
        let (uv, d) = calib.project_upright_depth(p.position);
        let (u, v) = ((uv.x - 1.0).round(), (uv.y - 1.0).round());
        if d > 0.0 && u >= 0.0 && v >= 0.0 && (u as u32) < w && (v as u32) < h {
            depth[v as usize * w as usize + u as usize] = d;
        }
    }
    Ok(LabelledFrame {
        id,
        frame: RgbdFrame {
            stamp_s: id as f64,
            intrinsics,
            frames: frames_from_calib(&calib),
            rgb: image.into_raw(),
            depth_m: depth,
        },
        labels: labels
            .iter()
            .map(|(name, l)| (name.clone(), label_box_2d(l), l.to_oriented_box()))
            .collect(),
        visibility,
    })
}

/// The labels of taxonomy classes, named as the taxonomy names them, with their visible
/// fractions kept in step; labels of other classes are counted in `skips`.
fn known_labels(
    numbered: Vec<NumberedLabel>,
    visibility: Option<Vec<f32>>,
    path: &Path,
    mapper: &ClassMapper<'_>,
    skips: &mut SkipReport,
) -> (Vec<(String, ObjectLabel)>, Option<Vec<f32>>) {
    let mut labels = Vec::with_capacity(numbered.len());
    let mut visible = Vec::with_capacity(numbered.len());
    for (k, n) in numbered.into_iter().enumerate() {
        if let Some(class) = mapper.class_or_skip(path, &n, skips) {
            labels.push((mapper.taxonomy().object_name(class).to_string(), n.label));
            visible.extend(visibility.as_ref().map(|v| v[k]));
        }
    }
    (labels, visibility.map(|_| visible))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frustum::FrustumCamera;

    #[test]
    fn calib_frames_put_the_map_in_upright_depth() {
        let rtilt = Mat3::from_rotation_x(-0.2);
        let calib = Calib::from_pinhole(rtilt, 200.0, 200.0, 161.0, 121.0);
        let f = frames_from_calib(&calib);
        assert!(f.map_from_upright_depth().translation.length() < 1e-6);
        assert!(f.map_from_upright_depth().yaw().abs() < 1e-5);
        // A pixel back-projected by the dataset's calib and by the frustum camera agree.
        let k = CameraIntrinsics {
            fx: 200.0,
            fy: 200.0,
            cx: 160.0,
            cy: 120.0,
            width: 320,
            height: 240,
        };
        let cam = FrustumCamera::new(k, &f);
        let ours = cam.back_project(30.0, 200.0, 2.5);
        let theirs = calib.back_project(31.0, 201.0, 2.5);
        let theirs_cam = garvey_core::frames::upright_depth_to_upright_camera(theirs);
        assert!(ours.distance(theirs_cam) < 1e-4, "{ours} vs {theirs_cam}");
    }
}
