//! From the class names in label files to garvey's object class ids.
//!
//! Whether an unknown name is an error is the caller's decision: by default it is, with
//! the file, line and the nearest known name; with `skip_unknown` such labels are left
//! out and counted. Aliases map another dataset's spelling onto the taxonomy's.

use crate::error::{DatasetError, Result};
use crate::label::{NumberedLabel, ObjectLabel};
use garvey_core::taxonomy::{ObjectClassId, Taxonomy, closest};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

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
}
