//! A segmentation scored against the true rooms of a map, over its free cells.
//!
//! Every free cell of the truth grid belongs to the first truth room whose polygon holds
//! its centre (or to none) and to the found room at that point (or to none). From those:
//! - **matching**: truth and found rooms are paired one to one, greedily by IoU over free
//!   cells (the pair of highest IoU first, then the highest among rooms still unpaired;
//!   pairs with no shared cell are never made);
//! - **`area_correct`**: the fraction of the truth rooms' free cells whose found room is the
//!   one their truth room is paired with;
//! - **`doorway_recall`**: the fraction of truth doorways matched by a found doorway whose
//!   centre lies within [`ScoreConfig::doorway_tolerance_m`] and that joins the two found
//!   rooms paired with the truth doorway's two rooms;
//! - **`split_or_merged`**: the fraction of truth rooms that were split (at least two found
//!   rooms each hold at least [`ScoreConfig::cover_fraction`] of its free cells) or merged
//!   (some found room holds at least that fraction of its free cells and of another truth
//!   room's).

use crate::Segmentation;
use garvey_core::ecs::{CellState, OccupancyGrid, RoomGraph, RoomId};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Tolerances of [`score_with`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScoreConfig {
    /// A found doorway this close to a truth doorway's centre can match it. Metres.
    pub doorway_tolerance_m: f32,
    /// Share of a truth room's free cells that counts as covering it, for splits and merges.
    pub cover_fraction: f32,
}

impl Default for ScoreConfig {
    fn default() -> Self {
        Self {
            doorway_tolerance_m: 0.6,
            cover_fraction: 0.2,
        }
    }
}

/// One truth room and the found room paired with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomMatch {
    /// The truth room.
    pub truth: RoomId,
    /// The found room.
    pub found: RoomId,
    /// Their IoU over free cells.
    pub iou: f32,
}

/// How well a segmentation matches the truth (definitions in the module's documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentationScore {
    /// Fraction of the truth rooms' free floor in the right found room.
    pub area_correct: f32,
    /// Fraction of truth doorways found.
    pub doorway_recall: f32,
    /// Fraction of truth rooms split or merged.
    pub split_or_merged: f32,
    /// Truth rooms.
    pub truth_rooms: usize,
    /// Truth doorways.
    pub truth_doorways: usize,
    /// Found rooms.
    pub found_rooms: usize,
    /// The pairs, by truth id.
    pub matches: Vec<RoomMatch>,
}

/// [`score_with`] with the default tolerances.
pub fn score(
    found: &Segmentation,
    truth_grid: &OccupancyGrid,
    truth: &RoomGraph,
) -> SegmentationScore {
    score_with(found, truth_grid, truth, &ScoreConfig::default())
}

/// Scores `found` against `truth` over the free cells of `truth_grid` (found rooms are
/// looked up by map point, so `found` may be of another grid, such as a degraded one).
pub fn score_with(
    found: &Segmentation,
    truth_grid: &OccupancyGrid,
    truth: &RoomGraph,
    config: &ScoreConfig,
) -> SegmentationScore {
    let table = Overlap::count(found, truth_grid, truth);
    let matches = table.greedy_matches();
    let pair: HashMap<RoomId, RoomId> = matches.iter().map(|m| (m.truth, m.found)).collect();
    let correct: usize = matches.iter().map(|m| table.shared(m.truth, m.found)).sum();
    let truth_cells: usize = table.truth_area.values().sum();
    SegmentationScore {
        area_correct: ratio(correct, truth_cells),
        doorway_recall: doorway_recall(found, truth, &pair, config.doorway_tolerance_m),
        split_or_merged: ratio(
            table.split_or_merged(config.cover_fraction),
            truth.rooms.len(),
        ),
        truth_rooms: truth.rooms.len(),
        truth_doorways: truth.doorways.len(),
        found_rooms: found.graph.rooms.len(),
        matches,
    }
}

/// `n / d`, 1 when there is nothing to count.
fn ratio(n: usize, d: usize) -> f32 {
    if d == 0 { 1.0 } else { n as f32 / d as f32 }
}

/// Free cells per truth room, per found room, and per (truth, found) pair.
struct Overlap {
    truth_area: HashMap<RoomId, usize>,
    found_area: HashMap<RoomId, usize>,
    shared: HashMap<(RoomId, RoomId), usize>,
}

impl Overlap {
    fn count(found: &Segmentation, grid: &OccupancyGrid, truth: &RoomGraph) -> Self {
        let mut o = Overlap {
            truth_area: truth.rooms.iter().map(|r| (r.id, 0)).collect(),
            found_area: HashMap::new(),
            shared: HashMap::new(),
        };
        for y in 0..grid.height {
            for x in 0..grid.width {
                if grid.get(x, y) != CellState::Free {
                    continue;
                }
                let c = grid.center_of(x, y);
                let (t, f) = (truth.room_at(c), found.label_at(c));
                t.into_iter()
                    .for_each(|t| *o.truth_area.entry(t).or_default() += 1);
                f.into_iter()
                    .for_each(|f| *o.found_area.entry(f).or_default() += 1);
                if let (Some(t), Some(f)) = (t, f) {
                    *o.shared.entry((t, f)).or_default() += 1;
                }
            }
        }
        o
    }

    fn shared(&self, t: RoomId, f: RoomId) -> usize {
        self.shared.get(&(t, f)).copied().unwrap_or(0)
    }

    fn iou(&self, t: RoomId, f: RoomId) -> f32 {
        let s = self.shared(t, f);
        let union = self.truth_area[&t] + self.found_area[&f] - s;
        ratio(s, union)
    }

    /// One-to-one pairs, highest IoU first.
    fn greedy_matches(&self) -> Vec<RoomMatch> {
        let mut candidates: Vec<RoomMatch> = self
            .shared
            .keys()
            .map(|&(truth, found)| RoomMatch {
                truth,
                found,
                iou: self.iou(truth, found),
            })
            .collect();
        candidates.sort_by(|a, b| {
            b.iou
                .total_cmp(&a.iou)
                .then((a.truth, a.found).cmp(&(b.truth, b.found)))
        });
        let mut out: Vec<RoomMatch> = Vec::new();
        for c in candidates {
            if out.iter().all(|m| m.truth != c.truth && m.found != c.found) {
                out.push(c);
            }
        }
        out.sort_by_key(|m| m.truth);
        out
    }

    /// Truth rooms split (two found rooms each covering `cover` of it) or merged (a found
    /// room covering `cover` of it and of another truth room).
    fn split_or_merged(&self, cover: f32) -> usize {
        let covers = |t: RoomId| {
            let area = self.truth_area[&t] as f32;
            self.shared
                .iter()
                .filter(move |((tt, _), n)| *tt == t && **n as f32 >= cover * area)
                .map(|((_, f), _)| *f)
        };
        let covering: HashMap<RoomId, Vec<RoomId>> = self
            .truth_area
            .keys()
            .map(|&t| (t, covers(t).collect()))
            .collect();
        covering
            .iter()
            .filter(|(t, founds)| {
                founds.len() >= 2
                    || founds
                        .iter()
                        .any(|f| covering.iter().any(|(o, fs)| o != *t && fs.contains(f)))
            })
            .count()
    }
}

/// Fraction of truth doorways with a found doorway near it between the paired rooms.
fn doorway_recall(
    found: &Segmentation,
    truth: &RoomGraph,
    pair: &HashMap<RoomId, RoomId>,
    tolerance_m: f32,
) -> f32 {
    let hit = truth
        .doorways
        .iter()
        .filter(|d| {
            let (Some(&a), Some(&b)) = (pair.get(&d.a), pair.get(&d.b)) else {
                return false;
            };
            found.graph.doorways.iter().any(|f| {
                let joins = (f.a == a && f.b == b) || (f.a == b && f.b == a);
                joins && f.center.distance(d.center) <= tolerance_m
            })
        })
        .count();
    ratio(hit, truth.doorways.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::tests::{carve, two_rooms};
    use crate::{SegmentConfig, segment};
    use garvey_core::ecs::{Doorway, RoomRegion};
    use glam::Vec2;

    fn rect(id: u16, x0: f32, y0: f32, x1: f32, y1: f32) -> RoomRegion {
        let v = |x, y| Vec2::new(x, y);
        RoomRegion {
            id: RoomId(id),
            polygon: vec![v(x0, y0), v(x1, y0), v(x1, y1), v(x0, y1)],
        }
    }

    fn truth() -> RoomGraph {
        RoomGraph {
            rooms: vec![rect(10, 0.0, 0.0, 3.25, 3.4), rect(11, 3.25, 0.0, 6.5, 3.4)],
            doorways: vec![Doorway {
                a: RoomId(10),
                b: RoomId(11),
                center: Vec2::new(3.25, 1.45),
                width_m: 0.9,
            }],
            floor_only: false,
        }
    }

    #[test]
    fn a_good_segmentation_scores_full_marks() {
        let g = two_rooms();
        let s = score(&segment(&g, &SegmentConfig::default()), &g, &truth());
        assert!(s.area_correct > 0.99, "{s:?}");
        assert_eq!(s.doorway_recall, 1.0);
        assert_eq!(s.split_or_merged, 0.0);
        assert_eq!((s.truth_rooms, s.found_rooms, s.matches.len()), (2, 2, 2));
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("area_correct"));
    }

    #[test]
    fn a_merge_is_counted_for_both_rooms() {
        let g = two_rooms();
        let open = carve(6.5, 3.4, &[[0.2, 0.2, 6.3, 3.2]]);
        let s = score(&segment(&open, &SegmentConfig::default()), &g, &truth());
        assert_eq!(s.split_or_merged, 1.0);
        assert_eq!(s.doorway_recall, 0.0);
        assert!((s.area_correct - 0.5).abs() < 0.02, "{s:?}");
    }

    #[test]
    fn a_split_is_counted() {
        // Truth: one room over the whole map; found: two.
        let g = two_rooms();
        let one = RoomGraph {
            rooms: vec![rect(0, 0.0, 0.0, 6.5, 3.4)],
            doorways: vec![],
            floor_only: false,
        };
        let s = score(&segment(&g, &SegmentConfig::default()), &g, &one);
        assert_eq!(s.split_or_merged, 1.0);
        assert_eq!(s.doorway_recall, 1.0, "no truth doorway to miss");
    }
}
