//! A ground-truth scene "classifier" (`scene = "oracle"`): the baseline that shows what
//! the search does with perfect room recognition. A room's belief stays uniform until the
//! robot has observed it (it is inside, or a detected object stands in it); from then on
//! it is the true class with probability `confidence`, the rest spread evenly.
//!
//! It spawns `Room` entities with `SceneBelief` for every room of the floor map when no
//! other plugin has, and learns the true classes by generating the mission's world (the
//! generator is deterministic per building and seed).

use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    BuildingTruth, DetectedObject, FloorMap, Robot, RobotPose, Room, RoomId, SceneBelief,
};
use garvey_core::plugin::{Plugin, PluginRegistry};
use garvey_core::taxonomy::{SceneClassId, Taxonomy};
use garvey_core::{App, CoreError, Stage};
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Settings of the scene oracle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneOracleConfig {
    /// Probability given to the true class once a room is observed.
    pub confidence: f32,
}

impl Default for SceneOracleConfig {
    fn default() -> Self {
        Self { confidence: 0.95 }
    }
}

/// The true classes and settings.
#[derive(Resource, Debug, Clone)]
pub struct TrueRoomScenes {
    /// The generated building.
    pub building: BuildingTruth,
    /// True scene class per room of the robot's map, by the map's ids (filled when the
    /// rooms are spawned: a map garvey segmented itself has ids of its own).
    pub scenes: BTreeMap<RoomId, SceneClassId>,
    /// Settings.
    pub config: SceneOracleConfig,
}

/// The plugin.
pub struct SceneOraclePlugin {
    /// Settings.
    pub config: SceneOracleConfig,
}

/// Registers `oracle` under the role `scene`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register("scene", "oracle", |s| {
        let config: SceneOracleConfig = s.parse()?;
        if !(0.0..=1.0).contains(&config.confidence) {
            return Err(CoreError::Invalid {
                origin: format!("{} [plugins.scene]", s.origin),
                message: format!("confidence must be within 0..1, got {}", config.confidence),
            });
        }
        Ok(Box::new(SceneOraclePlugin { config }) as Box<dyn Plugin>)
    });
}

impl Plugin for SceneOraclePlugin {
    fn name(&self) -> &str {
        "scene-oracle"
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let world = crate::episode::world_for_plugin(app, "scene-oracle")?;
        app.insert_resource(TrueRoomScenes {
            building: world.truth(),
            scenes: BTreeMap::new(),
            config: self.config,
        });
        app.add_systems(Stage::Understand, reveal_scenes);
        Ok(())
    }
}

/// The oracle's belief for a room of class `truth` among `n` classes.
pub fn oracle_belief(truth: SceneClassId, n: usize, confidence: f32) -> Vec<f32> {
    let rest = if n > 1 {
        (1.0 - confidence) / (n - 1) as f32
    } else {
        0.0
    };
    (0..n)
        .map(|i| {
            if i == truth.0 as usize {
                confidence
            } else {
                rest
            }
        })
        .collect()
}

fn reveal_scenes(
    mut commands: Commands,
    mut truth: ResMut<TrueRoomScenes>,
    taxonomy: Res<Taxonomy>,
    map: Option<Res<FloorMap>>,
    robots: Query<&RobotPose, With<Robot>>,
    objects: Query<&DetectedObject>,
    mut rooms: Query<(&Room, &mut SceneBelief)>,
) {
    let Some(map) = map else { return };
    let n = taxonomy.num_scenes();
    if rooms.is_empty() {
        let scenes = map.rooms.rooms.iter().filter_map(|r| {
            let plan = truth.building.room_matching(r)?;
            Some((r.id, plan.scene))
        });
        truth.scenes = scenes.collect();
        for r in &map.rooms.rooms {
            commands.spawn((
                Room {
                    id: r.id,
                    polygon: r.polygon.clone(),
                },
                SceneBelief::uniform(n),
            ));
        }
        return;
    }
    let mut observed: Vec<RoomId> = robots
        .iter()
        .filter_map(|p| map.rooms.room_at(Vec2::new(p.0.x, p.0.y)))
        .collect();
    observed.extend(objects.iter().filter_map(|o| {
        o.room.or_else(|| {
            map.rooms
                .room_of_object(Vec2::new(o.bbox.center.x, o.bbox.center.y))
        })
    }));
    for (room, mut belief) in &mut rooms {
        if belief.frames > 0 || !observed.contains(&room.id) {
            continue;
        }
        if let Some(&scene) = truth.scenes.get(&room.id) {
            *belief = SceneBelief {
                probabilities: oracle_belief(scene, n, truth.config.confidence),
                evidence: 1.0,
                frames: 1,
                settled: Some(scene),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oracle_belief_sums_to_one_and_peaks_at_the_truth() {
        let b = oracle_belief(SceneClassId(3), 21, 0.95);
        assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!(b[3], 0.95);
    }
}
