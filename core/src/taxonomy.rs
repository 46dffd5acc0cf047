//! The taxonomy: which object classes exist, which scene classes rooms can have.
//!
//! A class's position in `assets/taxonomy.toml` is its id in every model, so ids are
//! dense indices. The file ships embedded in the binary; a mission may point at another.

use crate::error::CoreError;
use crate::toml_error;
use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// The taxonomy that ships with garvey, `assets/taxonomy.toml`.
pub const EMBEDDED_TAXONOMY: &str = include_str!("../../assets/taxonomy.toml");

/// The 10 classes Frustum PointNets evaluates on SUN RGB-D, in its order: what 3D mAP is
/// averaged over, and the classes with a SUN RGB-D mean size the simulator sizes by.
pub const FRUSTUM_POINTNET_CLASSES: [&str; 10] = [
    "bathtub",
    "bed",
    "bookshelf",
    "chair",
    "desk",
    "dresser",
    "night_stand",
    "sofa",
    "table",
    "toilet",
];

/// Index of an object class in the taxonomy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ObjectClassId(pub u16);

/// Index of a scene class in the taxonomy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SceneClassId(pub u16);

/// What role an object class plays in a room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// Beds, tables, shelves: what defines a room's layout.
    Furniture,
    /// Built in: toilets, sinks, bathtubs.
    Fixture,
    /// Fridges, monitors, printers.
    Appliance,
    /// Small things that vary from room to room.
    Clutter,
    /// The small things a user loses: keys, phone, wallet, remote, glasses, mug.
    Target,
}

/// One object class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectClass {
    /// SUN RGB-D style name, lower snake case.
    pub name: String,
    /// Role in a room.
    pub kind: ObjectKind,
    /// Whether a small target can lie on it.
    #[serde(default)]
    pub support: bool,
    /// The highest a support's top that things lie on stands, metres, where its box can
    /// reach higher: a study carrel's privacy panels make a desk's box 1.1-1.3 m tall, its
    /// work surface is at 0.7-0.8 m. `None`: the top of the box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_max_m: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaxonomyFile {
    version: u32,
    objects: Vec<ObjectClass>,
    scenes: Vec<String>,
}

/// Object and scene classes with name lookup.
#[derive(Debug, Clone, Resource)]
pub struct Taxonomy {
    objects: Vec<ObjectClass>,
    scenes: Vec<String>,
    object_ids: HashMap<String, ObjectClassId>,
    scene_ids: HashMap<String, SceneClassId>,
}

impl Taxonomy {
    /// The taxonomy embedded in the binary.
    pub fn embedded() -> Self {
        Self::from_toml_str(EMBEDDED_TAXONOMY, "assets/taxonomy.toml (embedded)")
            .expect("embedded taxonomy is valid")
    }

    /// Loads a taxonomy file.
    pub fn load(path: &Path) -> Result<Self, CoreError> {
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses a taxonomy from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, CoreError> {
        let file: TaxonomyFile =
            toml::from_str(text).map_err(|e| toml_error::config_error(origin, text, &e))?;
        if file.version != 1 {
            return Err(CoreError::Invalid {
                origin: origin.into(),
                message: format!("unsupported taxonomy version {}", file.version),
            });
        }
        let mut object_ids = HashMap::new();
        for (i, o) in file.objects.iter().enumerate() {
            if object_ids
                .insert(o.name.clone(), ObjectClassId(i as u16))
                .is_some()
            {
                return Err(CoreError::Invalid {
                    origin: origin.into(),
                    message: format!("object class `{}` is listed twice", o.name),
                });
            }
            if let Some(m) = o.surface_max_m
                && !(m.is_finite() && m > 0.0)
            {
                return Err(CoreError::Invalid {
                    origin: origin.into(),
                    message: format!(
                        "object class `{}`: surface_max_m must be a height above the floor in metres, not {m}",
                        o.name
                    ),
                });
            }
        }
        let mut scene_ids = HashMap::new();
        for (i, s) in file.scenes.iter().enumerate() {
            if scene_ids
                .insert(s.clone(), SceneClassId(i as u16))
                .is_some()
            {
                return Err(CoreError::Invalid {
                    origin: origin.into(),
                    message: format!("scene class `{s}` is listed twice"),
                });
            }
        }
        Ok(Self {
            objects: file.objects,
            scenes: file.scenes,
            object_ids,
            scene_ids,
        })
    }

    /// All object classes, in id order.
    pub fn objects(&self) -> &[ObjectClass] {
        &self.objects
    }

    /// All scene class names, in id order.
    pub fn scenes(&self) -> &[String] {
        &self.scenes
    }

    /// Number of object classes.
    pub fn num_objects(&self) -> usize {
        self.objects.len()
    }

    /// Number of scene classes.
    pub fn num_scenes(&self) -> usize {
        self.scenes.len()
    }

    /// The object class with this id.
    pub fn object(&self, id: ObjectClassId) -> &ObjectClass {
        &self.objects[id.0 as usize]
    }

    /// The name of an object class.
    pub fn object_name(&self, id: ObjectClassId) -> &str {
        &self.objects[id.0 as usize].name
    }

    /// The name of a scene class.
    pub fn scene_name(&self, id: SceneClassId) -> &str {
        &self.scenes[id.0 as usize]
    }

    /// Looks up an object class; the error suggests the nearest known name.
    pub fn object_id(&self, name: &str) -> Result<ObjectClassId, CoreError> {
        self.object_ids
            .get(name)
            .copied()
            .ok_or_else(|| CoreError::UnknownClass {
                kind: "object",
                name: name.into(),
                suggestion: closest(name, self.objects.iter().map(|o| o.name.as_str())),
            })
    }

    /// Looks up a scene class; the error suggests the nearest known name.
    pub fn scene_id(&self, name: &str) -> Result<SceneClassId, CoreError> {
        self.scene_ids
            .get(name)
            .copied()
            .ok_or_else(|| CoreError::UnknownClass {
                kind: "scene",
                name: name.into(),
                suggestion: closest(name, self.scenes.iter().map(String::as_str)),
            })
    }

    /// Ids of every object class of a kind.
    pub fn objects_of_kind(&self, kind: ObjectKind) -> impl Iterator<Item = ObjectClassId> + '_ {
        self.objects
            .iter()
            .enumerate()
            .filter(move |(_, o)| o.kind == kind)
            .map(|(i, _)| ObjectClassId(i as u16))
    }
}

/// The candidate closest to `name` by Jaro–Winkler similarity, when reasonably close.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    candidates
        .into_iter()
        .map(|c| (strsim::jaro_winkler(name, c), c))
        .filter(|(s, _)| *s > 0.75)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_taxonomy_has_the_thesis_scenes_and_targets() {
        let t = Taxonomy::embedded();
        assert_eq!(t.num_scenes(), 21);
        assert!(t.num_objects() >= 40);
        for target in ["keys", "phone", "wallet", "remote", "glasses", "mug"] {
            assert_eq!(
                t.object(t.object_id(target).unwrap()).kind,
                ObjectKind::Target
            );
        }
        assert_eq!(
            t.object_name(t.object_id("night_stand").unwrap()),
            "night_stand"
        );
        assert_eq!(
            t.scene_name(t.scene_id("lecture_theatre").unwrap()),
            "lecture_theatre"
        );
    }

    #[test]
    fn unknown_names_suggest_the_nearest() {
        let t = Taxonomy::embedded();
        let err = t.object_id("nightstand").unwrap_err().to_string();
        assert!(err.contains("night_stand"), "{err}");
        assert!(
            t.scene_id("kichen")
                .unwrap_err()
                .to_string()
                .contains("kitchen")
        );
    }

    #[test]
    fn a_surface_height_that_is_no_height_is_refused_naming_the_class() {
        for bad in ["0.0", "-0.5", "nan", "inf"] {
            let text = format!(
                "version = 1\nobjects = [{{ name = \"desk\", kind = \"furniture\", support = true, surface_max_m = {bad} }}]\nscenes = []"
            );
            let err = Taxonomy::from_toml_str(&text, "t.toml")
                .unwrap_err()
                .to_string();
            assert!(err.contains("t.toml") && err.contains("`desk`"), "{err}");
        }
        let desk = Taxonomy::embedded();
        let desk = desk.object(desk.object_id("desk").unwrap());
        assert_eq!(desk.surface_max_m, Some(0.85));
    }

    #[test]
    fn duplicate_classes_are_refused() {
        let text = "version = 1\nobjects = [{ name = \"bed\", kind = \"furniture\" }, { name = \"bed\", kind = \"furniture\" }]\nscenes = []";
        assert!(
            Taxonomy::from_toml_str(text, "t.toml")
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
    }
}
