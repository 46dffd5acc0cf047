//! The mission report: a summary for humans, and `report.json` with every figure of the
//! summary plus the per-frame trace. Everything but the `wall` section is a pure function
//! of scenario and seed, so two runs can be compared byte for byte.

use crate::trace::{FoundAt, MissionTrace};
use bevy_ecs::prelude::*;
use garvey_core::ecs::{DetectedObject, MissionOutcome, MissionStatus, Room, SceneBelief};
use garvey_core::mission::{ExpectedOutcome, PassCriteria};
use garvey_core::taxonomy::Taxonomy;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// What the simulator knows and the robot does not: true room classes and target position.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// True scene class name per room id.
    pub room_classes: BTreeMap<u16, String>,
    /// True target position, map frame.
    pub target_position: Option<[f32; 3]>,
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
    /// Top-1 accuracy over rooms with evidence and a known true class.
    pub room_accuracy: Option<f32>,
    /// Objects detected.
    pub objects: Vec<ObjectSummary>,
    /// True target position (simulation).
    pub target_position: Option<[f32; 3]>,
    /// Where it was found.
    pub found_at: Option<FoundAt>,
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
        let mut rooms: Vec<RoomSummary> = world
            .query::<(&Room, &SceneBelief)>()
            .iter(world)
            .map(|(room, belief)| {
                let has_evidence = belief.frames > 0;
                let (top, p) = belief.top();
                RoomSummary {
                    id: room.id.0,
                    true_class: truth.room_classes.get(&room.id.0).cloned(),
                    believed_class: has_evidence.then(|| taxonomy.scene_name(top).to_string()),
                    confidence: if has_evidence { p } else { 0.0 },
                    frames: belief.frames,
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
                });
            }
        }
        rooms.sort_by_key(|r| r.id);
        let judged: Vec<&RoomSummary> = rooms
            .iter()
            .filter(|r| r.believed_class.is_some() && r.true_class.is_some())
            .collect();
        let room_accuracy = (!judged.is_empty()).then(|| {
            judged
                .iter()
                .filter(|r| r.believed_class == r.true_class)
                .count() as f32
                / judged.len() as f32
        });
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
            })
            .collect();
        objects.sort_by_key(|o| o.id);
        let outcome = status.outcome.clone().unwrap_or(MissionOutcome::Aborted {
            reason: "mission did not end".into(),
        });
        let found = matches!(outcome, MissionOutcome::Found { .. });
        let time_s = match outcome {
            MissionOutcome::Found { time_s } => time_s,
            _ => trace.samples.last().map_or(0.0, |s| s.time_s),
        };
        let mut report = MissionReport {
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
            objects,
            target_position: truth.target_position,
            found_at: trace.found,
            pass: Vec::new(),
            passed: false,
            wall,
            trace,
        };
        report.pass = evaluate(&report, criteria);
        report.passed = report.pass.iter().all(|c| c.ok);
        report
    }

    /// The summary printed at the end of `garvey mission`.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let verdict = match &self.outcome {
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
        if let (Some(p), Some(f)) = (self.target_position, self.found_at) {
            let d = glam::Vec3::from(p).distance(glam::Vec3::from(f.position));
            let _ = writeln!(
                s,
                "  found at ({:.2}, {:.2}, {:.2}), {:.2} m from the true position",
                f.position[0], f.position[1], f.position[2], d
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
                    let _ = writeln!(
                        s,
                        "    room {:>2}: {truth:<16} -> {b:<16} p={:.2} ({} frames) {mark}",
                        r.id, r.confidence, r.frames
                    );
                }
                None => {
                    let _ = writeln!(s, "    room {:>2}: {truth:<16} -> not seen", r.id);
                }
            }
        }
        if let Some(a) = self.room_accuracy {
            let _ = writeln!(s, "  room-class accuracy {:.0}%", a * 100.0);
        }
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for o in &self.objects {
            *counts.entry(o.class.as_str()).or_default() += 1;
        }
        let listed: Vec<String> = counts.iter().map(|(c, n)| format!("{n} {c}")).collect();
        let _ = writeln!(
            s,
            "  objects detected ({}): {}",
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

    /// Writes `report.json` into `dir`.
    pub fn write_json(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(dir.join("report.json"), text)
    }
}

/// Evaluates the scenario's pass criteria against a report.
pub fn evaluate(report: &MissionReport, criteria: &PassCriteria) -> Vec<PassCheck> {
    let mut checks = Vec::new();
    if let Some(expect) = criteria.expect {
        let ok = match expect {
            ExpectedOutcome::Found => report.found,
            ExpectedOutcome::NotFound => matches!(report.outcome, MissionOutcome::NotFound { .. }),
        };
        checks.push(PassCheck {
            criterion: "outcome".into(),
            ok,
            detail: format!("expected {expect:?}, got {}", outcome_name(&report.outcome)),
        });
    }
    if let Some(t) = criteria.find_within_s {
        let ok = report.found && report.time_s <= t;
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

fn outcome_name(o: &MissionOutcome) -> &'static str {
    match o {
        MissionOutcome::Found { .. } => "found",
        MissionOutcome::NotFound { .. } => "not_found",
        MissionOutcome::Aborted { .. } => "aborted",
    }
}
