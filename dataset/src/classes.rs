//! From the class names in label files to garvey's object class ids.
//!
//! Whether an unknown name is an error is the caller's decision: by default it is, with
//! the file, line and the nearest known name; with `skip_unknown` such labels are left
//! out and counted, and [`ClassMapper::classify_lenient`] counts them in a
//! [`SkipReport`] with the first file:line. Aliases map another dataset's spelling onto
//! the taxonomy's: [`ClassAliases`] is the table of SUN RGB-D's raw names,
//! `assets/class_aliases.toml`, embedded in the binary (a user may load another).

use crate::error::{DatasetError, Result};
use crate::label::{NumberedLabel, ObjectLabel};
use crate::skips::SkipReport;
use garvey_core::CoreError;
use garvey_core::taxonomy::{ObjectClassId, Taxonomy, closest};
use garvey_core::toml_error::config_error;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The alias table that ships with garvey, `assets/class_aliases.toml`.
pub const EMBEDDED_CLASS_ALIASES: &str = include_str!("../../assets/class_aliases.toml");

/// Raw class names of another dataset (SUN RGB-D's `dresser_mirror`, `nightstand`) and
/// the taxonomy class each is read as.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ClassAliases {
    /// Raw name -> taxonomy class name.
    pub aliases: BTreeMap<String, String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClassAliasesFile {
    version: u32,
    #[serde(default)]
    aliases: BTreeMap<String, String>,
}

impl ClassAliases {
    /// The table embedded in the binary.
    pub fn embedded() -> Self {
        Self::from_toml_str(
            EMBEDDED_CLASS_ALIASES,
            "assets/class_aliases.toml (embedded)",
        )
        .expect("embedded class aliases are valid")
    }

    /// Loads a table file (it replaces the embedded one, as a taxonomy file does).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| DatasetError::io(path, "class aliases", e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses a table from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let file: ClassAliasesFile =
            toml::from_str(text).map_err(|e| config_error(origin, text, &e))?;
        if file.version != 1 {
            return Err(CoreError::Invalid {
                origin: origin.into(),
                message: format!("unsupported class alias version {}", file.version),
            }
            .into());
        }
        Ok(Self {
            aliases: file.aliases,
        })
    }

    /// Aliases whose target the taxonomy lacks, or that shadow one of its classes.
    pub fn problems(&self, taxonomy: &Taxonomy) -> Vec<String> {
        let mut out = Vec::new();
        for (from, to) in &self.aliases {
            if taxonomy.object_id(to).is_err() {
                out.push(format!("'{from}' -> '{to}': no such taxonomy class"));
            }
            if taxonomy.object_id(from).is_ok() {
                out.push(format!("'{from}' is a taxonomy class itself"));
            }
        }
        out
    }
}

/// Maps label class names to taxonomy ids.
#[derive(Debug, Clone)]
pub struct ClassMapper<'t> {
    taxonomy: &'t Taxonomy,
    aliases: HashMap<String, String>,
    skip_unknown: bool,
}

/// The labels of one file with their class ids, and what was skipped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClassifiedLabels {
    /// Labels whose class the taxonomy knows, in file order.
    pub objects: Vec<(ObjectClassId, ObjectLabel)>,
    /// Unknown class names that were skipped, with how many labels each.
    pub skipped: BTreeMap<String, usize>,
}

impl ClassifiedLabels {
    /// Number of labels skipped for an unknown class.
    pub fn skipped_count(&self) -> usize {
        self.skipped.values().sum()
    }
}

impl<'t> ClassMapper<'t> {
    /// A mapper that refuses unknown names.
    pub fn new(taxonomy: &'t Taxonomy) -> Self {
        Self {
            taxonomy,
            aliases: HashMap::new(),
            skip_unknown: false,
        }
    }

    /// Skip (and count) labels of unknown classes instead of failing.
    pub fn skip_unknown(mut self, skip: bool) -> Self {
        self.skip_unknown = skip;
        self
    }

    /// Read the file's `from` as the taxonomy's `to` (e.g. `"night stand"` spellings).
    pub fn with_alias(mut self, from: impl Into<String>, to: impl Into<String>) -> Self {
        self.aliases.insert(from.into(), to.into());
        self
    }

    /// Reads every alias of `table` (on top of those already given).
    pub fn with_aliases(mut self, table: &ClassAliases) -> Self {
        self.aliases
            .extend(table.aliases.iter().map(|(k, v)| (k.clone(), v.clone())));
        self
    }

    /// The taxonomy class of a name after aliasing, if it has one.
    fn lookup(&self, name: &str) -> Option<ObjectClassId> {
        let wanted = self.aliases.get(name).map(String::as_str).unwrap_or(name);
        self.taxonomy.object_id(wanted).ok()
    }

    /// The class of a name from `path` at `line`: `Ok(None)` when unknown and skipped.
    pub fn class_of(&self, path: &Path, line: usize, name: &str) -> Result<Option<ObjectClassId>> {
        let wanted = self.aliases.get(name).map(String::as_str).unwrap_or(name);
        match self.taxonomy.object_id(wanted) {
            Ok(id) => Ok(Some(id)),
            Err(_) if self.skip_unknown => Ok(None),
            Err(_) => Err(DatasetError::UnknownClass {
                path: path.into(),
                line,
                name: name.into(),
                suggestion: closest(
                    wanted,
                    self.taxonomy.objects().iter().map(|o| o.name.as_str()),
                ),
            }),
        }
    }

    /// Classifies the labels of one file (`path` names it in errors).
    pub fn classify(&self, path: &Path, labels: Vec<NumberedLabel>) -> Result<ClassifiedLabels> {
        let mut out = ClassifiedLabels::default();
        for n in labels {
            match self.class_of(path, n.line, &n.label.classname)? {
                Some(id) => out.objects.push((id, n.label)),
                None => *out.skipped.entry(n.label.classname).or_default() += 1,
            }
        }
        Ok(out)
    }

    /// The taxonomy the names are mapped onto.
    pub fn taxonomy(&self) -> &'t Taxonomy {
        self.taxonomy
    }

    /// The class of one label of `path` after aliasing, or `None` after counting it in
    /// `skips` with its file:line.
    pub fn class_or_skip(
        &self,
        path: &Path,
        n: &NumberedLabel,
        skips: &mut SkipReport,
    ) -> Option<ObjectClassId> {
        let id = self.lookup(&n.label.classname);
        if id.is_none() {
            skips.unknown_class(&n.label.classname, || {
                format!("{}:{}", path.display(), n.line)
            });
        }
        id
    }

    /// The labels of one file whose class is known after aliasing; the others are
    /// counted in `skips` with their file:line, never an error.
    pub fn classify_lenient(
        &self,
        path: &Path,
        labels: Vec<NumberedLabel>,
        skips: &mut SkipReport,
    ) -> Vec<(ObjectClassId, ObjectLabel)> {
        labels
            .into_iter()
            .filter_map(|n| self.class_or_skip(path, &n, skips).map(|id| (id, n.label)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::parse_labels_numbered;

    const TEXT: &str = "bed 0 0 1 1 0 2 0 1 1 1 1 0\nnightstand 0 0 1 1 0 2 0 1 1 1 1 0\n\
                        bed 0 0 1 1 0 2 0 1 1 1 1 0\nnightstand 0 0 1 1 0 2 0 1 1 1 1 0\n";

    #[test]
    fn unknown_names_fail_with_file_line_and_suggestion() {
        let t = Taxonomy::embedded();
        let p = Path::new("label_dimension/000005.txt");
        let labels = parse_labels_numbered(TEXT, p).unwrap();
        let e = ClassMapper::new(&t)
            .classify(p, labels)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "label_dimension/000005.txt:2: unknown object class 'nightstand' (did you mean 'night_stand'?)"
        );
    }

    #[test]
    fn skip_unknown_counts_and_aliases_map() {
        let t = Taxonomy::embedded();
        let p = Path::new("x");
        let c = ClassMapper::new(&t)
            .skip_unknown(true)
            .classify(p, parse_labels_numbered(TEXT, p).unwrap())
            .unwrap();
        assert_eq!(c.objects.len(), 2);
        assert_eq!(c.objects[0].0, t.object_id("bed").unwrap());
        assert_eq!(c.skipped_count(), 2);
        assert_eq!(c.skipped["nightstand"], 2);
        let c = ClassMapper::new(&t)
            .with_alias("nightstand", "night_stand")
            .classify(p, parse_labels_numbered(TEXT, p).unwrap())
            .unwrap();
        assert_eq!(c.objects.len(), 4);
        assert_eq!(c.objects[1].0, t.object_id("night_stand").unwrap());
    }

    #[test]
    fn the_embedded_aliases_map_sun_rgbd_names_onto_taxonomy_classes() {
        let t = Taxonomy::embedded();
        let a = ClassAliases::embedded();
        assert_eq!(a.problems(&t), Vec::<String>::new());
        let mapper = ClassMapper::new(&t).with_aliases(&a);
        for (raw, class) in [
            ("dresser_mirror", "mirror"),
            ("nightstand", "night_stand"),
            ("refrigerator", "fridge"),
            ("trash_can", "garbage_bin"),
            ("television", "tv"),
            ("bookcase", "bookshelf"),
            ("kitchen_counter", "counter"),
            ("sofa_chair", "sofa_chair"),
        ] {
            assert_eq!(mapper.lookup(raw), t.object_id(class).ok(), "{raw}");
        }
        let e = ClassAliases::from_toml_str("version = 1\n[aliases]\nx = 3\n", "mine.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mine.toml") && e.contains(":3:"), "{e}");
    }

    #[test]
    fn lenient_classification_counts_unknown_names_with_file_and_line() {
        let t = Taxonomy::embedded();
        let p = Path::new("label/000001.txt");
        let text = "bed 0 0 1 1 0 2 0 1 1 1 1 0\ndoor 0 0 1 1 0 2 0 1 1 1 1 0\n\
                    chair 0 0 1 1 0 2 0 1 1 1 1 0\ndresser_mirror 0 0 1 1 0 2 0 1 1 1 1 0\n\
                    door 0 0 1 1 0 2 0 1 1 1 1 0\n";
        let mut skips = SkipReport::default();
        let known = ClassMapper::new(&t)
            .with_aliases(&ClassAliases::embedded())
            .classify_lenient(p, parse_labels_numbered(text, p).unwrap(), &mut skips);
        let names: Vec<&str> = known.iter().map(|(id, _)| t.object_name(*id)).collect();
        assert_eq!(names, ["bed", "chair", "mirror"]);
        assert_eq!(skips.unknown_classes["door"].count, 2);
        assert_eq!(skips.unknown_classes["door"].first, "label/000001.txt:2");
    }
}
