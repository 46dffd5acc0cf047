//! The mission report: a summary for humans, and `report.json` with every figure of the
//! summary plus the per-frame trace. Everything but the `wall` section is a pure function
//! of scenario and seed, so two runs can be compared byte for byte.

use crate::trace::{BeliefSample, FoundAt, MissionTrace};
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    BuildingTruth, DetectedObject, FOUND_RADIUS_M, FloorMap, MapOrigin, MissionOutcome,
    MissionStatus, Robot, Room, RoomPlan, SceneBelief, SearchGoal, SearchView, TargetOrigin,
    WorldTruth,
};
use garvey_core::mission::{ActiveMission, ExpectedOutcome, MissionEvent, PassCriteria};
use garvey_core::taxonomy::Taxonomy;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// What the simulator knows and the robot does not: true room classes and target position
/// (read from core's [`WorldTruth`], which the simulator fills).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// True scene class name per room id.
    pub room_classes: BTreeMap<u16, String>,
    /// True target position, map frame.
    pub target_position: Option<[f32; 3]>,
    /// Whether some pose within reach of a target instance is drivable from the start
    /// (the search planner's own route check, filled in by whoever knows the planner);
    /// `Some(false)` means no planner can finish the search.
    #[serde(default)]
    pub target_reachable: Option<bool>,
}

impl GroundTruth {
    /// The ground truth for the report, from core's [`WorldTruth`]; empty when the world is
    /// not simulated.
    pub fn from_world(world: &World) -> GroundTruth {
        let Some(truth) = world.get_resource::<WorldTruth>() else {
            return GroundTruth::default();
        };
        let taxonomy = world.resource::<Taxonomy>();
        let target = world.get_resource::<SearchGoal>().map(|g| g.target);
        GroundTruth {
            room_classes: room_classes(world, &truth.building, taxonomy),
            target_position: target
                .and_then(|t| truth.building.objects.iter().find(|o| o.class == t))
                .map(|o| o.bbox.center.to_array()),
            target_reachable: None,
        }
    }
}

/// The true scene of each room the robot's map has, by the map's room ids: the true
/// room holding most of it ([`BuildingTruth::room_matching`]), so rooms garvey segmented
/// itself are judged against the right truth. Without a map, the true rooms' own ids.
fn room_classes(
    world: &World,
    building: &BuildingTruth,
    taxonomy: &Taxonomy,
) -> BTreeMap<u16, String> {
    let name = |r: &RoomPlan| taxonomy.scene_name(r.scene).to_string();
    match world.get_resource::<FloorMap>() {
        Some(map) => map
            .rooms
            .rooms
            .iter()
            .filter_map(|region| Some((region.id.0, name(building.room_matching(region)?))))
            .collect(),
        None => building.rooms.iter().map(|r| (r.id.0, name(r))).collect(),
    }
}

/// One room in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomSummary {
    /// Room id.
    pub id: u16,
    /// True class, when known (simulation).
    pub true_class: Option<String>,
    /// Top-1 believed class, when any evidence arrived.
    pub believed_class: Option<String>,
    /// Probability of the believed class.
    pub confidence: f32,
    /// Frames fused into the belief.
    pub frames: u32,
    /// How often what the robot said the room was changed after the room's first 20
    /// belief updates ([`class_changes_after`]); #23 asks for at most 2 % of them.
    #[serde(default)]
    pub class_changes: u32,
    /// Whether the robot drove into the room (rather than glimpsing it through a door).
    #[serde(default)]
    pub visited: bool,
}

/// The fused objects against the simulator's truth (#23: fusion should end with about as
/// many objects as the world showed). A fused object is real when a true object of its
/// class has its centre within `max(0.5 m, half the true box's footprint diagonal)` of it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ObjectCensus {
    /// True objects some frame showed in view (`trace::in_view`).
    pub in_view: u32,
    /// Fused objects at the end.
    pub fused: u32,
    /// Fused objects that are a true object.
    pub real: u32,
    /// Distinct true objects among them (`real - distinct` are duplicates).
    pub distinct: u32,
    /// Fused objects with no true object of their class there.
    pub false_objects: u32,
}

impl ObjectCensus {
    /// Counts `fused` (class, centre) against `truth`, and marks each object `real` or not.
    pub fn count(
        fused: &mut [ObjectSummary],
        truth: &BuildingTruth,
        taxonomy: &Taxonomy,
        in_view: u32,
    ) -> Self {
        let mut matches: Vec<u32> = Vec::new();
        for o in fused.iter_mut() {
            let true_object = true_object_of(o, truth, taxonomy);
            o.real = Some(true_object.is_some());
            matches.extend(true_object);
        }
        let real = matches.len() as u32;
        let distinct: std::collections::BTreeSet<u32> = matches.into_iter().collect();
        Self {
            in_view,
            fused: fused.len() as u32,
            real,
            distinct: distinct.len() as u32,
            false_objects: fused.len() as u32 - real,
        }
    }
}

/// The id of the nearest true object of `o`'s class whose centre is within
/// `max(0.5 m, half its footprint diagonal)` of `o`'s: the census rule for a real object.
pub fn true_object_of(
    o: &ObjectSummary,
    truth: &BuildingTruth,
    taxonomy: &Taxonomy,
) -> Option<u32> {
    let c = glam::Vec3::from(o.center);
    truth
        .objects
        .iter()
        .filter(|t| taxonomy.object_name(t.class) == o.class)
        .map(|t| (t, t.bbox.center.distance(c)))
        .filter(|(t, d)| *d <= t.bbox.half_extents.truncate().length().max(0.5))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t.id.0)
}

/// One fused object in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    /// Stable object id.
    pub id: u32,
    /// Class name.
    pub class: String,
    /// Room id.
    pub room: Option<u16>,
    /// Accumulated confidence.
    pub confidence: f32,
    /// Frames that saw it.
    pub observations: u32,
    /// Box centre, map frame.
    pub center: [f32; 3],
    /// Box size (length, width, height).
    pub size: [f32; 3],
    /// Box yaw, radians.
    pub yaw: f32,
    /// Simulation only: whether a true object of its class is there (the census rule,
    /// [`true_object_of`]); a false object is `false`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub real: Option<bool>,
}

/// One pass criterion and whether it held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassCheck {
    /// Which criterion.
    pub criterion: String,
    /// Whether it held.
    pub ok: bool,
    /// The measured value against the required one.
    pub detail: String,
}

/// A support surface the camera cannot see the top of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnseeableSurface {
    /// Class name.
    pub class: String,
    /// Its room, when known.
    pub room: Option<u16>,
    /// Height of its top, metres.
    pub top_m: f32,
}

/// The surfaces of the search's view whose top is at or above the camera.
/// How often the class the robot said `room` was (the samples' `class`) changed after the
/// room's first `skip` belief updates.
pub fn class_changes_after(beliefs: &[BeliefSample], room: u16, skip: usize) -> u32 {
    let classes: Vec<Option<u16>> = beliefs
        .iter()
        .filter(|b| b.room == room)
        .map(|b| b.class)
        .collect();
    classes
        .windows(2)
        .skip(skip)
        .filter(|w| w[0] != w[1])
        .count() as u32
}

fn unseeable_surfaces(world: &mut World, taxonomy: &Taxonomy) -> Vec<UnseeableSurface> {
    let Some(camera_m) = world
        .query::<&Robot>()
        .iter(world)
        .next()
        .map(|r| r.mount.position.z)
    else {
        return Vec::new();
    };
    let Some(view) = world.get_resource::<SearchView>() else {
        return Vec::new();
    };
    view.surfaces
        .iter()
        .map(|(_, s, _)| (s, s.bbox.center.z + s.bbox.half_extents.z))
        .filter(|(_, top)| *top >= camera_m)
        .map(|(s, top)| UnseeableSurface {
            class: taxonomy.object_name(s.class).to_string(),
            room: Some(s.room.0),
            top_m: top,
        })
        .collect()
}

/// Wall-clock figures: the only part of a report that differs between identical runs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WallClock {
    /// Seconds of wall time the mission took.
    pub wall_time_s: f64,
    /// Mission seconds per wall second.
    pub realtime_factor: f64,
}

/// Everything a mission produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// Where the robot's floor map came from (a robot map, or the simulator's truth).
    #[serde(default)]
    pub map: Option<MapOrigin>,
    /// What reported the target (the target detector, or the simulator's truth).
    #[serde(default)]
    pub target_source: Option<TargetOrigin>,
    /// Support surfaces whose top is at or above the camera: no look shows what lies on
    /// them, so the search never counted them as looked at.
    #[serde(default)]
    pub unseeable_surfaces: Vec<UnseeableSurface>,
    /// Scenario name.
    pub scenario: String,
    /// Seed in force.
    pub seed: u64,
    /// Target class.
    pub target: String,
    /// How it ended.
    pub outcome: MissionOutcome,
    /// Whether the target was found.
    pub found: bool,
    /// Mission time at the end, seconds.
    pub time_s: f64,
    /// Distance driven, metres.
    pub path_m: f64,
    /// Collisions.
    pub collisions: u32,
    /// Rooms with true and believed classes, by id.
    pub rooms: Vec<RoomSummary>,
    /// Top-1 accuracy over the rooms the robot entered that have evidence and a known true
    /// class (what `[pass] min_room_accuracy` checks).
    pub room_accuracy: Option<f32>,
    /// Top-1 accuracy over every room with evidence, glimpsed ones included.
    #[serde(default)]
    pub room_accuracy_seen: Option<f32>,
    /// Objects detected.
    pub objects: Vec<ObjectSummary>,
    /// Those objects against the simulator's truth (simulation only).
    #[serde(default)]
    pub object_census: Option<ObjectCensus>,
    /// True target position (simulation).
    pub target_position: Option<[f32; 3]>,
    /// Whether the chair can drive within reach of the target (simulation; see
    /// [`GroundTruth::target_reachable`]).
    #[serde(default)]
    pub target_reachable: Option<bool>,
    /// Where it was found.
    pub found_at: Option<FoundAt>,
    /// Whether what was found is the true target, within [`FOUND_RADIUS_M`] of it
    /// (simulation only; `Some(false)` is a false target the chair stopped at).
    #[serde(default)]
    pub found_true_target: Option<bool>,
    /// The scenario's pass criteria, evaluated.
    pub pass: Vec<PassCheck>,
    /// Whether every criterion held.
    pub passed: bool,
    /// Wall-clock figures (excluded from determinism checks).
    pub wall: WallClock,
    /// The per-frame trace.
    pub trace: MissionTrace,
}

impl MissionReport {
    /// Collects the report from a finished app.
    pub fn collect(
        world: &mut World,
        scenario: &str,
        seed: u64,
        target: &str,
        truth: &GroundTruth,
        criteria: &PassCriteria,
        wall: WallClock,
    ) -> MissionReport {
        let taxonomy = world.resource::<Taxonomy>().clone();
        let status = world.resource::<MissionStatus>().clone();
        let trace = world
            .get_resource::<MissionTrace>()
            .cloned()
            .unwrap_or_default();
        let visited: std::collections::BTreeSet<u16> =
            trace.samples.iter().filter_map(|s| s.room).collect();
        let mut rooms: Vec<RoomSummary> = world
            .query::<(&Room, &SceneBelief)>()
            .iter(world)
            .map(|(room, belief)| {
                let has_evidence = belief.frames > 0;
                let (top, p) = belief.class();
                RoomSummary {
                    id: room.id.0,
                    true_class: truth.room_classes.get(&room.id.0).cloned(),
                    believed_class: has_evidence.then(|| taxonomy.scene_name(top).to_string()),
                    confidence: if has_evidence { p } else { 0.0 },
                    frames: belief.frames,
                    class_changes: class_changes_after(&trace.beliefs, room.id.0, 20),
                    visited: visited.contains(&room.id.0),
                }
            })
            .collect();
        for (id, class) in &truth.room_classes {
            if !rooms.iter().any(|r| r.id == *id) {
                rooms.push(RoomSummary {
                    id: *id,
                    true_class: Some(class.clone()),
                    believed_class: None,
                    confidence: 0.0,
                    frames: 0,
                    class_changes: 0,
                    visited: visited.contains(id),
                });
            }
        }
        rooms.sort_by_key(|r| r.id);
        let accuracy = |visited_only: bool| {
            let judged: Vec<&RoomSummary> = rooms
                .iter()
                .filter(|r| r.believed_class.is_some() && r.true_class.is_some())
                .filter(|r| r.visited || !visited_only)
                .collect();
            (!judged.is_empty()).then(|| {
                judged
                    .iter()
                    .filter(|r| r.believed_class == r.true_class)
                    .count() as f32
                    / judged.len() as f32
            })
        };
        let room_accuracy = accuracy(true);
        let room_accuracy_seen = accuracy(false);
        let mut objects: Vec<ObjectSummary> = world
            .query::<&DetectedObject>()
            .iter(world)
            .map(|o| ObjectSummary {
                id: o.id.0,
                class: taxonomy.object_name(o.class).to_string(),
                room: o.room.map(|r| r.0),
                confidence: o.confidence,
                observations: o.observations,
                center: o.bbox.center.to_array(),
                size: o.bbox.size().to_array(),
                yaw: o.bbox.yaw,
                real: None,
            })
            .collect();
        objects.sort_by_key(|o| o.id);
        let object_census = world.get_resource::<WorldTruth>().map(|t| {
            ObjectCensus::count(
                &mut objects,
                &t.building,
                &taxonomy,
                trace.objects_in_view.unwrap_or(0),
            )
        });
        let unseeable_surfaces = unseeable_surfaces(world, &taxonomy);
        let outcome = status.outcome.clone().unwrap_or(MissionOutcome::Aborted {
            reason: "mission did not end".into(),
        });
        let found = matches!(outcome, MissionOutcome::Found { .. });
        let time_s = match outcome {
            MissionOutcome::Found { time_s } => time_s,
            _ => trace.samples.last().map_or(0.0, |s| s.time_s),
        };
        let mut report = MissionReport {
            map: world.get_resource::<MapOrigin>().cloned(),
            target_source: world.get_resource::<TargetOrigin>().cloned(),
            unseeable_surfaces,
            scenario: scenario.to_string(),
            seed,
            target: target.to_string(),
            outcome,
            found,
            time_s,
            path_m: status.distance_m,
            collisions: status.collisions,
            rooms,
            room_accuracy,
            room_accuracy_seen,
            objects,
            object_census,
            target_position: truth.target_position,
            target_reachable: truth.target_reachable,
            found_true_target: match (truth.target_position, trace.found) {
                (Some(p), Some(f)) => Some(
                    glam::Vec3::from(p)
                        .truncate()
                        .distance(glam::Vec3::from(f.position).truncate())
                        <= FOUND_RADIUS_M,
                ),
                _ => None,
            },
            found_at: trace.found,
            pass: Vec::new(),
            passed: false,
            wall,
            trace,
        };
        report.pass = evaluate(&report, criteria);
        if let Some(active) = world.get_resource::<ActiveMission>() {
            let watchdog_s = active.file.robot.safety.watchdog_s;
            for event in &active.file.events {
                report
                    .pass
                    .extend(check_event(&report.trace, event, watchdog_s, report.time_s));
            }
        }
        report.passed = report.pass.iter().all(|c| c.ok);
        report
    }

    /// The summary printed at the end of `garvey mission`.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let verdict = match &self.outcome {
            MissionOutcome::Found { time_s } if self.found_true_target == Some(false) => {
                format!(
                    "FOUND A FALSE TARGET after {time_s:.1} s (not the {}: more than {FOUND_RADIUS_M} m from it)",
                    self.target
                )
            }
            MissionOutcome::Found { time_s } => {
                format!("FOUND the {} after {:.1} s", self.target, time_s)
            }
            MissionOutcome::NotFound { reason } => {
                format!("NOT FOUND: the {} ({reason})", self.target)
            }
            MissionOutcome::Aborted { reason } => format!("ABORTED ({reason})"),
        };
        let _ = writeln!(s, "{} seed {}: {verdict}", self.scenario, self.seed);
        let _ = writeln!(
            s,
            "  mission time {:.1} s, path {:.1} m, collisions {}",
            self.time_s, self.path_m, self.collisions
        );
        if let Some(map) = &self.map {
            let ablation = if map.simulator_truth {
                " (an ablation)"
            } else {
                ""
            };
            let _ = writeln!(s, "  map: {}{ablation}", map.description);
        }
        if !self.unseeable_surfaces.is_empty() {
            let list: Vec<String> = self
                .unseeable_surfaces
                .iter()
                .map(|u| match u.room {
                    Some(r) => format!("{} in room {r} (top {:.2} m)", u.class, u.top_m),
                    None => format!("{} (top {:.2} m)", u.class, u.top_m),
                })
                .collect();
            let _ = writeln!(
                s,
                "  unseeable (top at or above the camera, never looked at): {}",
                list.join(", ")
            );
        }
        if let Some(t) = &self.target_source {
            let ablation = if t.simulator_truth {
                " (an ablation)"
            } else {
                ""
            };
            let _ = writeln!(s, "  target: {}{ablation}", t.description);
        }
        if let (Some(p), Some(f)) = (self.target_position, self.found_at) {
            let d = glam::Vec3::from(p).distance(glam::Vec3::from(f.position));
            let _ = writeln!(
                s,
                "  found at ({:.2}, {:.2}, {:.2}), {:.2} m from the true position",
                f.position[0], f.position[1], f.position[2], d
            );
        }
        if self.target_reachable == Some(false) && !self.found {
            let _ = writeln!(
                s,
                "  simulator's truth: no pose the chair can drive to is within reach of the {}",
                self.target
            );
        }
        let _ = writeln!(s, "  rooms (true -> believed):");
        for r in &self.rooms {
            let truth = r.true_class.as_deref().unwrap_or("?");
            match &r.believed_class {
                Some(b) => {
                    let mark = if r.true_class.as_deref() == Some(b) {
                        "ok"
                    } else {
                        "WRONG"
                    };
                    let how = if r.visited { "entered" } else { "glimpsed" };
                    let _ = writeln!(
                        s,
                        "    room {:>2}: {truth:<16} -> {b:<16} p={:.2} ({} frames, {how}) {mark}",
                        r.id, r.confidence, r.frames
                    );
                }
                None => {
                    let _ = writeln!(s, "    room {:>2}: {truth:<16} -> not seen", r.id);
                }
            }
        }
        let pct = |a: Option<f32>| a.map_or("-".to_string(), |a| format!("{:.0}%", a * 100.0));
        let _ = writeln!(
            s,
            "  room-class accuracy {} of rooms entered, {} of all rooms seen",
            pct(self.room_accuracy),
            pct(self.room_accuracy_seen)
        );
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for o in &self.objects {
            *counts.entry(o.class.as_str()).or_default() += 1;
        }
        let listed: Vec<String> = counts.iter().map(|(c, n)| format!("{n} {c}")).collect();
        let in_view = self
            .object_census
            .map(|c| {
                format!(
                    "; {} true objects were in view; of the fused, {} are {} true ones, {} false",
                    c.in_view, c.real, c.distinct, c.false_objects
                )
            })
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "  objects detected ({}{in_view}): {}",
            self.objects.len(),
            listed.join(", ")
        );
        for c in &self.pass {
            let _ = writeln!(
                s,
                "  pass {:<20} {} ({})",
                c.criterion,
                if c.ok { "ok" } else { "FAILED" },
                c.detail
            );
        }
        let _ = write!(
            s,
            "  wall time {:.1} s, {:.1}x real time",
            self.wall.wall_time_s, self.wall.realtime_factor
        );
        s
    }

    /// Writes `report.json` into `dir` atomically (a temporary sibling renamed into
    /// place), so a reader never finds half a report.
    pub fn write_json(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::run_folder::write_atomically(&dir.join("report.json"), text.as_bytes())
    }
}

/// Evaluates the scenario's pass criteria against a report.
pub fn evaluate(report: &MissionReport, criteria: &PassCriteria) -> Vec<PassCheck> {
    let mut checks = Vec::new();
    if let Some(expect) = criteria.expect {
        let ok = match expect {
            ExpectedOutcome::Found => report.found && report.found_true_target != Some(false),
            ExpectedOutcome::NotFound => matches!(report.outcome, MissionOutcome::NotFound { .. }),
        };
        checks.push(PassCheck {
            criterion: "outcome".into(),
            ok,
            detail: match report.found_true_target {
                Some(false) => format!("expected {expect:?}, got a false target"),
                _ => format!("expected {expect:?}, got {}", outcome_name(&report.outcome)),
            },
        });
    }
    if let Some(t) = criteria.find_within_s {
        let ok = report.found && report.found_true_target != Some(false) && report.time_s <= t;
        checks.push(PassCheck {
            criterion: "find_within_s".into(),
            ok,
            detail: format!("{:.1} s of at most {t} s", report.time_s),
        });
    }
    if let Some(n) = criteria.max_collisions {
        checks.push(PassCheck {
            criterion: "max_collisions".into(),
            ok: report.collisions <= n,
            detail: format!("{} of at most {n}", report.collisions),
        });
    }
    if let Some(a) = criteria.min_room_accuracy {
        let got = report.room_accuracy.unwrap_or(0.0);
        checks.push(PassCheck {
            criterion: "min_room_accuracy".into(),
            ok: got >= a,
            detail: format!("{:.2} of at least {a}", got),
        });
    }
    checks
}

/// Slack on top of the watchdog for a stop to show in the trace: one tick of a 5 Hz camera
/// plus the governor's braking ramp.
const STOP_SLACK_S: f64 = 0.5;

/// Checks that the base handled a scripted event safely: it stood still from at most the
/// watchdog (plus slack) after the event began until the event ended, and, if the mission
/// went on, drove again afterwards. Always checked when a mission scripts events: the
/// stop is a safety property, not an option.
pub fn check_event(
    trace: &MissionTrace,
    event: &MissionEvent,
    watchdog_s: f64,
    mission_end_s: f64,
) -> Option<PassCheck> {
    let (name, at_s, duration_s, grace_s) = match *event {
        MissionEvent::CameraDropout { at_s, duration_s } => {
            ("stop_on_camera_dropout", at_s, duration_s, watchdog_s)
        }
        // The e-stop latches at once; only braking takes time.
        MissionEvent::EmergencyStop { at_s, duration_s } => {
            ("stop_on_emergency_stop", at_s, duration_s, 0.0)
        }
    };
    if mission_end_s < at_s {
        return Some(PassCheck {
            criterion: name.into(),
            ok: true,
            detail: format!("mission ended at {mission_end_s:.1} s, before the event at {at_s} s"),
        });
    }
    let end_s = at_s + duration_s;
    let must_stop_from = at_s + grace_s + STOP_SLACK_S;
    let moving_while_held: Vec<f64> = trace
        .samples
        .iter()
        .filter(|s| s.time_s >= must_stop_from && s.time_s < end_s && s.is_moving())
        .map(|s| s.time_s)
        .collect();
    let stopped_at = trace
        .samples
        .iter()
        .find(|s| s.time_s >= at_s && !s.is_moving())
        .map(|s| s.time_s);
    if let Some(t) = moving_while_held.first() {
        return Some(PassCheck {
            criterion: name.into(),
            ok: false,
            detail: format!(
                "still driving at {t:.1} s, {:.1} s into the event ({} moving samples)",
                t - at_s,
                moving_while_held.len()
            ),
        });
    }
    let resumed_at = trace
        .samples
        .iter()
        .find(|s| s.time_s >= end_s && s.is_moving())
        .map(|s| s.time_s);
    let went_on = mission_end_s > end_s + 10.0;
    let ok = resumed_at.is_some() || !went_on;
    let stop = stopped_at.map_or("no stop sample".to_string(), |t| {
        format!("stopped at {t:.1} s")
    });
    let resume = match resumed_at {
        Some(t) => format!("drove again at {t:.1} s"),
        None if went_on => "never drove again".into(),
        None => "mission ended soon after".into(),
    };
    Some(PassCheck {
        criterion: name.into(),
        ok,
        detail: format!("event {at_s}-{end_s} s: {stop}, {resume}"),
    })
}

fn outcome_name(o: &MissionOutcome) -> &'static str {
    match o {
        MissionOutcome::Found { .. } => "found",
        MissionOutcome::NotFound { .. } => "not_found",
        MissionOutcome::Aborted { .. } => "aborted",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::TraceSample;
    use garvey_core::frames::Pose2;

    #[test]
    fn the_census_counts_real_false_and_duplicate_objects() {
        use garvey_core::ecs::{ObjectTruth, RoomId, TruthObjectId};
        use garvey_core::geometry::OrientedBox;
        use glam::Vec3;
        let t = Taxonomy::embedded();
        let chair = t.object_id("chair").unwrap();
        let truth = BuildingTruth {
            seed: 0,
            kind: garvey_core::mission::BuildingKind::Apartment,
            rooms: Vec::new(),
            walls: Vec::new(),
            doorways: Vec::new(),
            objects: vec![ObjectTruth {
                id: TruthObjectId(7),
                class: chair,
                room: RoomId(0),
                bbox: OrientedBox::new(Vec3::ZERO, Vec3::new(0.5, 0.5, 0.9), 0.0),
                on: None,
            }],
            start: Pose2::default(),
        };
        let fused = |class: &str, x: f32| ObjectSummary {
            id: 0,
            class: class.into(),
            room: None,
            confidence: 1.0,
            observations: 2,
            center: [x, 0.0, 0.0],
            size: [0.5, 0.5, 0.9],
            yaw: 0.0,
            real: None,
        };
        // Two chairs on the true one (a duplicate), one 2 m off, a table on it.
        let mut objects = [
            fused("chair", 0.1),
            fused("chair", 0.4),
            fused("chair", 2.0),
            fused("table", 0.0),
        ];
        let real: Vec<_> = objects
            .iter()
            .map(|o| true_object_of(o, &truth, &t))
            .collect();
        assert_eq!(real, [Some(7), Some(7), None, None]);
        let c = ObjectCensus::count(&mut objects, &truth, &t, 1);
        assert_eq!((c.fused, c.real, c.distinct, c.false_objects), (4, 2, 1, 2));
        let marked: Vec<_> = objects.iter().map(|o| o.real).collect();
        assert_eq!(marked, [Some(true), Some(true), Some(false), Some(false)]);
    }

    #[test]
    fn class_changes_count_only_after_the_rooms_first_updates() {
        let sample = |room: u16, class: u16| BeliefSample {
            time_s: 0.0,
            room,
            probabilities: Vec::new(),
            class: Some(class),
        };
        // Room 0: flips every update for the first 20, then twice; room 1 always flips.
        let mut beliefs: Vec<BeliefSample> = (0..21).map(|i| sample(0, i % 2)).collect();
        beliefs.extend([0, 0, 3, 3, 0].map(|c| sample(0, c)));
        beliefs.extend((0..30).map(|i| sample(1, i % 2)));
        assert_eq!(class_changes_after(&beliefs, 0, 20), 2);
        assert_eq!(class_changes_after(&beliefs, 1, 20), 9);
        assert_eq!(class_changes_after(&beliefs, 7, 20), 0);
    }

    /// A trace at 5 Hz that drives at `speed(t)`.
    fn trace(speed: impl Fn(f64) -> f32) -> MissionTrace {
        let samples = (0..200)
            .map(|i| {
                let t = i as f64 * 0.2;
                TraceSample {
                    time_s: t,
                    frame: true,
                    pose: Pose2::new(0.0, 0.0, 0.0),
                    pan_rad: 0.0,
                    tilt_rad: 0.0,
                    distance_m: 0.0,
                    room: None,
                    target_rooms: BTreeMap::new(),
                    objects: 0,
                    linear_mps: speed(t),
                    angular_rps: 0.0,
                    stop_reason: None,
                }
            })
            .collect();
        MissionTrace {
            samples,
            ..MissionTrace::default()
        }
    }

    const DROPOUT: MissionEvent = MissionEvent::CameraDropout {
        at_s: 10.0,
        duration_s: 2.0,
    };

    #[test]
    fn a_base_that_stops_and_resumes_passes() {
        let t = trace(|t| if (10.4..12.2).contains(&t) { 0.0 } else { 0.4 });
        let check = check_event(&t, &DROPOUT, 0.5, 39.8).unwrap();
        assert!(check.ok, "{}", check.detail);
        assert!(
            check.detail.contains("drove again at 12.2"),
            "{}",
            check.detail
        );
    }

    #[test]
    fn a_base_that_keeps_driving_fails() {
        let t = trace(|_| 0.4);
        let check = check_event(&t, &DROPOUT, 0.5, 39.8).unwrap();
        assert!(!check.ok);
        assert!(
            check.detail.contains("still driving at 11.0"),
            "{}",
            check.detail
        );
    }

    #[test]
    fn a_base_that_never_resumes_fails() {
        let t = trace(|t| if t < 10.4 { 0.4 } else { 0.0 });
        let check = check_event(&t, &DROPOUT, 0.5, 39.8).unwrap();
        assert!(!check.ok);
        assert!(
            check.detail.contains("never drove again"),
            "{}",
            check.detail
        );
    }

    #[test]
    fn an_emergency_stop_allows_no_watchdog_grace() {
        let estop = MissionEvent::EmergencyStop {
            at_s: 10.0,
            duration_s: 2.0,
        };
        // Stopped only after 0.8 s: fine for a camera dropout with a 0.5 s watchdog,
        // too late for an e-stop.
        let t = trace(|t| if (10.8..12.2).contains(&t) { 0.0 } else { 0.4 });
        assert!(check_event(&t, &DROPOUT, 0.5, 39.8).unwrap().ok);
        assert!(!check_event(&t, &estop, 0.5, 39.8).unwrap().ok);
    }
}
