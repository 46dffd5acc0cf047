//! garvey-dataset: the SUN RGB-D layout, as the Frustum PointNets toolbox exports it,
//! read and written. Independent of the simulator, so the same readers serve garvey's
//! simulated exports and the real SUN RGB-D.
//!
//! One frame id (`%06d`) names one file in each folder:
//! - [`calib`]: `calib/ID.txt`, `Rtilt` and `K` column-major.
//! - [`label`]: `label_dimension/ID.txt`, 2D and 3D boxes (13- and 17-token variants),
//!   with the exact mapping to garvey's [`OrientedBox`](garvey_core::geometry::OrientedBox).
//! - [`depth`]: `depth/ID.txt` coloured points in upright depth coordinates, and the raw
//!   16-bit depth PNG decoder of the real dataset.
//! - `image/ID.jpg` or `.png` (RGB8), `scene/ID.txt` (one scene class name),
//!   `meta/ID.txt` (garvey's extras: building, room, per-label visibility; see [`frame`]),
//!   and `train.txt`/`val.txt`/`test.txt` id lists.
//! - [`classes`]: class names to taxonomy ids, with file:line errors or skip-and-count,
//!   through the SUN RGB-D alias table (`assets/class_aliases.toml`).
//! - [`skips`]: what the lenient readers (evaluation, classification) skipped and where.
//!
//! Every float is written with Rust's shortest round-trip formatting, so calib, labels,
//! depth, scene and meta read back bit-exactly; images are exact when stored as PNG.

pub mod calib;
pub mod classes;
pub mod depth;
pub mod error;
pub mod frame;
pub mod label;
pub mod reader;
pub mod skips;
mod text;
pub mod writer;

pub use calib::Calib;
pub use classes::{ClassAliases, ClassMapper, ClassifiedLabels};
pub use depth::DepthPoint;
pub use error::{DatasetError, Result};
pub use frame::{FrameMeta, FrameRecord, Split, Splits, frame_stem};
pub use label::{NumberedLabel, ObjectLabel};
pub use reader::DatasetReader;
pub use skips::{SkipCount, SkipReport};
pub use writer::{DatasetWriter, ImageEncoding, WriterOptions};

/// The image type frames carry (8-bit RGB).
pub use image::RgbImage;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat3, Vec2, Vec3};

    fn label(name: &str, k: f32, basis: bool) -> ObjectLabel {
        ObjectLabel {
            classname: name.into(),
            bbox_2d: [10.0 + k, 20.5, 100.25 * k, 33.3],
            centroid: Vec3::new(0.1 * k, 2.0 + k / 7.0, -0.55),
            half_extents: Vec3::new(0.3, 0.6 + k / 3.0, 0.4),
            orientation: Vec2::new((k * 0.7).cos(), (k * 0.7).sin()),
            basis: basis.then_some([0.1, 0.2 * k, -0.3, 0.4]),
        }
    }

    fn frame(id: u32, full: bool) -> FrameRecord {
        let n = id as f32;
        FrameRecord {
            id,
            calib: Calib::from_pinhole(
                Mat3::from_rotation_x(0.01 * n),
                529.5,
                529.5,
                365.0 + n / 3.0,
                265.0,
            ),
            labels: (0..(id % 4))
                .map(|k| {
                    label(
                        ["bed", "chair", "night_stand"][k as usize % 3],
                        k as f32 + n,
                        k % 2 == 1,
                    )
                })
                .collect(),
            scene: Some(["bedroom", "office"][id as usize % 2].into()),
            depth: full.then(|| {
                (0..50)
                    .map(|i| DepthPoint {
                        position: Vec3::new(i as f32 / 7.0, 1.0 + n / 11.0, -(i as f32) / 13.0),
                        rgb: Vec3::new(i as f32 / 255.0, 0.5, 1.0),
                    })
                    .collect()
            }),
            image: full.then(|| {
                RgbImage::from_fn(32, 24, |x, y| {
                    image::Rgb([(x * 7) as u8, (y * 10) as u8, ((x ^ y) * 9) as u8])
                })
            }),
            meta: Some(FrameMeta {
                building_seed: Some(u64::from(id) * 1_000_003),
                building_kind: Some("apartment".into()),
                room: Some(id % 5),
                robot_pose: Some([n / 3.0, -n / 7.0, 0.3]),
                pan_tilt_rad: Some([0.1, -0.05]),
                label_visibility: (0..(id % 4)).map(|k| 1.0 / (k as f32 + 1.5)).collect(),
            }),
        }
    }

    fn bits(l: &ObjectLabel) -> Vec<u32> {
        let mut v: Vec<f32> = l.bbox_2d.to_vec();
        v.extend(l.centroid.to_array());
        v.extend(l.half_extents.to_array());
        v.extend(l.orientation.to_array());
        v.extend(l.basis.iter().flatten());
        v.into_iter().map(f32::to_bits).collect()
    }

    #[test]
    fn round_trip_is_lossless_with_png() {
        let dir = tempfile::tempdir().unwrap();
        let w = DatasetWriter::create_with(
            dir.path(),
            WriterOptions {
                image: ImageEncoding::Png,
                overwrite: false,
            },
        )
        .unwrap();
        let frames: Vec<_> = (1..=9).map(|i| frame(i, i % 3 != 0)).collect();
        for f in &frames {
            w.write_frame(f).unwrap();
        }
        let splits = Splits {
            train: vec![1, 2, 3, 4, 5, 6],
            val: vec![7],
            test: vec![8, 9],
        };
        w.write_splits(&splits).unwrap();

        let r = DatasetReader::open(dir.path()).unwrap();
        for s in Split::ALL {
            assert_eq!(r.ids(s).unwrap(), splits.get(s));
        }
        assert_eq!(r.all_ids().unwrap(), (1..=9).collect::<Vec<_>>());
        for f in &frames {
            let back = r.read_frame(f.id).unwrap();
            assert_eq!(&back, f, "frame {}", f.id);
            for (a, b) in back.labels.iter().zip(&f.labels) {
                assert_eq!(bits(a), bits(b));
            }
            assert_eq!(
                back.calib.rtilt.to_cols_array().map(f32::to_bits),
                f.calib.rtilt.to_cols_array().map(f32::to_bits)
            );
            if let (Some(a), Some(b)) = (&back.depth, &f.depth) {
                let flat = |d: &[DepthPoint]| {
                    d.iter()
                        .flat_map(|p| [p.position.to_array(), p.rgb.to_array()].concat())
                        .map(f32::to_bits)
                        .collect::<Vec<_>>()
                };
                assert_eq!(flat(a), flat(b));
            }
        }
        // Both label variants were written (frames with 2+ labels have a 17-token line).
        let text = std::fs::read_to_string(dir.path().join("label_dimension/000003.txt")).unwrap();
        let counts: Vec<usize> = text.lines().map(|l| l.split_whitespace().count()).collect();
        assert_eq!(counts, vec![13, 17, 13]);
        // A labels-only frame has no depth or image.
        assert!(!r.has_depth(3) && r.image_path(3).is_none());
    }

    #[test]
    fn jpeg_images_are_close_not_exact() {
        let dir = tempfile::tempdir().unwrap();
        let w = DatasetWriter::create(dir.path()).unwrap();
        let f = frame(1, true);
        w.write_frame(&f).unwrap();
        let r = DatasetReader::open(dir.path()).unwrap();
        assert!(r.image_path(1).unwrap().ends_with("image/000001.jpg"));
        let img = r.read_image(1).unwrap();
        let orig = f.image.as_ref().unwrap();
        assert_eq!(img.dimensions(), orig.dimensions());
        let mean_abs: f64 = img
            .as_raw()
            .iter()
            .zip(orig.as_raw())
            .map(|(a, b)| (f64::from(*a) - f64::from(*b)).abs())
            .sum::<f64>()
            / img.as_raw().len() as f64;
        assert!(mean_abs < 8.0, "mean abs error {mean_abs}");
        // Everything but the image is still exact.
        let back = r.read_frame(1).unwrap();
        assert_eq!(
            FrameRecord {
                image: None,
                ..back
            },
            FrameRecord { image: None, ..f }
        );
    }

    #[test]
    fn existing_datasets_are_refused_unless_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("notes.md"), "mine").unwrap();
        let w = DatasetWriter::create(dir.path()).unwrap();
        w.write_frame(&frame(5, false)).unwrap();
        let e = DatasetWriter::create(dir.path()).unwrap_err().to_string();
        assert!(e.contains("already holds a dataset"), "{e}");
        let w = DatasetWriter::create_with(
            dir.path(),
            WriterOptions {
                overwrite: true,
                ..Default::default()
            },
        )
        .unwrap();
        w.write_frame(&frame(1, false)).unwrap();
        let r = DatasetReader::open(dir.path()).unwrap();
        assert_eq!(r.all_ids().unwrap(), vec![1], "stale frame 5 removed");
        assert!(
            dir.path().join("notes.md").exists(),
            "other files untouched"
        );
    }

    #[test]
    fn the_writer_refuses_what_it_cannot_store() {
        let dir = tempfile::tempdir().unwrap();
        let w = DatasetWriter::create(dir.path()).unwrap();
        let mut f = frame(3, false);
        f.labels[1].half_extents.y = -1.0;
        assert!(
            w.write_frame(&f)
                .unwrap_err()
                .to_string()
                .starts_with("frame 000003: 'chair' has a negative size")
        );
        let mut f = frame(3, false);
        f.labels[0].centroid.x = f32::NAN;
        assert!(
            w.write_frame(&f)
                .unwrap_err()
                .to_string()
                .contains("non-finite")
        );
        let mut f = frame(3, false);
        f.labels[0].classname = "night stand".into();
        assert!(
            w.write_frame(&f)
                .unwrap_err()
                .to_string()
                .contains("whitespace")
        );
        let mut f = frame(3, false);
        f.meta.as_mut().unwrap().label_visibility.pop();
        assert!(
            w.write_frame(&f)
                .unwrap_err()
                .to_string()
                .contains("visibility")
        );
    }

    /// Issue #23: raw SUN RGB-D names, a malformed 17-token line and NaN depth rows are
    /// aliased, skipped and counted by the lenient reads; nothing stops.
    #[test]
    fn lenient_reads_alias_skip_and_count() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for sub in ["calib", "label", "depth"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        std::fs::write(
            d.join("label/000001.txt"),
            "bed 0 0 1 1 0 2 0 1 1 1 1 0\n\
             nightstand 0 0 1 1 0 2 0 1 1 1 1 0\n\
             door 0 0 1 1 0 2 0 1 1 1 1 0\n\
             dresser_mirror 0 0 1 1 0 2 0 1 1 1 1 0\n\
             chair 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 0.2 x 0.4 0.6 -0.8\n",
        )
        .unwrap();
        std::fs::write(
            d.join("depth/000001.txt"),
            "1 2 3 0 0 0\nNaN NaN NaN 0.5 0.5 0.5\n4 5 6 1 1 1\n",
        )
        .unwrap();
        let r = DatasetReader::open(d).unwrap();
        let t = garvey_core::taxonomy::Taxonomy::embedded();
        let mapper = ClassMapper::new(&t).with_aliases(&ClassAliases::embedded());
        let mut skips = SkipReport::default();
        let labels = r
            .read_classified_labels_lenient(1, &mapper, &mut skips)
            .unwrap();
        let names: Vec<&str> = labels.iter().map(|(c, _)| t.object_name(*c)).collect();
        assert_eq!(names, ["bed", "night_stand", "mirror"]);
        assert_eq!(r.read_depth_lenient(1, &mut skips).unwrap().len(), 2);
        let summary = skips.summary_lines().join("\n");
        assert!(
            summary.contains("'door' 1 (first ") && summary.contains("label/000001.txt:3"),
            "{summary}"
        );
        assert!(
            summary.contains("1 malformed label lines")
                && summary.contains("000001.txt:5: token 14"),
            "{summary}"
        );
        assert!(
            summary.contains("1 depth rows") && summary.contains("depth/000001.txt:2: token 1"),
            "{summary}"
        );
        // The strict reads still stop, naming the file and line.
        let e = r.read_labels(1).unwrap_err().to_string();
        assert!(e.contains("000001.txt:5"), "{e}");
        let e = r.read_depth(1).unwrap_err().to_string();
        assert!(e.contains("000001.txt:2"), "{e}");
    }

    /// Files as the public toolbox writes them for the real SUN RGB-D: `label/` instead
    /// of `label_dimension/`, `%d` 2D boxes and `%f` numbers, `train_data_idx.txt` with
    /// unpadded ids, a root `scenes.txt`, no depth.
    #[test]
    fn reads_real_dataset_style_files() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for sub in ["calib", "label", "image"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        std::fs::write(
            d.join("calib/005051.txt"),
            "0.979589 0.012593 -0.200614 0.012593 0.992231 0.123772 0.200614 -0.123772 0.971820\n\
             529.500000 0.000000 0.000000 0.000000 529.500000 0.000000 365.000000 265.000000 1.000000\n",
        )
        .unwrap();
        std::fs::write(
            d.join("label/005051.txt"),
            "chair 317 226 129 152 0.412890 2.336364 -0.585632 0.274547 0.296254 0.406584 -0.896876 -0.442282\n\
             table 1 197 227 185 -0.941405 2.551227 -0.678811 0.381203 0.591440 0.361834 0.058474 0.998289\r\n",
        )
        .unwrap();
        std::fs::write(d.join("train_data_idx.txt"), "5051\n5052\n").unwrap();
        std::fs::write(d.join("val_data_idx.txt"), "1\n").unwrap();
        std::fs::write(d.join("scenes.txt"), "5051 dining_room\n5052 office\n").unwrap();
        RgbImage::new(4, 3)
            .save(d.join("image/005051.png"))
            .unwrap();

        let r = DatasetReader::open(d).unwrap();
        assert_eq!(r.ids(Split::Train).unwrap(), vec![5051, 5052]);
        assert_eq!(r.ids(Split::Val).unwrap(), vec![1]);
        let c = r.read_calib(5051).unwrap();
        assert_eq!(
            (c.fx(), c.fy(), c.cx(), c.cy()),
            (529.5, 529.5, 365.0, 265.0)
        );
        assert_eq!(
            c.rtilt.x_axis.z, -0.200614,
            "column-major: 3rd number is Rtilt[2,0]"
        );
        let labels = r.read_labels(5051).unwrap();
        assert_eq!(labels.len(), 2);
        assert_eq!(labels[1].classname, "table");
        assert_eq!(labels[1].bbox_2d, [1.0, 197.0, 227.0, 185.0]);
        let b = labels[0].to_oriented_box();
        assert_eq!(b.half_extents, Vec3::new(0.296254, 0.274547, 0.406584));
        assert!((labels[0].heading() - (0.442282f32).atan2(-0.896876)).abs() < 1e-6);
        assert_eq!(r.read_scene(5051).unwrap(), "dining_room");
        let e = r.read_scene(7).unwrap_err().to_string();
        assert!(e.contains("scenes.txt") && e.contains("000007"), "{e}");
        assert_eq!(r.read_image(5051).unwrap().dimensions(), (4, 3));
        let e = r.read_depth(5051).unwrap_err().to_string();
        assert!(e.contains("depth/005051.txt: missing file"), "{e}");
        let e = r.read_calib(5052).unwrap_err().to_string();
        assert!(e.contains("calib/005052.txt: missing file"), "{e}");
        let e = r.ids(Split::Test).unwrap_err().to_string();
        assert!(e.contains("test.txt: missing file"), "{e}");
        let frame = r.read_frame(5051).unwrap();
        assert!(frame.depth.is_none() && frame.meta.is_none() && frame.image.is_some());
        let e = DatasetReader::open(d.join("label"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a SUN RGB-D-layout dataset"), "{e}");
    }
}
