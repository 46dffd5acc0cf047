//! What every search policy is offered: the candidate actions (go to a room's vantage
//! pose and look around, go to a surface and inspect it, look around from here), each
//! with its pose, travel distance, dwell and, when the policy asks for it, its expected
//! gain from the target belief and the detection model. The policies that choose among
//! them are in [`crate::policies`].
//!
//! Every policy is first offered a look around from where the chair stands (`LookHere`);
//! a policy whose [`ActionOffer::look_here_again`] is set is offered one again wherever it
//! has not looked from yet.

use crate::belief::{BeliefSnapshot, SurfaceHypothesis, TargetBeliefModel};
use garvey_core::ActionOffer;
use garvey_core::coverage::CoverageGrid;
use garvey_core::detection_model::DetectionModel;
use garvey_core::ecs::{Doorway, ObjectId, RoomGraph, RoomId, RoomRegion};
use garvey_core::frames::{CameraMount, Pose2};
use garvey_nav::nav_grid::{DistanceField, NavGrid};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub use garvey_core::ecs::{ActionKind, Candidate};

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Actions looked ahead (1 = greedy).
    pub horizon: usize,
    /// Average travel speed used for costs, m/s (below the cruise speed: turns, ramps).
    pub travel_mps: f32,
    /// Seconds added per action for turning and settling.
    pub overhead_s: f32,
    /// Dwell of a look-around with a pan-tilt camera, seconds.
    pub look_around_s: f32,
    /// Dwell of a look-around when the camera is fixed (the base turns), seconds.
    pub look_around_fixed_s: f32,
    /// Dwell of a surface inspection, seconds.
    pub inspect_s: f32,
    /// Look around from where the chair stands (`LookHere`): first, and for `indirect`
    /// later where the gain says so. Off, only vantage poses are looked around from.
    pub look_here: bool,
    /// Actions with less gain than this are not worth doing (indirect).
    pub min_gain: f32,
    /// At most this many look-arounds per room.
    pub max_looks_per_room: u32,
    /// At most this many inspections per surface.
    pub max_inspections: u32,
    /// Distance from a surface's edge to inspect it from, metres (on top of clearance).
    pub inspect_standoff_m: f32,
    /// From a side other than those an inspection found hidden, the model's promise is
    /// scaled by the surface's record (how it was seen against the expectation) or by
    /// this, whichever is more: another side is worth a look, but it often shows the
    /// same clutter (1 would take the model at its word again).
    pub hidden_side_promise: f32,
    /// Radius around a vantage pose assumed well seen by a look-around, metres.
    pub look_radius_m: f32,
    /// Candidates kept for the horizon search.
    pub beam: usize,
    /// Where the chair stops to turn in place (vantage, inspection poses), base_link
    /// keeps this from obstacles when the room allows: the footprint's half diagonal
    /// (0.65 m for 1.1 × 0.7 m) plus a margin, metres.
    pub turn_clearance_m: f32,
}

impl PlannerConfig {
    /// How long a look-around dwells: the pan-tilt sweeps in `look_around_s`; a fixed
    /// camera turns the whole chair, in `look_around_fixed_s`.
    pub fn look_around_dwell_s(&self, pan_tilt: bool) -> f32 {
        if pan_tilt {
            self.look_around_s
        } else {
            self.look_around_fixed_s
        }
    }
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            horizon: 2,
            travel_mps: 0.5,
            overhead_s: 2.0,
            look_around_s: 5.0,
            look_around_fixed_s: 11.0,
            inspect_s: 1.5,
            look_here: true,
            min_gain: 0.0005,
            max_looks_per_room: 2,
            max_inspections: 3,
            inspect_standoff_m: 0.25,
            hidden_side_promise: 0.25,
            look_radius_m: 4.0,
            beam: 8,
            turn_clearance_m: 0.72,
        }
    }
}

/// The vantage pose of a room: a drivable cell inside it, reachable, far from obstacles
/// (with room to turn in place, `turn_clearance_m`, when the room has any) and near its
/// middle. Facing the room's centroid.
pub fn vantage_pose(
    nav: &NavGrid,
    reach: &DistanceField,
    room: &RoomRegion,
    turn_clearance_m: f32,
) -> Option<Pose2> {
    let centroid = room.centroid();
    let (lo, hi) = room.polygon.iter().fold(
        (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let size = (hi - lo).length().max(1.0);
    let mut best: Option<(f32, Vec2)> = None;
    let step = (0.1 / nav.resolution_m).max(1.0) as usize;
    let c0 = nav.cell_of(lo.max(nav.origin))?;
    let c1 = nav.cell_of(hi.min(
        nav.origin + Vec2::new(nav.width as f32, nav.height as f32) * nav.resolution_m - 1e-3,
    ))?;
    for y in (c0.1..=c1.1).step_by(step) {
        for x in (c0.0..=c1.0).step_by(step) {
            let p = nav.center_of((x, y));
            if !room.contains(p) || !nav.is_drivable((x, y)) || reach.to_cell((x, y)).is_none() {
                continue;
            }
            let free = nav.obstacle_distance((x, y));
            let cramped = if free < turn_clearance_m { 2.0 } else { 0.0 };
            let score = free.min(1.0) - 1.5 * p.distance(centroid) / size - cramped;
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, p));
            }
        }
    }
    best.map(|(_, p)| {
        let d = centroid - p;
        Pose2::new(
            p.x,
            p.y,
            if d.length() > 0.1 {
                d.y.atan2(d.x)
            } else {
                0.0
            },
        )
    })
}

/// Fallback vantage poses of a room for a chair that cannot reach its vantage pose (a
/// room packed with desks): just inside each of its doorways, facing in, deepest first
/// (from there the pan-tilt still sweeps most of the room). Only drivable cells.
pub fn door_entry_poses(nav: &NavGrid, room: &RoomRegion, doorways: &[Doorway]) -> Vec<Pose2> {
    let mut out = Vec::new();
    for d in doorways.iter().filter(|d| d.a == room.id || d.b == room.id) {
        // Which way is in: the axis direction whose point a little past the door is in
        // the room.
        let Some(inward) = [Vec2::X, -Vec2::X, Vec2::Y, -Vec2::Y]
            .into_iter()
            .find(|n| room.contains(d.center + *n * 0.4))
        else {
            continue;
        };
        for depth in [1.0f32, 0.75] {
            let p = d.center + inward * depth;
            if nav.cell_of(p).is_some_and(|c| nav.is_drivable(c)) {
                out.push(Pose2::new(p.x, p.y, inward.y.atan2(inward.x)));
            }
        }
    }
    out
}

/// Whether the chair at `p` could see `surface`: it stands in the surface's room (or in
/// none: a doorway), or the straight line from it crosses none of the map's obstacles
/// before it reaches the surface's footprint (padded by 1.5 cells, the footprint's own
/// raster). A cabinet against a wall is not inspected from the room behind the wall.
pub fn in_sight_of_surface(
    nav: &NavGrid,
    rooms: &RoomGraph,
    p: Vec2,
    surface: &SurfaceHypothesis,
) -> bool {
    if rooms.room_at(p).is_none_or(|r| r == surface.room) {
        return true;
    }
    let c = Vec2::new(surface.bbox.center.x, surface.bbox.center.y);
    let (ax, ay) = surface.bbox.axes_2d();
    let pad = 1.5 * nav.resolution_m;
    let (hx, hy) = (
        surface.bbox.half_extents.x + pad,
        surface.bbox.half_extents.y + pad,
    );
    let on_footprint = |q: Vec2| {
        let d = q - c;
        d.dot(ax).abs() <= hx && d.dot(ay).abs() <= hy
    };
    let steps = (p.distance(c) / (0.5 * nav.resolution_m)).ceil().max(1.0) as usize;
    for i in 0..=steps {
        let q = p.lerp(c, i as f32 / steps as f32);
        if on_footprint(q) {
            return true;
        }
        if nav.map_blocked_at(q) {
            return false;
        }
    }
    true
}

/// An inspection that gave less than this share of what the detection model expected of
/// it was hidden from where the chair stood (a carrel's end panel, a lamp in the way): the
/// next one comes from another side.
pub const HIDDEN_SIDE_SHARE: f32 = 0.5;

/// Cosine of the angle, seen from the surface's centre, within which a pose counts as
/// the side of an earlier one (60 degrees).
const SAME_SIDE_COS: f32 = 0.5;

/// A pose from which to inspect a surface: drivable, reachable, in sight of it
/// ([`in_sight_of_surface`]), facing it, with room to turn in place (`turn_clearance_m`
/// from everything, the surface included) where there is any, else about `standoff_m`
/// beyond the clearance from its footprint, and not on a side found hidden before
/// (`hidden_sides`: directions from the surface's centre); the one with the shortest
/// travel. Returns the pose and travel.
pub fn inspect_pose(
    nav: &NavGrid,
    field: &DistanceField,
    rooms: &RoomGraph,
    surface: &SurfaceHypothesis,
    standoff_m: f32,
    turn_clearance_m: f32,
    hidden_sides: &[Vec2],
) -> Option<(Pose2, f32)> {
    let c = Vec2::new(surface.bbox.center.x, surface.bbox.center.y);
    let (ax, ay) = surface.bbox.axes_2d();
    let h = surface.bbox.half_extents;
    let mut best: Option<(f32, Pose2, f32)> = None;
    let near = nav.clearance_m + standoff_m;
    let turn = turn_clearance_m.max(near);
    for (ring, extra) in [
        (turn, 0.0f32),
        (turn, 0.25),
        (turn, 0.5),
        (turn, 0.8),
        (near, 0.0),
        (near, 0.25),
    ] {
        for i in 0..24 {
            let a = i as f32 / 24.0 * std::f32::consts::TAU;
            let dir = Vec2::new(a.cos(), a.sin());
            if hidden_sides.iter().any(|h| h.dot(dir) > SAME_SIDE_COS) {
                continue;
            }
            // Distance from centre to the footprint edge along dir.
            let lx = dir.dot(ax).abs() / h.x.max(1e-3);
            let ly = dir.dot(ay).abs() / h.y.max(1e-3);
            let edge = 1.0 / lx.max(ly).max(1e-3);
            let r = edge + ring + extra;
            let p = c + dir * r;
            let Some(cell) = nav.cell_of(p) else { continue };
            if !nav.is_drivable(cell) {
                continue;
            }
            let Some(travel) = field.to_cell(cell) else {
                continue;
            };
            if !in_sight_of_surface(nav, rooms, p, surface) {
                continue;
            }
            // Prefer close views (each metre further counts like 3 m of travel) where the
            // chair can turn (a cramped pose counts like 4 m more).
            let cramped = if nav.obstacle_distance(cell) < turn_clearance_m {
                4.0
            } else {
                0.0
            };
            let score = travel + 3.0 * extra + cramped;
            if best.is_none_or(|(s, _, _)| score < s) {
                let yaw = (-dir).y.atan2((-dir).x);
                best = Some((score, Pose2::new(p.x, p.y, yaw), travel));
            }
        }
    }
    best.map(|(_, pose, travel)| (pose, travel))
}

/// Expected detection probability of a target on `surface` from a base pose, with the
/// camera pointed at it (no occlusion assumed).
pub fn expected_pd_from(
    pose: Pose2,
    mount: &CameraMount,
    surface: &SurfaceHypothesis,
    model: &DetectionModel,
    focal_px: f32,
) -> f32 {
    let cam = pose.to_transform().transform_point(mount.position);
    let pts = surface.top_points();
    pts.iter()
        .map(|p| {
            let d = cam - *p;
            model.probability_at(d.length(), d.normalize_or_zero(), Vec3::Z, focal_px)
        })
        .sum::<f32>()
        / pts.len() as f32
}

/// What the planner needs to know to list candidates.
pub struct CandidateInputs<'a> {
    /// Drivable space.
    pub nav: &'a NavGrid,
    /// Travel costs from the robot.
    pub field: &'a DistanceField,
    /// The current posterior.
    pub snapshot: &'a BeliefSnapshot,
    /// Surfaces with their evidence.
    pub belief: &'a TargetBeliefModel,
    /// Floor coverage.
    pub coverage: &'a CoverageGrid,
    /// The floor plan's rooms (an inspection pose in another room must see the surface).
    pub rooms: &'a RoomGraph,
    /// Vantage pose per reachable room.
    pub vantages: &'a BTreeMap<RoomId, Pose2>,
    /// Look-arounds done per room.
    pub looks: &'a BTreeMap<RoomId, u32>,
    /// Inspections done per surface.
    pub inspections: &'a BTreeMap<ObjectId, u32>,
    /// Per inspected surface, how well it was seen against the model's expectation (see
    /// `SearchRuntime::seen_as_expected`); expected detection probabilities are scaled by it.
    pub seen_as_expected: &'a BTreeMap<ObjectId, f32>,
    /// Per surface, the sides an inspection found hidden (see
    /// `SearchRuntime::hidden_sides`): the next inspection comes from another.
    pub hidden_sides: &'a BTreeMap<ObjectId, Vec<Vec2>>,
    /// The detection model.
    pub model: &'a DetectionModel,
    /// Camera mount.
    pub mount: &'a CameraMount,
    /// Focal length, pixels.
    pub focal_px: f32,
    /// Whether the camera can pan (else the base turns to look around).
    pub pan_tilt: bool,
    /// Offer a look-around from here: the room the chair stands in and its pose.
    pub here: Option<(RoomId, Pose2)>,
}

/// Probability of finding the target by looking around `room` from `pose`: targets on
/// the floor near the pose may be detected; surfaces there will be discovered (and are
/// then worth inspecting: counted at half value); known surfaces are seen better.
fn look_gain(inp: &CandidateInputs, cfg: &PlannerConfig, room: RoomId, pose: Pose2) -> f32 {
    let v = Vec2::new(pose.x, pose.y);
    let (mut n, mut new_seen) = (0usize, 0usize);
    for (p, seen) in inp.coverage.room_cells_seen(room) {
        n += 1;
        if !seen && p.distance(v) < cfg.look_radius_m {
            new_seen += 1;
        }
    }
    let seen_now = inp.coverage.room_seen_fraction(room);
    let seen_gain = if n > 0 {
        new_seen as f32 / n as f32 / (1.0 - seen_now).max(0.05)
    } else {
        0.0
    };
    let undiscovered = inp.snapshot.undiscovered.get(&room).copied().unwrap_or(0.0);
    let floor = inp.snapshot.elsewhere.get(&room).copied().unwrap_or(0.0) - undiscovered;
    let (mut m, mut cov_gain) = (0usize, 0.0f32);
    for (p, best) in inp.coverage.room_cells(room) {
        m += 1;
        let d = p.distance(v);
        let expect = if d < 0.8 { 0.5 } else { 0.0 };
        cov_gain += (expect - best).max(0.0);
    }
    let cov = inp.coverage.room_coverage(room);
    let cov_gain = if m > 0 {
        cov_gain / m as f32 / (1.0 - cov).max(0.05)
    } else {
        0.0
    };
    let mut g =
        0.5 * undiscovered * seen_gain.clamp(0.0, 1.0) + floor.max(0.0) * cov_gain.clamp(0.0, 1.0);
    for (id, s) in inp.belief.surfaces.iter().filter(|(_, s)| s.room == room) {
        let pd = expected_pd_from(pose, inp.mount, s, inp.model, inp.focal_px)
            * 0.7
            * seen_factor(inp, *id);
        let p = inp.snapshot.surfaces.get(id).copied().unwrap_or(0.0);
        g += p * ((pd - s.best_pd).max(0.0) / (1.0 - s.best_pd).max(0.05));
    }
    g
}

/// How much of the model's expected detection probability a surface gave when it was
/// last inspected (1 before its first inspection).
fn seen_factor(inp: &CandidateInputs, id: ObjectId) -> f32 {
    inp.seen_as_expected.get(&id).copied().unwrap_or(1.0)
}

/// What an inspection gave against what the model expected of it, for
/// `CandidateInputs::seen_as_expected`: the surface's best detection probability so far
/// over the expectation from where the chair stood (`expected_here`: what a hidden
/// surface gave) or, where the chair could not get near the pose the action was valued
/// from, over the expectation from that pose (`expected_promised`: what the same action
/// will give again). `None` where neither expected anything.
pub fn seen_as_expected_after_inspection(
    best_pd: f32,
    expected_here: f32,
    expected_promised: f32,
) -> Option<f32> {
    let expected = if expected_here > MIN_EXPECTED_PD {
        expected_here
    } else {
        expected_promised
    };
    (expected > MIN_EXPECTED_PD).then(|| (best_pd / expected).clamp(0.0, 1.0))
}

/// An inspection the model expected less detection probability from than this says
/// nothing of how well the surface can be seen. Small: when nothing else is left, a view
/// promising 0.01-0.05 is the best action there is, and unless what it gave is recorded
/// it stays the best (seed 221 of apartments 201-300 inspected the same counter from the
/// same pose three times per pass).
const MIN_EXPECTED_PD: f32 = 0.005;

/// Lists candidate actions with costs, and gains where `offer.expected_gains` (else every
/// gain is 1): every room looked around fewer than `offer.looks_per_room` times and
/// every surface inspected fewer than `offer.inspections_per_surface` times.
pub fn candidates(
    offer: &ActionOffer,
    inp: &CandidateInputs,
    cfg: &PlannerConfig,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    let look_s = cfg.look_around_dwell_s(inp.pan_tilt);
    for (&room, &pose) in inp.vantages {
        let looks = inp.looks.get(&room).copied().unwrap_or(0);
        if looks >= offer.looks_per_room {
            continue;
        }
        let Some(cell) = inp.nav.cell_of(Vec2::new(pose.x, pose.y)) else {
            continue;
        };
        let Some(travel_m) = inp.field.to_cell(cell) else {
            continue;
        };
        let gain = if offer.expected_gains {
            look_gain(inp, cfg, room, pose)
        } else {
            1.0
        };
        out.push(Candidate {
            kind: ActionKind::LookAround { room },
            pose,
            gain,
            travel_m,
            dwell_s: look_s,
        });
    }
    for (&id, s) in &inp.belief.surfaces {
        let done = inp.inspections.get(&id).copied().unwrap_or(0);
        if done >= offer.inspections_per_surface || !inp.vantages.contains_key(&s.room) {
            continue;
        }
        let hidden = inp.hidden_sides.get(&id).map_or(&[][..], Vec::as_slice);
        let pose_avoiding = |sides: &[Vec2]| {
            let (standoff, turn) = (cfg.inspect_standoff_m, cfg.turn_clearance_m);
            inspect_pose(inp.nav, inp.field, inp.rooms, s, standoff, turn, sides)
        };
        // From another side, the surface's record scales the model's promise down less
        // (`hidden_side_promise`).
        let (found, new_side) = match pose_avoiding(hidden) {
            Some(found) => (Some(found), !hidden.is_empty()),
            None if !hidden.is_empty() => (pose_avoiding(&[]), false),
            None => (None, false),
        };
        let Some((pose, travel_m)) = found else {
            continue;
        };
        let gain = if offer.expected_gains {
            let seen = if new_side {
                seen_factor(inp, id).max(cfg.hidden_side_promise)
            } else {
                seen_factor(inp, id)
            };
            let pd = expected_pd_from(pose, inp.mount, s, inp.model, inp.focal_px) * seen;
            let p = inp.snapshot.surfaces.get(&id).copied().unwrap_or(0.0);
            p * ((pd - s.best_pd).max(0.0) / (1.0 - s.best_pd).max(0.05))
        } else {
            1.0
        };
        out.push(Candidate {
            kind: ActionKind::Inspect {
                surface: id,
                room: s.room,
            },
            pose,
            gain,
            travel_m,
            dwell_s: cfg.inspect_s,
        });
    }
    if let Some((room, pose)) = inp.here {
        out.push(Candidate {
            kind: ActionKind::LookHere { room },
            pose,
            gain: if offer.expected_gains {
                look_gain(inp, cfg, room, pose)
            } else {
                1.0
            },
            travel_m: 0.0,
            dwell_s: look_s,
        });
    }
    if offer.expected_gains {
        out.retain(|c| c.gain >= offer.min_gain);
    }
    out
}

/// Seconds to do a candidate from the robot.
pub fn cost_s(c: &Candidate, cfg: &PlannerConfig) -> f32 {
    c.travel_m / cfg.travel_mps + c.dwell_s + cfg.overhead_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn door_entry_poses_stand_inside_the_room_facing_in() {
        let nav = NavGrid::new(&garvey_core::testing::two_rooms(), 0.35, false);
        let east = RoomRegion {
            id: RoomId(1),
            polygon: vec![
                Vec2::new(4.0, 0.0),
                Vec2::new(8.0, 0.0),
                Vec2::new(8.0, 4.0),
                Vec2::new(4.0, 4.0),
            ],
        };
        let door = Doorway {
            a: RoomId(0),
            b: RoomId(1),
            center: Vec2::new(4.0, 1.95),
            width_m: 0.9,
        };
        let poses = door_entry_poses(&nav, &east, std::slice::from_ref(&door));
        assert_eq!(poses.len(), 2, "{poses:?}");
        // Deepest first, facing +x (into the east room).
        assert!(
            (poses[0].x - 5.0).abs() < 1e-4 && poses[0].yaw.abs() < 1e-4,
            "{poses:?}"
        );
        assert!((poses[1].x - 4.75).abs() < 1e-4, "{poses:?}");
        // Doorways of other rooms give nothing.
        let other = Doorway {
            a: RoomId(0),
            b: RoomId(2),
            ..door
        };
        assert!(door_entry_poses(&nav, &east, &[other]).is_empty());
    }

    #[test]
    fn an_inspection_is_judged_from_where_the_chair_stood_else_from_where_it_was_promised() {
        // Reached its pose, the surface half hidden: half of what was expected there.
        assert_eq!(seen_as_expected_after_inspection(0.3, 0.6, 0.6), Some(0.5));
        // Stopped short, where little could be seen: against the promise it will make again.
        assert_eq!(
            seen_as_expected_after_inspection(0.0, 0.001, 0.4),
            Some(0.0)
        );
        // A small promise kept counts too, and never above 1.
        assert_eq!(
            seen_as_expected_after_inspection(0.05, 0.02, 0.02),
            Some(1.0)
        );
        // Nothing expected from anywhere: nothing learnt.
        assert_eq!(seen_as_expected_after_inspection(0.0, 0.001, 0.002), None);
    }

    /// A cabinet against the wall between two rooms is inspected from its own room, not
    /// from the nearer floor behind the wall (lost keys on such a cabinet were "looked
    /// at" through the wall for a whole mission); through a doorway it may be.
    #[test]
    fn a_surface_is_inspected_from_where_it_can_be_seen() {
        use garvey_core::geometry::OrientedBox;
        use garvey_core::taxonomy::Taxonomy;
        use garvey_core::testing::two_room_map;

        let map = two_room_map();
        let nav = NavGrid::new(&map.grid, 0.35, false);
        let cabinet = |x: f32, y: f32| SurfaceHypothesis {
            room: RoomId(1),
            class: Taxonomy::embedded().object_id("cabinet").unwrap(),
            bbox: OrientedBox::new(Vec3::new(x, y, 0.45), Vec3::new(0.25, 0.3, 0.45), 0.0),
            best_pd: 0.0,
            surface_max_m: None,
        };
        let by_the_wall = cabinet(4.3, 0.7);
        let sees =
            |x, y, s: &SurfaceHypothesis| in_sight_of_surface(&nav, &map.rooms, Vec2::new(x, y), s);
        assert!(!sees(3.3, 0.7, &by_the_wall), "through the wall");
        assert!(sees(5.2, 0.7, &by_the_wall), "in its room");
        assert!(sees(3.3, 1.95, &cabinet(4.6, 1.95)), "through the doorway");
        // Started in room 0, the chair is nearer the wall's far side, but goes round.
        let field = nav.distance_field(Vec2::new(2.0, 0.8), 0.5).unwrap();
        let (pose, _) =
            inspect_pose(&nav, &field, &map.rooms, &by_the_wall, 0.25, 0.6, &[]).unwrap();
        assert_eq!(
            map.rooms.room_at(Vec2::new(pose.x, pose.y)),
            Some(RoomId(1)),
            "{pose:?}"
        );
    }

    /// One surface in room 0 of the two-room map, inspected once, with the chair at
    /// (1, 1): what an inspection candidate's gain is made of.
    struct InspectedOnce {
        map: garvey_core::ecs::FloorMap,
        nav: NavGrid,
        field: DistanceField,
        coverage: CoverageGrid,
        belief: TargetBeliefModel,
        snapshot: BeliefSnapshot,
        vantages: BTreeMap<RoomId, Pose2>,
        inspections: BTreeMap<ObjectId, u32>,
    }

    impl InspectedOnce {
        /// A surface of `class` in `bbox`, with probability 0.4 and best detection
        /// probability `best_pd`.
        fn new(class: &str, bbox: garvey_core::geometry::OrientedBox, best_pd: f32) -> Self {
            let map = garvey_core::testing::two_room_map();
            let nav = NavGrid::new(&map.grid, 0.35, false);
            let field = nav.distance_field(Vec2::new(1.0, 1.0), 0.5).unwrap();
            let coverage = CoverageGrid::new(&map, 0.2);
            let class = garvey_core::taxonomy::Taxonomy::embedded()
                .object_id(class)
                .unwrap();
            let mut belief = TargetBeliefModel::default();
            belief.upsert_surface(ObjectId(1), RoomId(0), class, bbox, None);
            belief.surfaces.get_mut(&ObjectId(1)).unwrap().best_pd = best_pd;
            Self {
                map,
                nav,
                field,
                coverage,
                belief,
                snapshot: BeliefSnapshot {
                    surfaces: [(ObjectId(1), 0.4)].into(),
                    ..Default::default()
                },
                vantages: [(RoomId(0), Pose2::new(2.0, 1.0, 0.0))].into(),
                inspections: [(ObjectId(1), 1)].into(),
            }
        }

        /// The gain the indirect policy's offer gives its inspection (0 when none is
        /// listed), given how it was seen and the sides found hidden.
        fn inspect_gain(
            &self,
            seen: &BTreeMap<ObjectId, f32>,
            hidden: &BTreeMap<ObjectId, Vec<Vec2>>,
        ) -> f32 {
            let (model, mount) = (DetectionModel::default(), CameraMount::default());
            let inp = CandidateInputs {
                nav: &self.nav,
                field: &self.field,
                snapshot: &self.snapshot,
                belief: &self.belief,
                coverage: &self.coverage,
                rooms: &self.map.rooms,
                vantages: &self.vantages,
                looks: &BTreeMap::new(),
                inspections: &self.inspections,
                seen_as_expected: seen,
                hidden_sides: hidden,
                model: &model,
                mount: &mount,
                focal_px: 260.0,
                pan_tilt: true,
                here: None,
            };
            let policy = crate::policies::IndirectPolicy::new(PlannerConfig::default());
            let offer = garvey_core::SearchPolicy::offer(&policy);
            candidates(&offer, &inp, &PlannerConfig::default())
                .iter()
                .find(|c| matches!(c.kind, ActionKind::Inspect { .. }))
                .map_or(0.0, |c| c.gain)
        }
    }

    #[test]
    fn a_surface_seen_worse_than_expected_is_not_worth_the_same_look_again() {
        use garvey_core::geometry::OrientedBox;
        // Inspected once: the view gave 0.3 where the model promised about twice that.
        let bbox = OrientedBox::new(Vec3::new(3.0, 2.0, 0.375), Vec3::new(0.8, 0.8, 0.75), 0.0);
        let scene = InspectedOnce::new("counter", bbox, 0.3);
        let gain = |seen: BTreeMap<ObjectId, f32>| scene.inspect_gain(&seen, &BTreeMap::new());
        // Taking the model at its word, another look is worth a good part of the 0.4.
        let trusting = gain(BTreeMap::new());
        assert!(trusting > 0.1, "{trusting}");
        // Knowing the surface gives half what the model expects (occluded), it is not.
        let knowing = gain([(ObjectId(1), 0.5)].into());
        assert!(knowing < 0.25 * trusting, "{knowing} vs {trusting}");
    }

    /// A study carrel's box reaches 1.15 m with its privacy panels, nearly the camera's
    /// 1.2 m: taken at its box's top, its work surface would look unseeable from
    /// anywhere, and the phone on it was never looked for (office seed 13 of the lost
    /// phone suite, every planner). The desk class's surface height puts it at 0.85 m.
    #[test]
    fn a_carrels_work_surface_is_looked_for_below_its_panels() {
        use garvey_core::geometry::OrientedBox;
        use garvey_core::taxonomy::Taxonomy;
        let tax = Taxonomy::embedded();
        let desk = tax.object_id("desk").unwrap();
        let carrel = SurfaceHypothesis {
            room: RoomId(0),
            class: desk,
            bbox: OrientedBox::new(Vec3::new(2.0, 0.0, 0.575), Vec3::new(0.66, 1.0, 1.15), 0.0),
            best_pd: 0.0,
            surface_max_m: tax.object(desk).surface_max_m,
        };
        assert_eq!(carrel.top_z(), 0.85);
        assert!(
            carrel
                .top_points()
                .iter()
                .all(|p| (p.z - 0.88).abs() < 1e-6)
        );
        let (model, mount) = (DetectionModel::default(), CameraMount::default());
        // The camera 1.3 m before the desk's centre, facing it.
        let pose = Pose2::new(0.4, 0.0, 0.0);
        let seen = expected_pd_from(pose, &mount, &carrel, &model, 260.0);
        let by_the_box = SurfaceHypothesis {
            surface_max_m: None,
            ..carrel.clone()
        };
        let unseen = expected_pd_from(pose, &mount, &by_the_box, &model, 260.0);
        assert!(seen > 0.3 && unseen < 0.05, "{seen} {unseen}");
        // A table's box is its top.
        assert_eq!(
            tax.object(tax.object_id("table").unwrap()).surface_max_m,
            None
        );
    }

    /// An inspection hidden from where the chair stood (a carrel's end panel) is not
    /// repeated from that side: the next pose lies more than 60 degrees round, and the
    /// model's promise from there is scaled down less by the hidden look.
    #[test]
    fn a_side_found_hidden_is_not_inspected_from_again() {
        use garvey_core::geometry::OrientedBox;
        let bbox = OrientedBox::new(Vec3::new(2.0, 2.3, 0.375), Vec3::new(0.6, 0.6, 0.75), 0.0);
        let scene = InspectedOnce::new("table", bbox, 0.0);
        let (nav, field, rooms) = (&scene.nav, &scene.field, &scene.map.rooms);
        let s = &scene.belief.surfaces[&ObjectId(1)];
        let c = Vec2::new(2.0, 2.3);
        let (first, _) = inspect_pose(nav, field, rooms, s, 0.25, 0.6, &[]).unwrap();
        let side = (Vec2::new(first.x, first.y) - c).normalize();
        let (second, _) = inspect_pose(nav, field, rooms, s, 0.25, 0.6, &[side]).unwrap();
        let other = (Vec2::new(second.x, second.y) - c).normalize();
        assert!(other.dot(side) <= 0.5, "{first:?} then {second:?}");
        // The hidden look (a tenth of the promise) scales the gain down to a tenth from
        // the same side, to `hidden_side_promise` (a quarter) from another.
        let seen: BTreeMap<_, _> = [(ObjectId(1), 0.1)].into();
        let same_side = scene.inspect_gain(&seen, &BTreeMap::new());
        let new_side = scene.inspect_gain(&seen, &[(ObjectId(1), vec![side])].into());
        assert!(new_side > 2.0 * same_side, "{new_side} {same_side}");
    }
}
