//! Scenes with their labels: from `label_dimension/` files (SUN RGB-D layout, 13- and
//! 17-token lines, read with `garvey-dataset`), or straight from boxes (the simulator's
//! ground truth, a detector's output).
//!
//! The encoding frame of a label file is the file's own upright depth frame (x right,
//! y forward, z up), as SUN RGB-D and garvey's exports write it.

use crate::encoding::SceneObject;
use crate::encoding2d::image_box_object;
use crate::error::SoorError;
use garvey_core::taxonomy::{SceneClassId, Taxonomy};
use garvey_dataset::label::{ObjectLabel, parse_labels_lenient, parse_labels_numbered};
use garvey_dataset::{ClassMapper, DatasetReader, SkipReport, Split};
use std::collections::BTreeMap;
use std::path::Path;

/// One labelled scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Where it came from, e.g. `data/soor/label_dimension/000123.txt`.
    pub source: String,
    /// Objects in the encoding frame (3D).
    pub objects: Vec<SceneObject>,
    /// The same objects' image boxes for 2D SOOR (empty when unknown).
    pub image_objects: Vec<SceneObject>,
    /// The scene class, when labelled.
    pub label: Option<SceneClassId>,
    /// The building it was taken in (simulator exports), for split checks.
    pub building: Option<u64>,
}

/// The encoder's object for one label: the label's gravity-aligned box as its extent in
/// upright depth coordinates. f32 numbers from the file are widened to f64 exactly.
pub fn object_from_label(class: u16, l: &ObjectLabel) -> SceneObject {
    let c = l.centroid.to_array().map(f64::from);
    // The file's c2 is the half length along (ox, oy), c1 the half width across it.
    let half = [
        f64::from(l.half_extents.y),
        f64::from(l.half_extents.x),
        f64::from(l.half_extents.z),
    ];
    let dir = l.orientation.to_array().map(f64::from);
    SceneObject::from_oriented(class, c, half, dir)
}

/// The 2D object of a label, with the image size in pixels.
pub fn image_object_from_label(
    class: u16,
    l: &ObjectLabel,
    width: f64,
    height: f64,
) -> SceneObject {
    image_box_object(class, l.bbox_2d.map(f64::from), width, height)
}

/// The objects of one label file, and the class names skipped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelFileObjects {
    /// Objects in file order (with their 2D boxes alongside).
    pub objects: Vec<SceneObject>,
    /// The original labels, same order.
    pub labels: Vec<ObjectLabel>,
    /// Unknown class names skipped, with counts.
    pub skipped: BTreeMap<String, usize>,
}

/// Reads one label file. Unknown class names fail with file and line unless
/// `skip_unknown`; non-finite or negative sizes fail with file and line.
pub fn read_label_file(
    path: &Path,
    taxonomy: &Taxonomy,
    skip_unknown: bool,
) -> Result<LabelFileObjects, SoorError> {
    let text = std::fs::read_to_string(path).map_err(|e| SoorError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let numbered = parse_labels_numbered(&text, path)?;
    let classified = ClassMapper::new(taxonomy)
        .skip_unknown(skip_unknown)
        .classify(path, numbered)?;
    let mut out = LabelFileObjects {
        skipped: classified.skipped,
        ..Default::default()
    };
    for (id, label) in classified.objects {
        out.objects.push(object_from_label(id.0, &label));
        out.labels.push(label);
    }
    Ok(out)
}

/// Reads one label file for classification: lines that do not parse and classes
/// `mapper` does not know (after its aliases) are left out and counted in `skips`; only
/// an unreadable file is an error.
pub fn read_label_file_lenient(
    path: &Path,
    mapper: &ClassMapper<'_>,
    skips: &mut SkipReport,
) -> Result<LabelFileObjects, SoorError> {
    let text = std::fs::read_to_string(path).map_err(|e| SoorError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let mut file_skips = SkipReport::default();
    let numbered = parse_labels_lenient(&text, path, &mut file_skips);
    let mut out = LabelFileObjects::default();
    for (id, label) in mapper.classify_lenient(path, numbered, &mut file_skips) {
        out.objects.push(object_from_label(id.0, &label));
        out.labels.push(label);
    }
    out.skipped = file_skips
        .unknown_classes
        .iter()
        .map(|(name, c)| (name.clone(), c.count))
        .collect();
    skips.merge(&file_skips);
    Ok(out)
}

/// What to read from a dataset folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DatasetQuery {
    /// One split, or every frame.
    pub split: Option<Split>,
    /// Keep only this many frames (0 = all), in id order.
    pub limit: usize,
}

/// Scenes of a SUN RGB-D-layout folder. Label lines that do not parse and classes
/// `mapper` does not know are skipped, and counted in the report returned.
pub fn read_dataset(
    dir: &Path,
    query: DatasetQuery,
    mapper: &ClassMapper<'_>,
    taxonomy: &Taxonomy,
) -> Result<(Vec<Scene>, SkipReport), SoorError> {
    let reader = DatasetReader::open(dir)?;
    let mut ids = match query.split {
        Some(s) => reader.ids(s)?,
        None => reader.all_ids()?,
    };
    if query.limit > 0 {
        ids.truncate(query.limit);
    }
    let mut skips = SkipReport::default();
    let mut scenes = Vec::with_capacity(ids.len());
    for id in ids {
        let path = reader.label_path(id);
        let objects = reader.read_classified_labels_lenient(id, mapper, &mut skips)?;
        let calib = reader.read_calib(id)?;
        // The principal point of garvey's exports is the image centre; for the real
        // SUN RGB-D it is close to it, which is all the 2D normalisation needs.
        let (width, height) = (
            f64::from(calib.cx()) * 2.0 + 1.0,
            f64::from(calib.cy()) * 2.0 + 1.0,
        );
        let scene_name = reader.read_scene(id)?;
        // The real dataset labels scenes the taxonomy lacks (furniture_store, idk):
        // such a frame has no class to score, so it is left out and counted.
        let Ok(label) = taxonomy.scene_id(&scene_name) else {
            skips.unknown_scene(&scene_name, || {
                format!("{}: scene of frame {id}", dir.display())
            });
            continue;
        };
        let meta = reader.read_meta(id)?;
        scenes.push(Scene {
            source: path.display().to_string(),
            objects: objects
                .iter()
                .map(|(c, l)| object_from_label(c.0, l))
                .collect(),
            image_objects: objects
                .iter()
                .map(|(c, l)| image_object_from_label(c.0, l, width, height))
                .collect(),
            label: Some(label),
            building: meta.and_then(|m| m.building_seed),
        });
    }
    Ok((scenes, skips))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_files_become_objects_and_bad_lines_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let t = Taxonomy::embedded();
        let p = dir.path().join("000001.txt");
        std::fs::write(
            &p,
            "bed 10 20 100 50 0 2 -0.5 1 0.5 0.25 0 1\nchair 0 0 5 5 1 1 0 0.25 0.25 0.5 1 0 0 0 1 0\n",
        )
        .unwrap();
        let r = read_label_file(&p, &t, false).unwrap();
        assert_eq!(r.objects.len(), 2);
        // bed: half length c2 = 0.5 along (0, 1) = y, half width c1 = 1 along x.
        assert_eq!(r.objects[0].min, [-1.0, 1.5, -0.75]);
        assert_eq!(r.objects[0].max, [1.0, 2.5, -0.25]);
        assert_eq!(r.objects[0].class, t.object_id("bed").unwrap().0);

        std::fs::write(
            &p,
            "bed 0 0 1 1 0 2 0 1 1 1 1 0\nspaceship 0 0 1 1 0 2 0 1 1 1 1 0\n",
        )
        .unwrap();
        let e = read_label_file(&p, &t, false).unwrap_err().to_string();
        assert!(
            e.contains("000001.txt") && e.contains(":2") && e.contains("spaceship"),
            "{e}"
        );
        let r = read_label_file(&p, &t, true).unwrap();
        assert_eq!((r.objects.len(), r.skipped["spaceship"]), (1, 1));

        std::fs::write(
            &p,
            "bed 0 0 1 1 0 2 0 1 1 1 1 0\nbed 0 0 1 1 0 2 0 1 -1 1 1 0\n",
        )
        .unwrap();
        let e = read_label_file(&p, &t, false).unwrap_err().to_string();
        assert!(e.contains("000001.txt:2") && e.contains("negative"), "{e}");
        std::fs::write(&p, "bed 0 0 1 1 0 2 nan 1 1 1 1 0\n").unwrap();
        let e = read_label_file(&p, &t, false).unwrap_err().to_string();
        assert!(e.contains("000001.txt:1"), "{e}");
    }

    #[test]
    fn lenient_label_files_alias_skip_and_count() {
        let dir = tempfile::tempdir().unwrap();
        let t = Taxonomy::embedded();
        let p = dir.path().join("000001.txt");
        std::fs::write(
            &p,
            "bed 0 0 1 1 0 2 0 1 1 1 1 0\ndoor 0 0 1 1 0 2 0 1 1 1 1 0\n\
             dresser_mirror 0 0 1 1 0 2 0 1 1 1 1 0\nchair 0 0 1 1 0 2 nan 1 1 1 1 0\n",
        )
        .unwrap();
        let mapper = ClassMapper::new(&t).with_aliases(&garvey_dataset::ClassAliases::embedded());
        let mut skips = SkipReport::default();
        let r = read_label_file_lenient(&p, &mapper, &mut skips).unwrap();
        assert_eq!(r.objects.len(), 2);
        assert_eq!(r.objects[1].class, t.object_id("mirror").unwrap().0);
        assert_eq!(r.skipped["door"], 1);
        assert_eq!(skips.malformed_labels.count, 1);
        assert!(skips.malformed_labels.first.contains("000001.txt:4"));
    }

    #[test]
    fn a_frame_of_a_scene_the_taxonomy_lacks_is_left_out_and_counted() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        for sub in ["calib", "label_dimension", "scene"] {
            std::fs::create_dir(root.join(sub)).unwrap();
        }
        let calib = "1 0 0 0 1 0 0 0 1\n529.5 0 0 0 529.5 0 365 265 1\n";
        for (id, scene) in [(1, "bedroom"), (2, "furniture_store")] {
            std::fs::write(root.join(format!("calib/{id:06}.txt")), calib).unwrap();
            std::fs::write(
                root.join(format!("label_dimension/{id:06}.txt")),
                "bed 10 20 100 50 0 2 -0.5 1 0.5 0.25 0 1\n",
            )
            .unwrap();
            std::fs::write(root.join(format!("scene/{id:06}.txt")), scene).unwrap();
        }
        std::fs::write(root.join("train_data_idx.txt"), "1\n2\n").unwrap();
        let t = Taxonomy::embedded();
        let query = DatasetQuery {
            split: Some(Split::Train),
            limit: 0,
        };
        let (scenes, skips) = read_dataset(root, query, &ClassMapper::new(&t), &t).unwrap();
        assert_eq!(scenes.len(), 1);
        assert_eq!(scenes[0].label, Some(t.scene_id("bedroom").unwrap()));
        let store = &skips.unknown_scenes["furniture_store"];
        assert_eq!(store.count, 1);
        assert!(store.first.ends_with("scene of frame 2"), "{}", store.first);
    }
}
