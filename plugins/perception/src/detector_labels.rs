//! What a 2D detector's output labels mean, by its sidecar's `[model] kind`:
//!
//! - `faster_rcnn`, garvey's own detector (training/detector2d): every sidecar class is a
//!   taxonomy class, label `label_offset + i` (default 1, torchvision's background 0) is
//!   `classes[i]`, and a class the taxonomy lacks is refused at load.
//! - `torchvision_coco`, a COCO-trained torchvision export (training/coco): `classes` are
//!   torchvision's 91 COCO category names in label order (label_offset default 0), and
//!   `[config.taxonomy]` says which of them become which taxonomy class
//!   (`"dining table" = "table"`). The other COCO classes (person, car, ...) are dropped,
//!   so a user's COCO model feeds the same frustums and Frustum PointNet as garvey's own.
//!   A mapping from a name that is not one of the classes, or to a name that is not a
//!   taxonomy class, is refused at load naming both: a typo there would silently drop a
//!   class on the robot.
//!
//! Pure: a sidecar and the taxonomy in, a [`LabelMap`] out.

use crate::error::PerceptionError;
use garvey_core::taxonomy::{ObjectClassId, Taxonomy};
use garvey_onnx::ModelSidecar;
use std::path::Path;

/// The `[model] kind` of garvey's own 2D detector.
pub const GARVEY_KIND: &str = "faster_rcnn";
/// The `[model] kind` of a torchvision COCO export (training/coco/export_torchvision.py).
pub const COCO_KIND: &str = "torchvision_coco";

/// The taxonomy class of each label a 2D detector outputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelMap {
    /// The label of `classes[0]`.
    label_offset: i64,
    /// Per sidecar class, in order: its taxonomy class, `None` when dropped.
    classes: Vec<Option<ObjectClassId>>,
}

impl LabelMap {
    /// The map a detector sidecar describes; `path` (the model) names it in errors.
    pub fn from_sidecar(
        sidecar: &ModelSidecar,
        path: &Path,
        taxonomy: &Taxonomy,
    ) -> Result<Self, PerceptionError> {
        match sidecar.model.kind.as_str() {
            GARVEY_KIND => garvey_map(sidecar, path, taxonomy),
            COCO_KIND => coco_map(sidecar, path, taxonomy),
            other => Err(error(
                path,
                format!(
                    "sidecar [model] kind `{other}` is not a 2D detector garvey can run: \
                     expected `{GARVEY_KIND}` (garvey's own, training/detector2d) or \
                     `{COCO_KIND}` (a torchvision COCO export, training/coco/export_torchvision.py)"
                ),
            )),
        }
    }

    /// The taxonomy class of an output label; `None` for background, a dropped class or a
    /// label past the class list.
    pub fn class_of(&self, label: i64) -> Option<ObjectClassId> {
        let i = usize::try_from(label.checked_sub(self.label_offset)?).ok()?;
        self.classes.get(i).copied().flatten()
    }

    /// The taxonomy classes some label maps to, in label order, without repeats.
    pub fn mapped_classes(&self) -> Vec<ObjectClassId> {
        let mut out: Vec<ObjectClassId> = Vec::new();
        for c in self.classes.iter().flatten() {
            if !out.contains(c) {
                out.push(*c);
            }
        }
        out
    }
}

fn error(path: &Path, message: impl Into<String>) -> PerceptionError {
    PerceptionError::Model {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn label_offset(sidecar: &ModelSidecar, default: i64) -> i64 {
    crate::pipeline::config_f64(sidecar, "label_offset").map_or(default, |v| v as i64)
}

/// garvey's own: every class is a taxonomy class.
fn garvey_map(
    sidecar: &ModelSidecar,
    path: &Path,
    taxonomy: &Taxonomy,
) -> Result<LabelMap, PerceptionError> {
    let classes = sidecar
        .classes
        .iter()
        .map(|c| {
            taxonomy
                .object_id(c)
                .map(Some)
                .map_err(|e| error(path, format!("sidecar class list: {e}")))
        })
        .collect::<Result<_, _>>()?;
    Ok(LabelMap {
        label_offset: label_offset(sidecar, 1),
        classes,
    })
}

/// A COCO export: the classes `[config.taxonomy]` maps, the rest dropped.
fn coco_map(
    sidecar: &ModelSidecar,
    path: &Path,
    taxonomy: &Taxonomy,
) -> Result<LabelMap, PerceptionError> {
    let table = sidecar
        .config
        .get("taxonomy")
        .and_then(|v| v.as_table())
        .filter(|t| !t.is_empty())
        .ok_or_else(|| {
            error(
                path,
                format!(
                    "sidecar [config.taxonomy] is missing or empty: a `{COCO_KIND}` detector \
                     needs it to say which COCO classes are which taxonomy classes \
                     (e.g. \"dining table\" = \"table\")"
                ),
            )
        })?;
    let mut classes = vec![None; sidecar.classes.len()];
    for (coco, value) in table {
        let name = value.as_str().ok_or_else(|| {
            error(
                path,
                format!("sidecar [config.taxonomy] `{coco}`: expected a taxonomy class name, got {value}"),
            )
        })?;
        let id = taxonomy.object_id(name).map_err(|e| {
            error(
                path,
                format!("sidecar [config.taxonomy] maps COCO class `{coco}` to `{name}`: {e}"),
            )
        })?;
        let mut found = false;
        for (slot, _) in classes
            .iter_mut()
            .zip(&sidecar.classes)
            .filter(|(_, c)| *c == coco)
        {
            *slot = Some(id);
            found = true;
        }
        if !found {
            return Err(error(
                path,
                format!(
                    "sidecar [config.taxonomy] maps `{coco}`, which is not one of the sidecar's \
                     {} classes (torchvision's COCO names, e.g. `dining table`, `cell phone`)",
                    sidecar.classes.len()
                ),
            ));
        }
    }
    Ok(LabelMap {
        label_offset: label_offset(sidecar, 0),
        classes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sidecar(kind: &str, classes: &str, config: &str) -> ModelSidecar {
        let text = format!(
            "format = 1\nclasses = {classes}\n[model]\nname = 't'\nkind = '{kind}'\n\
             [[inputs]]\nname = 'image'\ndtype = 'float32'\nshape = [3, 4, 4]\n\
             [[outputs]]\nname = 'scores'\ndtype = 'float32'\nshape = ['n']\n\
             [config]\n{config}\n[training]\ndescription = 't'\n"
        );
        ModelSidecar::parse(&text, Path::new("det.toml")).unwrap()
    }

    fn load(s: &ModelSidecar) -> Result<LabelMap, String> {
        LabelMap::from_sidecar(s, Path::new("det.onnx"), &Taxonomy::embedded())
            .map_err(|e| e.to_string())
    }

    const COCO: &str = "['__background__', 'person', 'couch', 'N/A', 'dining table', 'cup']";
    const MAP: &str = "[config.taxonomy]\ncouch = 'sofa'\n'dining table' = 'table'\ncup = 'mug'";

    #[test]
    fn garvey_labels_are_offset_by_the_background() {
        let t = Taxonomy::embedded();
        let m = load(&sidecar(GARVEY_KIND, "['chair', 'sofa']", "")).unwrap();
        assert_eq!(m.class_of(0), None);
        assert_eq!(m.class_of(1), Some(t.object_id("chair").unwrap()));
        assert_eq!(m.class_of(2), Some(t.object_id("sofa").unwrap()));
        assert_eq!(m.class_of(3), None);
        assert_eq!(m.class_of(-5), None);
        assert_eq!(m.class_of(i64::MIN), None);
        let err = load(&sidecar(GARVEY_KIND, "['chair', 'person']", "")).unwrap_err();
        assert!(err.contains("det.onnx") && err.contains("person"), "{err}");
    }

    #[test]
    fn coco_labels_index_the_class_list_and_unmapped_ones_are_dropped() {
        let t = Taxonomy::embedded();
        let m = load(&sidecar(COCO_KIND, COCO, MAP)).unwrap();
        let id = |n| Some(t.object_id(n).unwrap());
        assert_eq!(m.class_of(0), None, "background");
        assert_eq!(m.class_of(1), None, "person is not mapped");
        assert_eq!(m.class_of(2), id("sofa"));
        assert_eq!(m.class_of(3), None, "N/A");
        assert_eq!(m.class_of(4), id("table"));
        assert_eq!(m.class_of(5), id("mug"));
        assert_eq!(m.class_of(6), None, "past the list");
        assert_eq!(
            m.mapped_classes(),
            [id("sofa"), id("table"), id("mug")].map(Option::unwrap)
        );
    }

    #[test]
    fn a_mapping_to_a_class_outside_the_taxonomy_is_refused_naming_it() {
        let bad = MAP.replace("'mug'", "'coffee_cup'");
        let err = load(&sidecar(COCO_KIND, COCO, &bad)).unwrap_err();
        assert!(err.contains("det.onnx"), "{err}");
        assert!(err.contains("`cup` to `coffee_cup`"), "{err}");
    }

    #[test]
    fn a_mapping_from_a_name_outside_the_classes_is_refused_naming_it() {
        let bad = format!("{MAP}\n'sofa bed' = 'sofa'");
        let err = load(&sidecar(COCO_KIND, COCO, &bad)).unwrap_err();
        assert!(
            err.contains("maps `sofa bed`, which is not one of"),
            "{err}"
        );
        let not_a_name = format!("{MAP}\nperson = 3");
        let err = load(&sidecar(COCO_KIND, COCO, &not_a_name)).unwrap_err();
        assert!(
            err.contains("`person`: expected a taxonomy class name"),
            "{err}"
        );
    }

    #[test]
    fn a_coco_export_without_a_mapping_or_of_another_kind_is_refused() {
        let err = load(&sidecar(COCO_KIND, COCO, "")).unwrap_err();
        assert!(err.contains("[config.taxonomy] is missing"), "{err}");
        let err = load(&sidecar("yolo", COCO, MAP)).unwrap_err();
        assert!(err.contains("kind `yolo`"), "{err}");
        assert!(
            err.contains(COCO_KIND) && err.contains(GARVEY_KIND),
            "{err}"
        );
    }
}
