//! What a lenient read left out: labels of unknown classes, label lines and depth rows
//! that do not parse. Evaluation and classification read real datasets, whose files are
//! hand-made and noisy, so one bad line must not stop a run of thousands of frames; it is
//! counted here, with the first place it happened, and reported once at the end.

use serde::Serialize;
use std::collections::BTreeMap;

/// How often one kind of input was skipped, and the first time.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct SkipCount {
    /// Times skipped.
    pub count: usize,
    /// The first: `file:line`, and for a parse error what was wrong.
    pub first: String,
}

impl SkipCount {
    fn add(&mut self, at: impl FnOnce() -> String) {
        if self.count == 0 {
            self.first = at();
        }
        self.count += 1;
    }

    fn merge(&mut self, other: &SkipCount) {
        if self.count == 0 {
            self.first.clone_from(&other.first);
        }
        self.count += other.count;
    }
}

/// Everything a lenient read skipped, by reason.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct SkipReport {
    /// Labels whose class name the taxonomy lacks after aliasing, per name as written.
    pub unknown_classes: BTreeMap<String, SkipCount>,
    /// Label lines that do not parse (token count, a bad or non-finite number).
    pub malformed_labels: SkipCount,
    /// Depth rows that do not parse or hold a non-finite number (NaN rows).
    pub bad_depth_rows: SkipCount,
    /// Frames whose scene class the taxonomy lacks (the real dataset's `furniture_store`,
    /// `idk`), per name: scene classification leaves the whole frame out.
    pub unknown_scenes: BTreeMap<String, SkipCount>,
}

impl SkipReport {
    /// Counts a label of an unknown class at `file:line`.
    pub fn unknown_class(&mut self, name: &str, at: impl FnOnce() -> String) {
        self.unknown_classes
            .entry(name.to_string())
            .or_default()
            .add(at);
    }

    /// Counts a frame left out for the unknown scene class `name`, labelled at `at`.
    pub fn unknown_scene(&mut self, name: &str, at: impl FnOnce() -> String) {
        self.unknown_scenes
            .entry(name.to_string())
            .or_default()
            .add(at);
    }

    /// Counts a label line that did not parse; `error` names the file and line.
    pub fn malformed_label(&mut self, error: &dyn std::fmt::Display) {
        self.malformed_labels.add(|| error.to_string());
    }

    /// Counts a depth row that did not parse; `error` names the file and line.
    pub fn bad_depth_row(&mut self, error: &dyn std::fmt::Display) {
        self.bad_depth_rows.add(|| error.to_string());
    }

    /// Adds another report's counts (the first places of `self` win).
    pub fn merge(&mut self, other: &SkipReport) {
        for (name, c) in &other.unknown_classes {
            self.unknown_classes
                .entry(name.clone())
                .or_default()
                .merge(c);
        }
        for (name, c) in &other.unknown_scenes {
            self.unknown_scenes
                .entry(name.clone())
                .or_default()
                .merge(c);
        }
        self.malformed_labels.merge(&other.malformed_labels);
        self.bad_depth_rows.merge(&other.bad_depth_rows);
    }

    /// Labels skipped for an unknown class, all names together.
    pub fn unknown_count(&self) -> usize {
        self.unknown_classes.values().map(|c| c.count).sum()
    }

    /// Whether nothing was skipped.
    pub fn is_empty(&self) -> bool {
        self.unknown_classes.is_empty()
            && self.malformed_labels.count == 0
            && self.bad_depth_rows.count == 0
            && self.unknown_scenes.is_empty()
    }

    /// One line per reason that occurred, for the end of a run.
    pub fn summary_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        if !self.unknown_classes.is_empty() {
            lines.push(format!(
                "skipped {} labels of unknown object classes: {}",
                self.unknown_count(),
                per_name(&self.unknown_classes)
            ));
        }
        let c = &self.malformed_labels;
        if c.count > 0 {
            lines.push(format!(
                "skipped {} malformed label lines (first {})",
                c.count, c.first
            ));
        }
        let c = &self.bad_depth_rows;
        if c.count > 0 {
            lines.push(format!(
                "skipped {} depth rows that are not 6 finite numbers (first {})",
                c.count, c.first
            ));
        }
        if !self.unknown_scenes.is_empty() {
            let frames: usize = self.unknown_scenes.values().map(|c| c.count).sum();
            lines.push(format!(
                "skipped {frames} frames of unknown scene classes: {}",
                per_name(&self.unknown_scenes)
            ));
        }
        lines
    }
}

/// `'name' count (first place)` per name, comma separated.
fn per_name(counts: &BTreeMap<String, SkipCount>) -> String {
    let names: Vec<String> = counts
        .iter()
        .map(|(name, c)| format!("'{name}' {} (first {})", c.count, c.first))
        .collect();
    names.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_keep_the_first_place_and_merge() {
        let mut a = SkipReport::default();
        assert!(a.is_empty() && a.summary_lines().is_empty());
        a.unknown_class("door", || "label/000001.txt:4".into());
        a.unknown_class("door", || "label/000002.txt:1".into());
        a.unknown_class("curtain", || "label/000002.txt:3".into());
        let mut b = SkipReport::default();
        b.unknown_class("door", || "label/000009.txt:1".into());
        b.bad_depth_row(&"depth/000009.txt:7: token 1: 'NaN' is not a finite number");
        b.unknown_scene("furniture_store", || "scenes.txt:12".into());
        a.merge(&b);
        assert_eq!(a.unknown_classes["door"].count, 3);
        assert_eq!(a.unknown_classes["door"].first, "label/000001.txt:4");
        assert_eq!(a.unknown_count(), 4);
        assert_eq!(
            a.summary_lines(),
            [
                "skipped 4 labels of unknown object classes: 'curtain' 1 (first \
                 label/000002.txt:3), 'door' 3 (first label/000001.txt:4)",
                "skipped 1 depth rows that are not 6 finite numbers (first \
                 depth/000009.txt:7: token 1: 'NaN' is not a finite number)",
                "skipped 1 frames of unknown scene classes: 'furniture_store' 1 (first \
                 scenes.txt:12)",
            ]
        );
    }
}
