//! The target belief: where the lost thing is, over rooms and the support surfaces in them.
//!
//! Hypotheses: "on known surface s" for every support surface the robot has detected,
//! and per room "somewhere else in room r" (the floor, or a surface not yet discovered).
//! Their prior comes from the scene beliefs and the learned priors:
//! - P(room r) ∝ Σ_c P(target | c) P(c | evidence in r);
//! - P(on s | r) = P(class of s | r) / (number of known surfaces of that class in r);
//! - P(elsewhere in r | r) = 1 − Σ over the classes known in r of P(class | r).
//!
//! Negative evidence is a miss factor per hypothesis: 1 − (best detection probability any
//! frame achieved for it), from the detection model (distance, angle, occlusion, image
//! size). Repeated frames of the same view are strongly correlated, so the best look counts,
//! not the product of all looks. The posterior is prior × miss, renormalised, and is
//! recomputed from scratch whenever a scene belief changes, so room priors and negative
//! evidence never double count.

use crate::priors::ScenePriors;
use garvey_core::coverage::CoverageGrid;
use garvey_core::detection_model::{CameraView, DetectionModel};
pub use garvey_core::ecs::SurfaceHypothesis;
use garvey_core::ecs::{ObjectId, RoomId};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::ObjectClassId;
use glam::Vec2;
use std::collections::BTreeMap;

/// The posterior at one moment.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BeliefSnapshot {
    /// P(target in room), summing to one over rooms.
    pub rooms: BTreeMap<RoomId, f32>,
    /// P(target on surface).
    pub surfaces: BTreeMap<ObjectId, f32>,
    /// P(target elsewhere in room: floor or undiscovered surfaces).
    pub elsewhere: BTreeMap<RoomId, f32>,
    /// The part of `elsewhere` on surfaces not yet discovered.
    pub undiscovered: BTreeMap<RoomId, f32>,
    /// P(no detection so far) under the prior: how much the evidence has ruled out is
    /// 1 minus this.
    pub evidence: f32,
}

/// Surfaces and negative evidence; the rest comes from scene beliefs and coverage.
#[derive(Debug, Clone, Default)]
pub struct TargetBeliefModel {
    /// Known surfaces.
    pub surfaces: BTreeMap<ObjectId, SurfaceHypothesis>,
}

/// The miss factor of a part of a room seen to `fraction` (floor coverage, or the share of
/// the floor that was in view for undiscovered surfaces), never quite zero.
pub fn elsewhere_miss(fraction: f32) -> f32 {
    (1.0 - fraction).clamp(0.02, 1.0)
}

impl TargetBeliefModel {
    /// Adds or updates a surface (its box may be refined by fusion); keeps its evidence.
    /// `surface_max_m` is its class's (the taxonomy's).
    pub fn upsert_surface(
        &mut self,
        id: ObjectId,
        room: RoomId,
        class: ObjectClassId,
        bbox: OrientedBox,
        surface_max_m: Option<f32>,
    ) {
        let e = self.surfaces.entry(id).or_insert(SurfaceHypothesis {
            room,
            class,
            bbox,
            best_pd: 0.0,
            surface_max_m,
        });
        e.room = room;
        e.class = class;
        e.bbox = bbox;
    }

    /// Folds in one frame with no target detection: every surface's best look improves
    /// to this frame's detection probability when higher.
    pub fn observe_without_target(
        &mut self,
        camera: &CameraView,
        depth_m: Option<&[f32]>,
        model: &DetectionModel,
    ) {
        let cam = camera.position();
        for s in self.surfaces.values_mut() {
            let c = s.bbox.center;
            if Vec2::new(c.x - cam.x, c.y - cam.y).length() > model.max_range_m + 1.0 {
                continue;
            }
            let pd = s.detection_probability(camera, depth_m, model);
            s.best_pd = s.best_pd.max(pd);
        }
    }

    /// Doubts the negative evidence: every surface's best detection probability is scaled
    /// by `keep` (see [`garvey_core::coverage::CoverageGrid::forget`]).
    pub fn forget(&mut self, keep: f32) {
        for s in self.surfaces.values_mut() {
            s.best_pd *= keep.clamp(0.0, 1.0);
        }
    }

    /// The posterior given the current scene beliefs (`None`: not yet observed = uniform)
    /// and coverage.
    pub fn posterior(
        &self,
        priors: &ScenePriors,
        rooms: &[RoomId],
        scene_beliefs: &BTreeMap<RoomId, Vec<f32>>,
        coverage: &CoverageGrid,
    ) -> BeliefSnapshot {
        let n_scenes = priors.in_room.len();
        let uniform = vec![1.0 / n_scenes as f32; n_scenes];
        let mut room_w: BTreeMap<RoomId, f32> = rooms
            .iter()
            .map(|r| {
                let b = scene_beliefs.get(r).unwrap_or(&uniform);
                (*r, priors.room_likelihood(b).max(1e-6))
            })
            .collect();
        let total: f32 = room_w.values().sum();
        for w in room_w.values_mut() {
            *w /= total;
        }
        // Count known surfaces per (room, class) to split each class's mass.
        let mut per_class: BTreeMap<(RoomId, ObjectClassId), usize> = BTreeMap::new();
        for s in self.surfaces.values() {
            *per_class.entry((s.room, s.class)).or_default() += 1;
        }
        let mut snap = BeliefSnapshot::default();
        let mut z = 0.0;
        for (&r, &pr) in &room_w {
            let b = scene_beliefs.get(&r).unwrap_or(&uniform);
            let mut known_mass = 0.0;
            for (&(room, class), _) in
                per_class.range((r, ObjectClassId(0))..=(r, ObjectClassId(u16::MAX)))
            {
                debug_assert_eq!(room, r);
                known_mass += priors.support_probability(b, Some(class));
            }
            // The floor part is ruled out as well as the floor has been seen for a target;
            // undiscovered surfaces as far as the room has been in view at all (furniture
            // in view is detected).
            let floor = priors.support_probability(b, None);
            let floor_post = pr * floor * elsewhere_miss(coverage.room_coverage(r));
            let undiscovered = pr
                * (1.0 - known_mass - floor).max(0.0)
                * elsewhere_miss(coverage.room_seen_fraction(r));
            snap.elsewhere.insert(r, floor_post + undiscovered);
            snap.undiscovered.insert(r, undiscovered);
            z += floor_post + undiscovered;
        }
        for (id, s) in &self.surfaces {
            let Some(&pr) = room_w.get(&s.room) else {
                continue;
            };
            let b = scene_beliefs.get(&s.room).unwrap_or(&uniform);
            let n = per_class[&(s.room, s.class)] as f32;
            let prior = pr * priors.support_probability(b, Some(s.class)) / n;
            let post = prior * (1.0 - s.best_pd).max(0.0);
            snap.surfaces.insert(*id, post);
            z += post;
        }
        snap.evidence = z;
        let z = z.max(1e-12);
        for v in snap
            .elsewhere
            .values_mut()
            .chain(snap.undiscovered.values_mut())
        {
            *v /= z;
        }
        for v in snap.surfaces.values_mut() {
            *v /= z;
        }
        for r in rooms {
            snap.rooms
                .insert(*r, snap.elsewhere.get(r).copied().unwrap_or(0.0));
        }
        for (id, s) in &self.surfaces {
            if let Some(v) = snap.rooms.get_mut(&s.room) {
                *v += snap.surfaces[id];
            }
        }
        snap
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::priors::{PriorsFile, PriorsOverride};
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};
    use garvey_core::taxonomy::Taxonomy;
    use glam::Vec3;

    fn priors(tax: &Taxonomy) -> ScenePriors {
        // Hand-made: keys are in kitchens (on counters) much more than in bedrooms.
        let mut table = PriorsFile::embedded().unwrap().targets["keys"].clone();
        table.apply(&PriorsOverride {
            in_room: [("kitchen".to_string(), 0.8), ("bedroom".to_string(), 0.1)].into(),
            support: [
                (
                    "kitchen".to_string(),
                    [("counter".to_string(), 0.9), ("floor".to_string(), 0.1)].into(),
                ),
                (
                    "bedroom".to_string(),
                    [("night_stand".to_string(), 0.5), ("floor".to_string(), 0.5)].into(),
                ),
            ]
            .into(),
            ..Default::default()
        });
        table.resolve(tax, "keys", "test").unwrap()
    }

    fn one_hot(tax: &Taxonomy, scene: &str) -> Vec<f32> {
        let mut v = vec![0.0; tax.num_scenes()];
        v[tax.scene_id(scene).unwrap().0 as usize] = 1.0;
        v
    }

    #[test]
    fn scene_beliefs_shift_room_probabilities() {
        let tax = Taxonomy::embedded();
        let p = priors(&tax);
        let map = garvey_core::testing::two_room_map();
        let cov = CoverageGrid::new(&map, 0.2);
        let model = TargetBeliefModel::default();
        let rooms = [RoomId(0), RoomId(1)];
        let beliefs: BTreeMap<_, _> = [
            (RoomId(0), one_hot(&tax, "kitchen")),
            (RoomId(1), one_hot(&tax, "bedroom")),
        ]
        .into();
        let snap = model.posterior(&p, &rooms, &beliefs, &cov);
        assert!(
            (snap.rooms[&RoomId(0)] - 0.8 / 0.9).abs() < 1e-3,
            "{snap:?}"
        );
        let total: f32 = snap.rooms.values().sum();
        assert!((total - 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_surface_seen_well_without_a_detection_loses_mass() {
        let tax = Taxonomy::embedded();
        let p = priors(&tax);
        let map = garvey_core::testing::two_room_map();
        let cov = CoverageGrid::new(&map, 0.2);
        let mut model = TargetBeliefModel::default();
        let counter = tax.object_id("counter").unwrap();
        model.upsert_surface(
            ObjectId(1),
            RoomId(0),
            counter,
            OrientedBox::new(Vec3::new(3.0, 2.0, 0.375), Vec3::new(0.8, 0.8, 0.75), 0.0),
            None,
        );
        let rooms = [RoomId(0), RoomId(1)];
        let beliefs: BTreeMap<_, _> = [
            (RoomId(0), one_hot(&tax, "kitchen")),
            (RoomId(1), one_hot(&tax, "bedroom")),
        ]
        .into();
        let before = model.posterior(&p, &rooms, &beliefs, &cov);
        assert!(before.surfaces[&ObjectId(1)] > 0.5, "{before:?}");
        // Look at it from close by (camera 0.6 m from its centre), tilted down.
        let cam = CameraView {
            intrinsics: CameraIntrinsics::zed2_like(320, 240),
            map_from_optical: CameraFrames::new(
                Pose2::new(2.1, 2.0, 0.0),
                &CameraMount::default(),
                0.0,
                -0.6,
            )
            .map_from_optical(),
        };
        model.observe_without_target(&cam, None, &DetectionModel::default());
        let pd = model.surfaces[&ObjectId(1)].best_pd;
        assert!(pd > 0.4, "seen well: {pd}");
        let after = model.posterior(&p, &rooms, &beliefs, &cov);
        // Bayes: the unnormalised mass shrinks by exactly (1 - pd); the normalised one shrinks.
        let unnorm = |b: &BeliefSnapshot| b.surfaces[&ObjectId(1)] * b.evidence;
        assert!(
            (unnorm(&after) / unnorm(&before) - (1.0 - pd)).abs() < 1e-4,
            "{after:?}"
        );
        assert!(after.surfaces[&ObjectId(1)] < before.surfaces[&ObjectId(1)]);
        assert!(after.rooms[&RoomId(1)] > before.rooms[&RoomId(1)]);
        assert!(after.evidence < before.evidence);
        // Looking away from it changes nothing.
        let away = CameraView {
            map_from_optical: CameraFrames::new(
                Pose2::new(2.1, 2.0, std::f32::consts::PI),
                &CameraMount::default(),
                0.0,
                -0.6,
            )
            .map_from_optical(),
            ..cam
        };
        let mut m2 = model.clone();
        m2.observe_without_target(&away, None, &DetectionModel::default());
        assert_eq!(m2.surfaces[&ObjectId(1)].best_pd, pd);
    }
}
