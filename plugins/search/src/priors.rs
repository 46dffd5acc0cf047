//! Scene-conditioned target priors, learned by counting over generated training worlds:
//! the asset's tables, loading, per-mission overrides and validation.
//!
//! For one target class (keys, phone, ...) and every scene class `c`:
//! - `in_room[c]` = P(a room of class c holds the target), counted as
//!   rooms-with-target / rooms, with add-α smoothing towards the overall rate;
//! - `scene_given_target[c]` = P(the target's room is of class c), which sums to one;
//! - `support[c][k]` = P(the target lies on support class k | it is in a room of class c),
//!   where `k` is a support class of the taxonomy or [`FLOOR`] (anything that is not a
//!   support surface); each row sums to one. Rows back off to the global support
//!   distribution so a scene class seen rarely in training still gets sane numbers.
//!
//! Counting is a plain function over the simulator's worlds (`garvey_eval::prior_learning`,
//! which needs the simulator and so lives outside this crate); the numbers are never copied
//! from the generator's placement table. The asset file (`assets/priors.toml`) keeps the
//! counts and the provenance (seeds, worlds, date, generator version) beside the
//! probabilities, so a reader can re-derive them.

use garvey_core::taxonomy::{ObjectClassId, SceneClassId, Taxonomy};
use garvey_core::toml_error::config_error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The pseudo support class for a target that lies on nothing the taxonomy calls a support.
pub const FLOOR: &str = "floor";

/// Tolerance when checking that a distribution sums to one.
pub const SUM_TOLERANCE: f32 = 1e-3;

/// Errors from loading, overriding or validating priors.
#[derive(Debug, thiserror::Error)]
pub enum PriorsError {
    /// The file could not be read or parsed (line and column are in the message).
    #[error(transparent)]
    Config(#[from] garvey_core::CoreError),
    /// A distribution does not sum to one.
    #[error("{origin}: {field} sums to {sum:.4}, but must sum to 1 (within {SUM_TOLERANCE})")]
    NotNormalised {
        /// The file or mission the numbers came from.
        origin: String,
        /// The table, e.g. `targets.keys.support.kitchen`.
        field: String,
        /// What it sums to.
        sum: f32,
    },
    /// A probability is outside 0..1 or not finite.
    #[error("{origin}: {field} = {value} is not a probability in 0..1")]
    OutOfRange {
        /// Source.
        origin: String,
        /// The entry.
        field: String,
        /// Its value.
        value: f32,
    },
    /// A scene or support class name the taxonomy does not know.
    #[error("{origin}: {field}: {message}")]
    UnknownName {
        /// Source.
        origin: String,
        /// The entry.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The file has no priors for the requested target.
    #[error("{origin}: no priors for target `{target}` (the file has: {known})")]
    MissingTarget {
        /// Source.
        origin: String,
        /// The target asked for.
        target: String,
        /// Targets present, comma separated.
        known: String,
    },
}

/// Raw counts for one target over a set of worlds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorCounts {
    /// Rooms of each scene class.
    pub rooms: BTreeMap<String, u32>,
    /// Rooms of each scene class that hold at least one target.
    pub rooms_with_target: BTreeMap<String, u32>,
    /// Targets per scene class and support class.
    pub support: BTreeMap<String, BTreeMap<String, u32>>,
}

/// Priors for one target, as stored in the asset (names, not ids).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetPriorsTable {
    /// P(a room of class c holds the target), per scene class name.
    pub in_room: BTreeMap<String, f32>,
    /// P(the target's room is of class c); sums to one.
    pub scene_given_target: BTreeMap<String, f32>,
    /// P(on support class k | scene class c); every row sums to one.
    pub support: BTreeMap<String, BTreeMap<String, f32>>,
    /// The counts the numbers came from (absent for hand-written priors).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counts: Option<PriorCounts>,
}

/// Where the numbers came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Provenance {
    /// The program and version that wrote the file.
    pub generator: String,
    /// The world generator's version.
    pub world_generator: String,
    /// The split the worlds came from ("train").
    pub split: String,
    /// Building kinds counted.
    pub buildings: Vec<String>,
    /// First and last seed of each building kind, inclusive.
    pub seed_ranges: Vec<[u64; 2]>,
    /// Worlds counted.
    pub worlds: u32,
    /// Smoothing pseudo-count weight.
    pub alpha: f32,
    /// UTC date of the run, YYYY-MM-DD.
    pub date: String,
    /// The command that reproduces the file.
    pub command: String,
}

/// The whole priors asset: provenance and one table per target class.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorsFile {
    /// Where the numbers came from.
    pub provenance: Provenance,
    /// Per target class name.
    pub targets: BTreeMap<String, TargetPriorsTable>,
}

/// The priors asset shipped with garvey.
pub const EMBEDDED_PRIORS: &str = include_str!("../../../assets/priors.toml");

impl PriorsFile {
    /// Parses a priors file; errors carry line and column.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, PriorsError> {
        toml::from_str(text).map_err(|e| PriorsError::Config(config_error(origin, text, &e)))
    }

    /// Reads a priors file.
    pub fn load(path: &Path) -> Result<Self, PriorsError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| PriorsError::Config(garvey_core::CoreError::io(path, e)))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The embedded asset.
    pub fn embedded() -> Result<Self, PriorsError> {
        Self::from_toml_str(EMBEDDED_PRIORS, "assets/priors.toml (embedded)")
    }

    /// Serialises to TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("priors serialise")
    }

    /// The table for `target`, or an error listing the targets present.
    pub fn target(&self, target: &str, origin: &str) -> Result<&TargetPriorsTable, PriorsError> {
        self.targets
            .get(target)
            .ok_or_else(|| PriorsError::MissingTarget {
                origin: origin.into(),
                target: target.into(),
                known: self.targets.keys().cloned().collect::<Vec<_>>().join(", "),
            })
    }
}

/// A partial override of one target's priors (from a mission's planner settings).
/// Entries given replace the asset's; the result must still validate.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PriorsOverride {
    /// Replaces entries of `in_room`.
    pub in_room: BTreeMap<String, f32>,
    /// Replaces entries of `scene_given_target` (give the whole row: it must sum to one).
    pub scene_given_target: BTreeMap<String, f32>,
    /// Replaces whole rows of `support` (each must sum to one).
    pub support: BTreeMap<String, BTreeMap<String, f32>>,
}

impl TargetPriorsTable {
    /// Applies an override: single entries for `in_room`, whole rows otherwise.
    pub fn apply(&mut self, o: &PriorsOverride) {
        for (k, v) in &o.in_room {
            self.in_room.insert(k.clone(), *v);
        }
        if !o.scene_given_target.is_empty() {
            self.scene_given_target = o.scene_given_target.clone();
        }
        for (k, row) in &o.support {
            self.support.insert(k.clone(), row.clone());
        }
    }

    /// Checks names against the taxonomy, ranges and sums, and resolves names to ids.
    pub fn resolve(
        &self,
        taxonomy: &Taxonomy,
        target: &str,
        origin: &str,
    ) -> Result<ScenePriors, PriorsError> {
        let field = |rest: &str| format!("targets.{target}.{rest}");
        let prob = |f: String, v: f32| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(PriorsError::OutOfRange {
                    origin: origin.into(),
                    field: f,
                    value: v,
                })
            }
        };
        let scene = |f: String, name: &str| {
            taxonomy
                .scene_id(name)
                .map_err(|e| PriorsError::UnknownName {
                    origin: origin.into(),
                    field: f,
                    message: e.to_string(),
                })
        };
        let n = taxonomy.num_scenes();
        let mut in_room = vec![0.0; n];
        for (k, v) in &self.in_room {
            let id = scene(field(&format!("in_room.{k}")), k)?;
            in_room[id.0 as usize] = prob(field(&format!("in_room.{k}")), *v)?;
        }
        let mut scene_given_target = vec![0.0; n];
        for (k, v) in &self.scene_given_target {
            let id = scene(field(&format!("scene_given_target.{k}")), k)?;
            scene_given_target[id.0 as usize] =
                prob(field(&format!("scene_given_target.{k}")), *v)?;
        }
        check_sum(origin, &field("scene_given_target"), &scene_given_target)?;
        let mut support = vec![SupportRow::default(); n];
        for (s, row) in &self.support {
            let id = scene(field(&format!("support.{s}")), s)?;
            let mut out = SupportRow::default();
            for (k, v) in row {
                let f = field(&format!("support.{s}.{k}"));
                let p = prob(f.clone(), *v)?;
                if k == FLOOR {
                    out.floor = p;
                } else {
                    let class = taxonomy
                        .object_id(k)
                        .map_err(|e| PriorsError::UnknownName {
                            origin: origin.into(),
                            field: f.clone(),
                            message: e.to_string(),
                        })?;
                    if !taxonomy.object(class).support {
                        return Err(PriorsError::UnknownName {
                            origin: origin.into(),
                            field: f,
                            message: format!(
                                "`{k}` is not a support class in the taxonomy (use `{FLOOR}` for anything else)"
                            ),
                        });
                    }
                    out.surfaces.insert(class, p);
                }
            }
            let values: Vec<f32> = out.surfaces.values().copied().chain([out.floor]).collect();
            check_sum(origin, &field(&format!("support.{s}")), &values)?;
            support[id.0 as usize] = out;
        }
        // A scene class with no support row gets the average of the others, so that a
        // hand-written file may list only the scenes it cares about.
        let given: Vec<usize> = self
            .support
            .keys()
            .filter_map(|s| taxonomy.scene_id(s).ok().map(|i| i.0 as usize))
            .collect();
        if !given.is_empty() {
            let mut mean = SupportRow::default();
            for &i in &given {
                mean.floor += support[i].floor / given.len() as f32;
                for (k, v) in &support[i].surfaces {
                    *mean.surfaces.entry(*k).or_default() += v / given.len() as f32;
                }
            }
            for (i, row) in support.iter_mut().enumerate() {
                if !given.contains(&i) {
                    *row = mean.clone();
                }
            }
        } else {
            for row in support.iter_mut() {
                row.floor = 1.0;
            }
        }
        Ok(ScenePriors {
            target: taxonomy
                .object_id(target)
                .map_err(|e| PriorsError::UnknownName {
                    origin: origin.into(),
                    field: format!("targets.{target}"),
                    message: e.to_string(),
                })?,
            in_room,
            scene_given_target,
            support,
        })
    }
}

fn check_sum(origin: &str, field: &str, values: &[f32]) -> Result<(), PriorsError> {
    let sum: f32 = values.iter().sum();
    if (sum - 1.0).abs() > SUM_TOLERANCE {
        return Err(PriorsError::NotNormalised {
            origin: origin.into(),
            field: field.into(),
            sum,
        });
    }
    Ok(())
}

/// P(support | scene) for one scene class, by class id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SupportRow {
    /// Per support class.
    pub surfaces: BTreeMap<ObjectClassId, f32>,
    /// On the floor or on anything that is not a support class.
    pub floor: f32,
}

/// Validated priors for one target, indexed by taxonomy ids.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenePriors {
    /// The target class.
    pub target: ObjectClassId,
    /// P(a room of class c holds the target), by scene id.
    pub in_room: Vec<f32>,
    /// P(the target's room is of class c), by scene id.
    pub scene_given_target: Vec<f32>,
    /// P(support class | scene class), by scene id.
    pub support: Vec<SupportRow>,
}

impl ScenePriors {
    /// Loads the embedded asset (or `file`), applies an override, validates, resolves.
    pub fn load(
        taxonomy: &Taxonomy,
        target: &str,
        file: Option<&Path>,
        over: Option<&PriorsOverride>,
        override_origin: &str,
    ) -> Result<Self, PriorsError> {
        let (pf, origin) = match file {
            Some(p) => (PriorsFile::load(p)?, p.display().to_string()),
            None => (PriorsFile::embedded()?, "assets/priors.toml".to_string()),
        };
        let mut table = pf.target(target, &origin)?.clone();
        let origin = match over {
            Some(o) => {
                table.apply(o);
                format!("{origin} overridden by {override_origin}")
            }
            None => origin,
        };
        table.resolve(taxonomy, target, &origin)
    }

    /// The likelihood that a room holds the target given a belief over its scene class:
    /// Σ_c P(target | c) P(c | room evidence).
    pub fn room_likelihood(&self, scene_belief: &[f32]) -> f32 {
        self.in_room
            .iter()
            .zip(scene_belief)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// P(on support class `class` | room) = Σ_c P(class | c) P(c | room evidence).
    pub fn support_probability(&self, scene_belief: &[f32], class: Option<ObjectClassId>) -> f32 {
        self.support
            .iter()
            .zip(scene_belief)
            .map(|(row, p)| {
                p * match class {
                    Some(c) => row.surfaces.get(&c).copied().unwrap_or(0.0),
                    None => row.floor,
                }
            })
            .sum()
    }

    /// The scene class most likely to hold the target.
    pub fn best_scene(&self) -> SceneClassId {
        let i = self
            .in_room
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i);
        SceneClassId(i as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_override_that_does_not_sum_to_one_is_refused() {
        let tax = Taxonomy::embedded();
        let mut table = PriorsFile::embedded().unwrap().targets["keys"].clone();
        table.apply(&PriorsOverride {
            support: [(
                "kitchen".to_string(),
                [("counter".to_string(), 0.7), ("table".to_string(), 0.2)].into(),
            )]
            .into(),
            ..Default::default()
        });
        let err = table
            .resolve(&tax, "keys", "m.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("targets.keys.support.kitchen sums to 0.9000"),
            "{err}"
        );
    }

    #[test]
    fn bad_names_and_ranges_are_refused() {
        let tax = Taxonomy::embedded();
        let mut table = PriorsFile::embedded().unwrap().targets["keys"].clone();
        table.in_room.insert("kichen".into(), 0.5);
        let err = table
            .resolve(&tax, "keys", "m.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("kitchen"), "{err}");
        let mut table = PriorsFile::embedded().unwrap().targets["keys"].clone();
        table.in_room.insert("kitchen".into(), 1.5);
        assert!(matches!(
            table.resolve(&tax, "keys", "m.toml"),
            Err(PriorsError::OutOfRange { .. })
        ));
        let err = PriorsFile::embedded()
            .unwrap()
            .target("spoon", "x")
            .unwrap_err()
            .to_string();
        assert!(err.contains("keys"), "{err}");
    }

    #[test]
    fn the_embedded_asset_validates_for_every_target_it_lists() {
        let tax = Taxonomy::embedded();
        let f = PriorsFile::embedded().unwrap();
        assert!(f.targets.contains_key("keys"));
        assert!(
            f.provenance.worlds > 0,
            "provenance records the worlds counted"
        );
        for (name, table) in &f.targets {
            table.resolve(&tax, name, "embedded").unwrap();
        }
    }
}
