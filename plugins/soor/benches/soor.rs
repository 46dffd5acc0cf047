//! Speed goals of SOOR.md: encoding alone >= 1 M pairs/s; encoding + GRU for a 200-pair
//! scene <= 2 ms on one core (ORT with one intra-op thread), both layouts.
//!
//! `cargo bench -p garvey-soor --bench soor` (the GRU benches need the committed models
//! in assets/models/ and ONNX Runtime, which garvey-onnx provisions).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use garvey_core::taxonomy::Taxonomy;
use garvey_soor::classifier::SceneClassifier;
use garvey_soor::encoding::{
    DistanceThresholds, EncoderConfig, MAX_PAIRS, PairWords, SceneObject, SizeThresholds,
    encode_scene_into,
};
use garvey_soor::plugin::resolve_model_path;
use std::hint::black_box;
use std::path::Path;

/// 15 objects: 210 ordered pairs, truncated to 200.
fn scene() -> Vec<SceneObject> {
    (0..15)
        .map(|k| {
            let x = -2.0 + 0.61 * f64::from(k % 5);
            let y = 1.0 + 1.07 * f64::from(k / 5);
            let s = 0.3 + 0.05 * f64::from(k);
            SceneObject {
                class: (k * 7 % 60) as u16,
                min: [x, y, -1.0],
                max: [x + s, y + s * 0.8, -1.0 + s],
            }
        })
        .collect()
}

fn config() -> EncoderConfig {
    EncoderConfig {
        size: SizeThresholds([0.05, 0.3, 1.0]),
        distance: DistanceThresholds {
            center_m: 1.5,
            min_m: 0.5,
            max_m: 3.0,
        },
        max_pairs: MAX_PAIRS,
    }
}

fn encoding(c: &mut Criterion) {
    let objs = scene();
    let cfg = config();
    let mut out: Vec<PairWords> = Vec::with_capacity(MAX_PAIRS);
    let mut g = c.benchmark_group("soor_encoding");
    g.throughput(Throughput::Elements(MAX_PAIRS as u64));
    g.bench_function("encode_200_pairs", |b| {
        b.iter(|| {
            encode_scene_into(black_box(&objs), &cfg, &mut out);
            black_box(out.len())
        })
    });
    g.finish();
}

fn gru(c: &mut Criterion) {
    let taxonomy = Taxonomy::embedded();
    let objs = scene();
    let mut g = c.benchmark_group("soor_encode_and_gru_200_pairs");
    for name in ["soor_gru_pairs", "soor_gru_words"] {
        let path = resolve_model_path(Path::new(&format!("assets/models/{name}.onnx")));
        let mut classifier = match SceneClassifier::load(&path, &taxonomy) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("skipping {name}: {e}");
                continue;
            }
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(classifier.classify(black_box(&objs)).unwrap()))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // No plots: plotters finds no font on headless machines.
    config = Criterion::default().without_plots();
    targets = encoding, gru
}
criterion_main!(benches);
