//! Evaluation: top-k accuracy overall, per class and on the layout-ambiguous groups, the
//! confusion matrix (and its PNG), and a detector-noise model for robustness curves.

use crate::classifier::SceneClassifier;
use crate::encoding::SceneObject;
use crate::error::SoorError;
use crate::scene::Scene;
use garvey_core::taxonomy::Taxonomy;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The two groups of scene classes whose object sets overlap and that only layout tells
/// apart.
pub const AMBIGUOUS_GROUPS: [(&str, [&str; 5]); 2] = [
    (
        "meeting",
        [
            "conference_room",
            "classroom",
            "dining_area",
            "discussion_area",
            "lecture_theatre",
        ],
    ),
    (
        "desk_work",
        [
            "office",
            "home_office",
            "computer_room",
            "study_space",
            "library",
        ],
    ),
];

/// How boxes are disturbed before classification.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BoxNoise {
    /// Probability of dropping each object (a missed detection).
    pub miss: f64,
    /// Relative jitter: centres move by up to `jitter` x the box size per axis, extents
    /// scale by up to 1 +- `jitter` (uniform).
    pub jitter: f64,
}

impl BoxNoise {
    /// Parses `gt` or `noisy:miss=0.3,jitter=0.1` (either key may be left out).
    pub fn parse(s: &str) -> Result<Self, String> {
        if s == "gt" {
            return Ok(Self::default());
        }
        let rest = s
            .strip_prefix("noisy:")
            .ok_or_else(|| format!("`{s}`: expected `gt` or `noisy:miss=M,jitter=J`"))?;
        let mut n = Self::default();
        for kv in rest.split(',').filter(|p| !p.is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| format!("`{kv}`: expected key=value"))?;
            let v: f64 = v
                .parse()
                .map_err(|_| format!("`{kv}`: `{v}` is not a number"))?;
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("`{kv}`: must lie in 0..1"));
            }
            match k {
                "miss" => n.miss = v,
                "jitter" => n.jitter = v,
                other => return Err(format!("`{other}`: unknown key (miss, jitter)")),
            }
        }
        Ok(n)
    }

    /// True when nothing is disturbed.
    pub fn is_none(&self) -> bool {
        self.miss == 0.0 && self.jitter == 0.0
    }

    /// A disturbed copy of a scene's objects (deterministic for a seed).
    pub fn apply(&self, objects: &[SceneObject], rng: &mut ChaCha8Rng) -> Vec<SceneObject> {
        let mut out = Vec::with_capacity(objects.len());
        for o in objects {
            if self.miss > 0.0 && rng.random::<f64>() < self.miss {
                continue;
            }
            if self.jitter == 0.0 {
                out.push(*o);
                continue;
            }
            let mut n = *o;
            for k in 0..3 {
                let size = o.max[k] - o.min[k];
                let c =
                    (o.min[k] + o.max[k]) * 0.5 + rng.random_range(-1.0..=1.0) * self.jitter * size;
                let half = 0.5 * size * (1.0 + rng.random_range(-1.0..=1.0) * self.jitter);
                n.min[k] = c - half;
                n.max[k] = c + half;
            }
            out.push(n);
        }
        out
    }
}

/// Accuracy of one class.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ClassStats {
    /// Scenes of this class.
    pub n: usize,
    /// Top-1 accuracy on them.
    pub top1: f64,
}

/// Accuracy on a group of classes.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct GroupStats {
    /// The classes.
    pub classes: Vec<String>,
    /// Scenes of these classes.
    pub n: usize,
    /// Top-1.
    pub top1: f64,
    /// Top-2.
    pub top2: f64,
    /// Top-3.
    pub top3: f64,
}

/// The result of `garvey soor eval`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct EvalReport {
    /// The model file.
    pub model: String,
    /// Scenes evaluated (scenes with no objects after noise count as misses).
    pub n: usize,
    /// Scenes that had no objects to classify.
    pub empty: usize,
    /// Top-1 accuracy.
    pub top1: f64,
    /// Top-2.
    pub top2: f64,
    /// Top-3.
    pub top3: f64,
    /// Per class, by name.
    pub per_class: BTreeMap<String, ClassStats>,
    /// The layout-ambiguous groups.
    pub groups: BTreeMap<String, GroupStats>,
    /// Rows = true class, columns = predicted class, taxonomy order.
    pub confusion: Vec<Vec<u32>>,
    /// The box noise applied.
    pub boxes: BoxNoise,
}

/// Rank (0 = best) of `label` in `probs`, ties broken by class index.
fn rank_of(probs: &[f32], label: usize) -> usize {
    let p = probs[label];
    probs
        .iter()
        .enumerate()
        .filter(|(i, q)| **q > p || (**q == p && *i < label))
        .count()
}

fn argmax(probs: &[f32]) -> usize {
    (0..probs.len())
        .max_by(|&a, &b| probs[a].total_cmp(&probs[b]).then(b.cmp(&a)))
        .unwrap_or(0)
}

/// Evaluates a classifier on labelled scenes with optional box noise.
pub fn evaluate(
    classifier: &mut SceneClassifier,
    scenes: &[Scene],
    taxonomy: &Taxonomy,
    noise: BoxNoise,
    seed: u64,
) -> Result<EvalReport, SoorError> {
    let k = taxonomy.num_scenes();
    let image = classifier.wants_image_boxes();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ranks: Vec<(usize, Option<usize>, usize)> = Vec::new(); // (label, rank, predicted)
    let mut confusion = vec![vec![0u32; k]; k];
    let labelled: Vec<&Scene> = scenes.iter().filter(|s| s.label.is_some()).collect();
    for chunk in labelled.chunks(64) {
        let objs: Vec<Vec<SceneObject>> = chunk
            .iter()
            .map(|s| noise.apply(if image { &s.image_objects } else { &s.objects }, &mut rng))
            .collect();
        let refs: Vec<&[SceneObject]> = objs.iter().map(Vec::as_slice).collect();
        let probs = classifier.classify_batch(&refs)?;
        for (s, p) in chunk.iter().zip(probs) {
            let label = s.label.map(|l| l.0 as usize).unwrap_or(0);
            match p {
                Some(p) => {
                    let pred = argmax(&p);
                    confusion[label][pred] += 1;
                    ranks.push((label, Some(rank_of(&p, label)), pred));
                }
                None => ranks.push((label, None, usize::MAX)),
            }
        }
    }
    let acc = |sel: &dyn Fn(usize) -> bool, top: usize| {
        let v: Vec<_> = ranks.iter().filter(|r| sel(r.0)).collect();
        if v.is_empty() {
            return 0.0;
        }
        v.iter().filter(|r| r.1.is_some_and(|x| x < top)).count() as f64 / v.len() as f64
    };
    let all = |_: usize| true;
    let mut per_class = BTreeMap::new();
    for (c, name) in taxonomy.scenes().iter().enumerate() {
        let n = ranks.iter().filter(|r| r.0 == c).count();
        if n > 0 {
            per_class.insert(
                name.clone(),
                ClassStats {
                    n,
                    top1: acc(&|l| l == c, 1),
                },
            );
        }
    }
    let mut groups = BTreeMap::new();
    for (g, names) in AMBIGUOUS_GROUPS {
        let ids: Vec<usize> = names
            .iter()
            .filter_map(|n| taxonomy.scene_id(n).ok().map(|i| i.0 as usize))
            .collect();
        let sel = |l: usize| ids.contains(&l);
        groups.insert(
            g.to_string(),
            GroupStats {
                classes: names.iter().map(|s| s.to_string()).collect(),
                n: ranks.iter().filter(|r| sel(r.0)).count(),
                top1: acc(&sel, 1),
                top2: acc(&sel, 2),
                top3: acc(&sel, 3),
            },
        );
    }
    Ok(EvalReport {
        model: classifier.model_path().display().to_string(),
        n: ranks.len(),
        empty: ranks.iter().filter(|r| r.1.is_none()).count(),
        top1: acc(&all, 1),
        top2: acc(&all, 2),
        top3: acc(&all, 3),
        per_class,
        groups,
        confusion,
        boxes: noise,
    })
}

/// Writes the confusion matrix as a PNG heat map: one cell per (true row, predicted
/// column) in taxonomy order, shaded by the row-normalised rate (white 0, dark blue 1).
pub fn write_confusion_png(confusion: &[Vec<u32>], path: &Path) -> Result<(), SoorError> {
    use plotters::prelude::*;
    let k = confusion.len().max(1);
    let cell = 24u32;
    let side = cell * k as u32 + 2;
    let err = |e: String| SoorError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let root = BitMapBackend::new(path, (side, side)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (r, row) in confusion.iter().enumerate() {
        let total: u32 = row.iter().sum();
        for (c, v) in row.iter().enumerate() {
            let rate = if total > 0 {
                f64::from(*v) / f64::from(total)
            } else {
                0.0
            };
            let shade = (255.0 * (1.0 - rate)) as u8;
            let colour = RGBColor(shade, shade, 255 - (rate * 100.0) as u8);
            let (x, y) = (1 + c as i32 * cell as i32, 1 + r as i32 * cell as i32);
            root.draw(&Rectangle::new(
                [(x, y), (x + cell as i32 - 1, y + cell as i32 - 1)],
                colour.filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
            if r == c {
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell as i32 - 1, y + cell as i32 - 1)],
                    RED.stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
            }
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_specs_parse_and_refuse_nonsense() {
        assert!(BoxNoise::parse("gt").unwrap().is_none());
        assert_eq!(
            BoxNoise::parse("noisy:miss=0.3,jitter=0.1").unwrap(),
            BoxNoise {
                miss: 0.3,
                jitter: 0.1
            }
        );
        assert!(BoxNoise::parse("noisy:miss=2").is_err());
        assert!(
            BoxNoise::parse("noisy:drop=0.1")
                .unwrap_err()
                .contains("unknown key")
        );
        assert!(BoxNoise::parse("fuzzy").is_err());
    }

    #[test]
    fn noise_drops_and_moves_boxes_deterministically() {
        let objs: Vec<_> = (0..1000)
            .map(|i| SceneObject {
                class: 0,
                min: [i as f64, 0.0, 0.0],
                max: [i as f64 + 1.0, 1.0, 1.0],
            })
            .collect();
        let n = BoxNoise {
            miss: 0.3,
            jitter: 0.1,
        };
        let a = n.apply(&objs, &mut ChaCha8Rng::seed_from_u64(1));
        let b = n.apply(&objs, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(a, b);
        assert!((600..800).contains(&a.len()), "{}", a.len());
        assert!(a.iter().all(|o| o.is_valid()));
    }

    #[test]
    fn ranks_break_ties_by_index() {
        assert_eq!(rank_of(&[0.2, 0.5, 0.3], 2), 1);
        assert_eq!(rank_of(&[0.5, 0.5], 1), 1);
        assert_eq!(argmax(&[0.5, 0.5]), 0);
    }

    #[test]
    fn confusion_png_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.png");
        write_confusion_png(&[vec![3, 1], vec![0, 4]], &p).unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 50);
    }
}
