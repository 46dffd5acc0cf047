//! Segmentation, relabelling and scoring never panic on random small grids, and what they
//! return is consistent with the grid.

use garvey_core::ecs::{CellState, OccupancyGrid};
use garvey_maps::stable::relabel;
use garvey_maps::{SegmentConfig, segment};
use glam::Vec2;
use proptest::prelude::*;

fn grids() -> impl Strategy<Value = OccupancyGrid> {
    (0usize..40, 0usize..40, prop::sample::select(vec![0.05f32, 0.1, 0.25])).prop_flat_map(|(w, h, res)| {
        let cell = prop_oneof![6 => Just(CellState::Free), 2 => Just(CellState::Occupied), 1 => Just(CellState::Unknown)];
        prop::collection::vec(cell, w * h).prop_map(move |cells| OccupancyGrid {
            origin: Vec2::new(-1.0, 0.5),
            resolution_m: res,
            width: w,
            height: h,
            cells,
        })
    })
}

proptest! {
    #[test]
    fn segmentation_is_consistent(grid in grids()) {
        let s = segment(&grid, &SegmentConfig::default());
        prop_assert_eq!(s.labels.len(), grid.cells.len());
        for (i, label) in s.labels.iter().enumerate() {
            let Some(id) = label else { continue };
            prop_assert_eq!(grid.cells[i], CellState::Free);
            let c = grid.center_of(i % grid.width, i / grid.width);
            // Its own outline holds it (a room inside another's outline is still inside that
            // one's too, so `room_at` may name the outer room).
            let room = s.graph.rooms.iter().find(|r| r.id == *id).unwrap();
            prop_assert!(room.contains(c));
        }
        let again = relabel(&s, s.clone());
        prop_assert_eq!(&again, &s);
        let _ = garvey_maps::score::score(&s, &grid, &s.graph);
    }
}
