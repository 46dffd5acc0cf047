//! How well garvey finds rooms in the map a robot would have: for each seeded building,
//! the simulator's robot map (rasterised, with SLAM-like defects) is segmented and scored
//! against the generator's rooms and doorways (garvey-maps' `score`). Behind
//! `garvey map eval`.

use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_maps::robot_map::RobotMapDefects;
use garvey_maps::score::{SegmentationScore, score};
use garvey_maps::{SegmentConfig, segment};
use garvey_sim::generate::{BuildingSpec, generate};
use garvey_sim::map_source::robot_grid;
use garvey_sim::plugin::MAP_RESOLUTION_M;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One building's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedScore {
    /// The building's seed.
    pub seed: u64,
    /// Its score.
    pub score: SegmentationScore,
}

/// Scores over a range of buildings, and their means.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentationSummary {
    /// Apartment or office.
    pub building: BuildingKind,
    /// The defects the robot maps had.
    pub defects: RobotMapDefects,
    /// Mean fraction of the true floor assigned to the right room.
    pub area_correct: f32,
    /// Fraction of all true doorways found (pooled over buildings).
    pub doorway_recall: f32,
    /// Fraction of all true rooms split in two or merged (pooled over buildings).
    pub split_or_merged: f32,
    /// Each building.
    pub seeds: Vec<SeedScore>,
}

/// Generates building `seed`, makes its robot map and scores the rooms found in it.
pub fn score_building(
    kind: BuildingKind,
    seed: u64,
    defects: &RobotMapDefects,
    config: &SegmentConfig,
    taxonomy: &Taxonomy,
) -> Result<SegmentationScore, String> {
    let world = generate(&BuildingSpec::new(kind, seed), taxonomy)
        .map_err(|e| format!("building seed {seed}: {e}"))?;
    let truth = world.floor_map(MAP_RESOLUTION_M);
    let mut grid = robot_grid(&truth, defects, seed);
    // As every map handed to garvey is (`garvey_maps::holes`).
    garvey_maps::holes::fill_small_holes(&mut grid, garvey_maps::holes::MAX_HOLE_M2);
    let found = segment(&grid, config);
    Ok(score(&found, &truth.grid, &truth.rooms))
}

/// [`score_building`] for every seed, in parallel, and the means.
pub fn score_buildings(
    kind: BuildingKind,
    seeds: &[u64],
    defects: &RobotMapDefects,
    config: &SegmentConfig,
    taxonomy: &Taxonomy,
) -> Result<SegmentationSummary, String> {
    let seeds: Vec<SeedScore> = seeds
        .par_iter()
        .map(|&seed| {
            score_building(kind, seed, defects, config, taxonomy)
                .map(|score| SeedScore { seed, score })
        })
        .collect::<Result<_, _>>()?;
    let n = seeds.len().max(1) as f32;
    let area_correct = seeds.iter().map(|s| s.score.area_correct).sum::<f32>() / n;
    let (mut doors, mut found, mut rooms, mut bad) = (0.0, 0.0, 0.0, 0.0);
    for s in &seeds {
        let t = s.score.truth_rooms as f32;
        rooms += t;
        bad += s.score.split_or_merged * t;
        let d = s.score.truth_doorways as f32;
        doors += d;
        found += s.score.doorway_recall * d;
    }
    Ok(SegmentationSummary {
        building: kind,
        defects: defects.clone(),
        area_correct,
        doorway_recall: if doors > 0.0 { found / doors } else { 1.0 },
        split_or_merged: if rooms > 0.0 { bad / rooms } else { 0.0 },
        seeds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perfect_apartment_map_segments_into_its_rooms() {
        let taxonomy = Taxonomy::embedded();
        let summary = score_buildings(
            BuildingKind::Apartment,
            &[100_001, 100_002],
            &RobotMapDefects::default(),
            &SegmentConfig::default(),
            &taxonomy,
        )
        .unwrap();
        assert_eq!(summary.seeds.len(), 2);
        assert!(summary.area_correct > 0.8, "{summary:#?}");
        assert!(summary.doorway_recall > 0.7, "{summary:#?}");
    }
}
