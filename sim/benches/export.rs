//! Export throughput of `garvey sim export` in frames per second: labels-only (the
//! scene-classifier sets) and full frames (image + 20,000 depth points) at 640x480, both
//! from single rooms and from buildings. Run: `cargo bench -p garvey-sim --bench export`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::export::{ExportSpec, ExportUnits, export_sunrgbd};
use std::time::Duration;

fn bench_export(c: &mut Criterion) {
    let taxonomy = Taxonomy::embedded();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("export");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    let cases = [
        ("labels_only_rooms_640x480", ExportUnits::Rooms, true, 84),
        (
            "labels_only_buildings_640x480",
            ExportUnits::Mixed,
            true,
            84,
        ),
        ("full_rooms_640x480", ExportUnits::Rooms, false, 8),
    ];
    for (name, units, labels_only, frames) in cases {
        let spec = ExportSpec {
            frames,
            seed: 1000,
            units,
            labels_only,
            overwrite: true,
            ..ExportSpec::default()
        };
        group.throughput(Throughput::Elements(frames as u64));
        group.bench_function(name, |b| {
            b.iter(|| export_sunrgbd(&spec, &taxonomy, dir.path(), &|| {}).expect("export"))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: the plotters backend needs system fonts this machine may not have.
    config = Criterion::default().without_plots();
    targets = bench_export
}
criterion_main!(benches);
