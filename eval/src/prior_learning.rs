//! Learning the scene priors: counting where each target lies in generated training worlds
//! and smoothing the counts into the tables of `assets/priors.toml`
//! ([`garvey_search::priors`] loads them). It reads the simulator's worlds ([`SimWorld`]),
//! which is why it lives here and not beside the loader; `garvey-learn-priors` runs it.
//!
//! The numbers are counted, never copied from the generator's placement table: see
//! [`garvey_search::priors`] for what each table means and how rows back off.

use garvey_core::taxonomy::{ObjectClassId, Taxonomy};
use garvey_search::priors::{FLOOR, PriorCounts, TargetPriorsTable};
use garvey_sim::world::SimWorld;
use std::collections::BTreeMap;

/// Counts where `target` lies in `worlds`.
pub fn count(worlds: &[SimWorld], taxonomy: &Taxonomy, target: ObjectClassId) -> PriorCounts {
    let mut counts = PriorCounts::default();
    for world in worlds {
        for room in &world.rooms {
            let scene = taxonomy.scene_name(room.scene).to_string();
            *counts.rooms.entry(scene.clone()).or_default() += 1;
            let targets: Vec<_> = world
                .objects
                .iter()
                .filter(|o| o.class == target && o.room == room.id)
                .collect();
            if !targets.is_empty() {
                *counts.rooms_with_target.entry(scene.clone()).or_default() += 1;
            }
            for t in targets {
                let support =
                    t.on.map(|s| world.object(s).class)
                        .filter(|c| taxonomy.object(*c).support)
                        .map_or(FLOOR.to_string(), |c| taxonomy.object_name(c).to_string());
                *counts
                    .support
                    .entry(scene.clone())
                    .or_default()
                    .entry(support)
                    .or_default() += 1;
            }
        }
    }
    counts
}

/// Adds `other` to `totals` (for counting in parallel chunks).
pub fn merge(totals: &mut PriorCounts, other: &PriorCounts) {
    for (k, v) in &other.rooms {
        *totals.rooms.entry(k.clone()).or_default() += v;
    }
    for (k, v) in &other.rooms_with_target {
        *totals.rooms_with_target.entry(k.clone()).or_default() += v;
    }
    for (scene, row) in &other.support {
        let mine = totals.support.entry(scene.clone()).or_default();
        for (k, v) in row {
            *mine.entry(k.clone()).or_default() += v;
        }
    }
}

/// Turns counts into smoothed probabilities over every scene class of the taxonomy.
///
/// `alpha` is the pseudo-count weight of the back-off distribution (1 is a good default).
pub fn to_priors(counts: &PriorCounts, taxonomy: &Taxonomy, alpha: f32) -> TargetPriorsTable {
    let scenes = taxonomy.scenes();
    let total_rooms: u32 = counts.rooms.values().sum();
    let total_with: u32 = counts.rooms_with_target.values().sum();
    let base_rate = (total_with as f32 + 0.5) / (total_rooms as f32 + 1.0);
    let get = |m: &BTreeMap<String, u32>, k: &str| m.get(k).copied().unwrap_or(0) as f32;

    let mut in_room = BTreeMap::new();
    let mut scene_given_target = BTreeMap::new();
    let sgt_norm = total_with as f32 + alpha;
    for s in scenes {
        let n = get(&counts.rooms, s);
        let w = get(&counts.rooms_with_target, s);
        in_room.insert(s.clone(), (w + alpha * base_rate) / (n + alpha));
        // Back off to the share of rooms of that class.
        let room_share = (n + 0.1) / (total_rooms as f32 + 0.1 * scenes.len() as f32);
        scene_given_target.insert(s.clone(), (w + alpha * room_share) / sgt_norm);
    }

    // Global support distribution over the taxonomy's support classes plus the floor.
    let mut support_names: Vec<String> = taxonomy
        .objects()
        .iter()
        .filter(|o| o.support)
        .map(|o| o.name.clone())
        .collect();
    support_names.push(FLOOR.to_string());
    let mut global: BTreeMap<String, f32> = BTreeMap::new();
    for row in counts.support.values() {
        for (k, v) in row {
            *global.entry(k.clone()).or_default() += *v as f32;
        }
    }
    let global_total: f32 = global.values().sum();
    let eps = 0.05;
    let back_off: BTreeMap<String, f32> = support_names
        .iter()
        .map(|k| {
            let c = global.get(k).copied().unwrap_or(0.0);
            (
                k.clone(),
                (c + eps) / (global_total + eps * support_names.len() as f32),
            )
        })
        .collect();
    let mut support = BTreeMap::new();
    for s in scenes {
        let row = counts.support.get(s);
        let n: f32 = row.map_or(0.0, |r| r.values().sum::<u32>() as f32);
        let probs: BTreeMap<String, f32> = support_names
            .iter()
            .map(|k| {
                let c = row.and_then(|r| r.get(k)).copied().unwrap_or(0) as f32;
                (k.clone(), (c + alpha * back_off[k]) / (n + alpha))
            })
            .collect();
        support.insert(s.clone(), probs);
    }
    TargetPriorsTable {
        in_room,
        scene_given_target,
        support,
        counts: Some(counts.clone()),
    }
}

/// Today's UTC date as YYYY-MM-DD (for provenance), from the system clock.
pub fn utc_date_today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::RoomId;
    use garvey_core::frames::Pose2;
    use garvey_core::geometry::OrientedBox;
    use garvey_core::mission::BuildingKind;
    use garvey_search::priors::{PriorsFile, Provenance};
    use garvey_sim::world::{RoomPlan, SimObject, SimObjectId};
    use glam::{Vec2, Vec3};

    /// A world with a kitchen (keys on the counter when `on_counter`) and a bedroom.
    fn world(tax: &Taxonomy, keys_in_kitchen: bool) -> SimWorld {
        let room = |id: u16, scene: &str, x: f32| RoomPlan {
            id: RoomId(id),
            scene: tax.scene_id(scene).unwrap(),
            min: Vec2::new(x, 0.0),
            max: Vec2::new(x + 4.0, 4.0),
        };
        let obj = |id: u32, class: &str, room: u16, on: Option<u32>| SimObject {
            id: SimObjectId(id),
            class: tax.object_id(class).unwrap(),
            room: RoomId(room),
            bbox: OrientedBox::new(Vec3::ONE, Vec3::ONE, 0.0),
            parts: vec![],
            support_top_m: None,
            on: on.map(SimObjectId),
        };
        let keys = if keys_in_kitchen {
            obj(2, "keys", 0, Some(0))
        } else {
            obj(2, "keys", 1, None)
        };
        SimWorld {
            seed: 0,
            kind: BuildingKind::Apartment,
            rooms: vec![room(0, "kitchen", 0.0), room(1, "bedroom", 4.0)],
            walls: vec![],
            doorways: vec![],
            objects: vec![obj(0, "counter", 0, None), obj(1, "bed", 1, None), keys],
            start: Pose2::default(),
            ceiling_m: 2.5,
        }
    }

    #[test]
    fn counting_matches_the_worlds() {
        let tax = Taxonomy::embedded();
        let keys = tax.object_id("keys").unwrap();
        let worlds = vec![world(&tax, true), world(&tax, true), world(&tax, false)];
        let c = count(&worlds, &tax, keys);
        assert_eq!(c.rooms["kitchen"], 3);
        assert_eq!(c.rooms_with_target["kitchen"], 2);
        assert_eq!(c.rooms_with_target["bedroom"], 1);
        assert_eq!(c.support["kitchen"]["counter"], 2);
        assert_eq!(c.support["bedroom"][FLOOR], 1);
        let table = to_priors(&c, &tax, 1.0);
        let p = table.resolve(&tax, "keys", "test").unwrap();
        let kitchen = tax.scene_id("kitchen").unwrap().0 as usize;
        let bedroom = tax.scene_id("bedroom").unwrap().0 as usize;
        assert!(p.in_room[kitchen] > p.in_room[bedroom]);
        let counter = tax.object_id("counter").unwrap();
        assert!(p.support[kitchen].surfaces[&counter] > 0.5);
        assert!(p.support[bedroom].floor > 0.4);
        // Every row sums to one after smoothing.
        for row in &p.support {
            let s: f32 = row.surfaces.values().sum::<f32>() + row.floor;
            assert!((s - 1.0).abs() < 1e-3);
        }
        // Round trip through TOML.
        let file = PriorsFile {
            provenance: Provenance::default(),
            targets: [("keys".to_string(), table)].into(),
        };
        let back = PriorsFile::from_toml_str(&file.to_toml_string(), "x").unwrap();
        assert_eq!(back.targets["keys"].counts, Some(c));
    }

    #[test]
    fn date_is_well_formed() {
        let d = utc_date_today();
        assert_eq!(d.len(), 10);
        assert!(d.starts_with("20"));
    }
}
