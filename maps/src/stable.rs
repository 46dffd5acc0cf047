//! Room ids that stay put while the map grows: a new segmentation's rooms take the ids of
//! the previous rooms they overlap most, one to one, and rooms that match none get ids
//! never used before.

use crate::Segmentation;
use garvey_core::ecs::RoomId;
use std::collections::HashMap;

/// `next` with its rooms renamed after `previous`'s: pairs (old room, new room) are taken
/// greatest cell overlap first, each room at most once; a new room left unpaired gets a
/// fresh id from `previous.next_id` up. Cells are matched by their centres' map points,
/// so the grid may have grown or moved its origin. A room split in two keeps its id on the
/// larger part; two merged rooms keep the id of the one overlapping more.
pub fn relabel(previous: &Segmentation, mut next: Segmentation) -> Segmentation {
    let overlap = overlaps(previous, &next);
    let mut pairs: Vec<((RoomId, RoomId), usize)> = overlap.into_iter().collect();
    pairs.sort_unstable_by_key(|&((old, new), n)| (std::cmp::Reverse(n), old, new));
    let mut rename: HashMap<RoomId, RoomId> = HashMap::new();
    let mut taken: Vec<RoomId> = Vec::new();
    for ((old, new), _) in pairs {
        if !rename.contains_key(&new) && !taken.contains(&old) {
            rename.insert(new, old);
            taken.push(old);
        }
    }
    let mut fresh = previous
        .next_id
        .max(max_id(previous).map_or(0, |m| m.0 + 1));
    let mut ids: Vec<RoomId> = next.graph.rooms.iter().map(|r| r.id).collect();
    ids.sort_unstable();
    for id in ids {
        rename.entry(id).or_insert_with(|| {
            fresh += 1;
            RoomId(fresh - 1)
        });
    }
    apply(&mut next, &rename);
    next.next_id = fresh;
    next
}

/// Cells shared by each (previous room, next room) pair.
fn overlaps(previous: &Segmentation, next: &Segmentation) -> HashMap<(RoomId, RoomId), usize> {
    let mut counts = HashMap::new();
    for (i, label) in next.labels.iter().enumerate() {
        let Some(new) = label else { continue };
        let (x, y) = (i % next.width, i / next.width);
        let p = next.origin + (glam::Vec2::new(x as f32, y as f32) + 0.5) * next.resolution_m;
        if let Some(old) = previous.label_at(p) {
            *counts.entry((old, *new)).or_default() += 1;
        }
    }
    counts
}

/// The largest id in use.
fn max_id(s: &Segmentation) -> Option<RoomId> {
    s.graph.rooms.iter().map(|r| r.id).max()
}

/// Renames labels, rooms and doorways; rooms end sorted by id.
fn apply(s: &mut Segmentation, rename: &HashMap<RoomId, RoomId>) {
    let to = |id: &mut RoomId| *id = rename[id];
    s.labels.iter_mut().flatten().for_each(to);
    s.graph.rooms.iter_mut().for_each(|r| to(&mut r.id));
    for d in &mut s.graph.doorways {
        to(&mut d.a);
        to(&mut d.b);
    }
    s.graph.rooms.sort_by_key(|r| r.id);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::tests::{carve, fill, two_rooms};
    use crate::{SegmentConfig, segment};
    use garvey_core::ecs::CellState;
    use glam::Vec2;

    fn ids_at(s: &Segmentation, points: &[Vec2]) -> Vec<Option<RoomId>> {
        points.iter().map(|&p| s.label_at(p)).collect()
    }

    #[test]
    fn revealing_a_second_room_keeps_the_first_id() {
        let cfg = SegmentConfig::default();
        let mut half = two_rooms();
        fill(&mut half, [0.0, 0.0, 3.2, 3.4], CellState::Unknown);
        let first = segment(&half, &cfg);
        assert_eq!(first.graph.rooms.len(), 1);
        let right_id = first.label_at(Vec2::new(5.0, 1.0)).unwrap();
        let grown = relabel(&first, segment(&two_rooms(), &cfg));
        assert_eq!(grown.label_at(Vec2::new(5.0, 1.0)), Some(right_id));
        let left = grown.label_at(Vec2::new(1.0, 1.0)).unwrap();
        assert!(left.0 >= first.next_id, "fresh id {left:?}");
        assert_eq!(grown.next_id, left.0 + 1);
        let d = &grown.graph.doorways[0];
        assert!([d.a, d.b].contains(&right_id) && [d.a, d.b].contains(&left));
    }

    #[test]
    fn ids_retired_by_a_merge_are_not_reused() {
        let cfg = SegmentConfig::default();
        let split = segment(&two_rooms(), &cfg);
        let points = [Vec2::new(1.0, 1.0), Vec2::new(5.0, 1.0)];
        let before = ids_at(&split, &points);
        // The wall comes down: one room, which keeps one of the two ids.
        let open = carve(6.5, 3.4, &[[0.2, 0.2, 6.3, 3.2]]);
        let merged = relabel(&split, segment(&open, &cfg));
        let id = merged.label_at(points[0]).unwrap();
        assert!(before.contains(&Some(id)));
        assert_eq!(merged.next_id, 2);
        // The wall goes back up: one side takes the kept id, the other a new one.
        let again = relabel(&merged, segment(&two_rooms(), &cfg));
        let after = ids_at(&again, &points);
        assert!(after.contains(&Some(id)));
        assert!(after.contains(&Some(RoomId(2))), "{after:?}");
        assert_eq!(again.next_id, 3);
    }

    #[test]
    fn unchanged_map_keeps_every_id() {
        let cfg = SegmentConfig::default();
        let s = segment(&two_rooms(), &cfg);
        assert_eq!(relabel(&s, s.clone()), s);
    }
}
