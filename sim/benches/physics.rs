//! Physics real-time factor: the wheelchair driving a fixed command pattern through a
//! generated apartment, headless (no rendering). 600 steps of 1/60 s are 10 s of
//! simulated time; real-time factor = 10 s / measured time.
//!
//! `cargo bench -p garvey-sim --bench physics`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_sim::generate::{BuildingSpec, generate};
use garvey_sim::physics::{SimPhysics, WheelchairConfig};
use garvey_sim::testing::furnished_room;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics");
    g.sample_size(20);
    let apartment = generate(
        &BuildingSpec::new(BuildingKind::Apartment, 3),
        &Taxonomy::embedded(),
    )
    .expect("apartment seed 3");
    for (name, world) in [
        ("fixture_room", furnished_room()),
        ("apartment_seed3", apartment),
    ] {
        let probe = SimPhysics::new(&world, &WheelchairConfig::default());
        eprintln!("{name}: {} static colliders", probe.static_collider_count());
        g.bench_function(format!("{name}/10s_sim_at_60hz"), |b| {
            b.iter(|| {
                let mut sim = SimPhysics::new(&world, &WheelchairConfig::default());
                for i in 0..600 {
                    let t = i as f32 / 60.0;
                    sim.step(1.0 / 60.0, 0.8, 0.6 * (t * 0.5).sin());
                }
                black_box((sim.pose(), sim.collisions()))
            })
        });
        g.bench_function(format!("{name}/build"), |b| {
            b.iter(|| {
                black_box(
                    SimPhysics::new(&world, &WheelchairConfig::default()).static_collider_count(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
