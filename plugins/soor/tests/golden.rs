//! Golden files: scenes -> expected tokens. `training/soor/test_golden.py` checks the same
//! files against the Python encoder, so training and inference share one spec.
//!
//! The scenes are defined here; `GARVEY_BLESS=1 cargo test -p garvey-soor --test golden`
//! rewrites `tests/golden/encoding.json` from them (review the diff: the Python test must
//! still pass). Without it the file must match exactly. Coordinates are multiples of
//! 1/64 so that they are exact in f32, f64 and decimal text alike.

use garvey_soor::encoding::{
    DistanceThresholds, EncoderConfig, MAX_PAIRS, Restriction, SceneObject, SizeThresholds,
    Vocabulary, encode_scene,
};
use garvey_soor::encoding2d::image_box_object;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct GoldenConfig {
    size_m3: [f64; 3],
    center_m: f64,
    min_m: f64,
    max_m: f64,
    max_pairs: usize,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct GoldenObject {
    class: u16,
    min: [f64; 3],
    max: [f64; 3],
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct GoldenCase {
    name: String,
    objects: Vec<GoldenObject>,
    /// The six raw words per pair.
    pairs: Vec<[u16; 6]>,
    /// Vocabulary ids, full restriction, flat.
    ids_full: Vec<i64>,
    /// Vocabulary ids, co-occurrence restriction, flat.
    ids_cooccurrence: Vec<i64>,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct GoldenFile {
    note: String,
    num_objects: u16,
    config: GoldenConfig,
    cases: Vec<GoldenCase>,
}

fn o(class: u16, min: [f64; 3], max: [f64; 3]) -> SceneObject {
    SceneObject { class, min, max }
}

/// The scenes: each exercises one rule of SOOR.md.
fn scenes() -> Vec<(&'static str, Vec<SceneObject>)> {
    let q = |v: f64| (v * 64.0).round() / 64.0;
    let mut out = vec![
        ("empty", vec![]),
        (
            "single_toilet_pairs_with_itself",
            vec![o(9, [0.25, 1.5, -0.75], [0.625, 2.25, 0.0])],
        ),
        (
            "thesis_chair_table",
            vec![
                o(8, [0.0, 0.0, 0.5], [1.25, 0.75, 0.75]),
                o(3, [-0.375, -0.375, 0.0], [0.125, 0.125, 0.4375]),
            ],
        ),
        (
            "bedroom_with_tied_night_stands",
            vec![
                o(6, [1.0, 2.0, -1.0], [1.5, 2.5, -0.5]),
                o(1, [-1.0, 2.0, -1.0], [1.0, 4.0, -0.5]),
                o(6, [-1.5, 2.0, -1.0], [-1.0, 2.5, -0.5]),
                o(44, [1.125, 2.125, -0.5], [1.375, 2.375, -0.125]),
                o(46, [-0.5, 3.5, -0.5], [0.0, 3.75, -0.375]),
            ],
        ),
        (
            "equal_volume_different_classes",
            vec![
                o(20, [0.0, 1.0, 0.0], [1.0, 2.0, 1.0]),
                o(4, [2.0, 1.0, 0.0], [3.0, 2.0, 1.0]),
                o(4, [2.0, 1.0, 0.0], [3.0, 2.0, 1.0]),
            ],
        ),
        (
            "touching_and_nested_boxes",
            vec![
                o(17, [0.0, 0.0, 0.0], [2.0, 1.0, 1.0]),
                o(29, [2.0, 0.0, 0.0], [2.5, 0.5, 1.0]),
                o(34, [0.25, 0.25, 1.0], [0.75, 0.5, 1.25]),
            ],
        ),
        (
            "degenerate_flat_box",
            vec![
                o(23, [-1.0, 3.0, 0.0], [1.0, 3.0, 1.5]),
                o(3, [0.0, 2.0, -0.5], [0.5, 2.5, 0.5]),
            ],
        ),
    ];
    // A classroom of 16 objects: 240 ordered pairs, truncated to 200.
    let mut classroom = vec![o(23, [-2.0, 6.0, 0.0], [2.0, 6.125, 1.5])];
    for k in 0..15u16 {
        let x = q(-2.0 + 0.6 * f64::from(k % 5));
        let y = q(2.0 + 1.1 * f64::from(k / 5));
        let class = if k % 3 == 0 { 4 } else { 3 };
        let s = if class == 4 { 0.5 } else { 0.25 };
        classroom.push(o(class, [x, y, -0.5], [x + s, y + s, q(-0.5 + 1.5 * s)]));
    }
    out.push(("classroom_truncated_at_200", classroom));
    // 2D SOOR on image boxes (640 x 480).
    out.push((
        "image_boxes_2d",
        vec![
            image_box_object(38, [96.0, 48.0, 192.0, 96.0], 640.0, 480.0),
            image_box_object(40, [160.0, 208.0, 96.0, 32.0], 640.0, 480.0),
            image_box_object(4, [0.0, 192.0, 640.0, 288.0], 640.0, 480.0),
        ],
    ));
    out
}

fn config() -> EncoderConfig {
    EncoderConfig {
        size: SizeThresholds([0.015625, 0.125, 1.0]),
        distance: DistanceThresholds {
            center_m: 1.5,
            min_m: 0.25,
            max_m: 3.0,
        },
        max_pairs: MAX_PAIRS,
    }
}

fn build() -> GoldenFile {
    let num_objects = 62;
    let vocab = Vocabulary { num_objects };
    let c = config();
    let cases = scenes()
        .into_iter()
        .map(|(name, objects)| {
            let pairs = encode_scene(&objects, &c);
            GoldenCase {
                name: name.into(),
                objects: objects
                    .iter()
                    .map(|o| GoldenObject {
                        class: o.class,
                        min: o.min,
                        max: o.max,
                    })
                    .collect(),
                pairs: pairs.iter().map(|p| p.to_array()).collect(),
                ids_full: vocab.ids(&pairs, Restriction::Full),
                ids_cooccurrence: vocab.ids(&pairs, Restriction::CoOccurrence),
            }
        })
        .collect();
    GoldenFile {
        note: "SOOR-3D golden scenes (SOOR.md). Generated by plugins/soor/tests/golden.rs; \
               checked by it and by training/soor/test_golden.py."
            .into(),
        num_objects,
        config: GoldenConfig {
            size_m3: c.size.0,
            center_m: c.distance.center_m,
            min_m: c.distance.min_m,
            max_m: c.distance.max_m,
            max_pairs: c.max_pairs,
        },
        cases,
    }
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/encoding.json")
}

#[test]
fn encoding_matches_the_golden_file() {
    let built = build();
    let path = golden_path();
    if std::env::var_os("GARVEY_BLESS").is_some() {
        let text = serde_json::to_string_pretty(&built).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with GARVEY_BLESS=1 to create it)",
            path.display()
        )
    });
    let golden: GoldenFile = serde_json::from_str(&text).unwrap();
    assert_eq!(golden.config, built.config);
    assert_eq!(golden.cases.len(), built.cases.len());
    for (g, b) in golden.cases.iter().zip(&built.cases) {
        assert_eq!(g, b, "case {}", g.name);
    }
}

#[test]
fn golden_scenes_cover_the_rules() {
    let g = build();
    let case = |n: &str| g.cases.iter().find(|c| c.name == n).unwrap();
    assert!(case("empty").pairs.is_empty());
    let t = case("single_toilet_pairs_with_itself");
    assert_eq!(t.pairs.len(), 1);
    assert_eq!((t.pairs[0][1], t.pairs[0][5]), (9, 9));
    assert_eq!(case("thesis_chair_table").pairs[1][2], 0b000000000110);
    assert_eq!(case("classroom_truncated_at_200").pairs.len(), 200);
    // Tied night stands: the one with the smaller centre x comes first.
    let b = case("bedroom_with_tied_night_stands");
    assert_eq!(b.pairs[0][1], 1, "the bed is biggest");
    assert_eq!(b.pairs[4][1], 6);
}
