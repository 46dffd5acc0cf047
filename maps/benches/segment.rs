//! Speed of room segmentation: a 30 x 30 m floor at 0.05 m (600 x 600 cells) of 36 rooms,
//! 5 x 5 m each, with 0.9 m doors and a table in each; the goal is well under 1 s.
//!
//! `cargo bench -p garvey-maps --bench segment`

use criterion::{Criterion, criterion_group, criterion_main};
use garvey_core::ecs::{CellState, OccupancyGrid};
use garvey_maps::{SegmentConfig, segment};
use glam::Vec2;
use std::hint::black_box;

/// 6 x 6 rooms of 5 m pitch, 0.1 m walls, a door to the right and up from each room.
fn floor() -> OccupancyGrid {
    let res = 0.05;
    let n = 600;
    let mut g = OccupancyGrid::filled(Vec2::ZERO, res, n, n, CellState::Occupied);
    let mut fill = |x0: f32, y0: f32, x1: f32, y1: f32, s: CellState| {
        for y in (y0 / res) as usize..((y1 / res) as usize).min(n) {
            for x in (x0 / res) as usize..((x1 / res) as usize).min(n) {
                g.set(x, y, s);
            }
        }
    };
    for j in 0..6 {
        for i in 0..6 {
            let (x, y) = (i as f32 * 5.0, j as f32 * 5.0);
            fill(x + 0.1, y + 0.1, x + 5.0, y + 5.0, CellState::Free);
            fill(x + 4.9, y + 2.0, x + 5.2, y + 2.9, CellState::Free);
            fill(x + 1.5, y + 4.9, x + 2.4, y + 5.2, CellState::Free);
            fill(x + 2.0, y + 2.0, x + 3.0, y + 2.8, CellState::Occupied);
        }
    }
    g
}

fn bench(c: &mut Criterion) {
    let grid = floor();
    let config = SegmentConfig::default();
    assert_eq!(segment(&grid, &config).graph.rooms.len(), 36);
    c.bench_function("segment 30 x 30 m at 0.05 m", |b| {
        b.iter(|| segment(black_box(&grid), &config))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
