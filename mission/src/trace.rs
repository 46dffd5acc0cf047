//! The per-frame trace of a mission: where the robot was, where it looked, what it
//! believed, and where it decided to go. Collected in the `Record` stage, so it sees
//! everything the tick produced.

use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    DetectedObject, FloorMap, FrameCaptured, LatestFrame, MissionClock, MissionStatus,
    NavigationGoal, PanTiltState, Robot, RobotPose, Room, SceneBelief, SceneObserved, TargetBelief,
    TargetFound, VisibleObject, WorldTruth,
};
use garvey_core::frames::Pose2;
use garvey_core::prelude::{App, CoreError, Plugin, Stage};
use garvey_core::safety::SafeDriveCommand;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// One sample per tick, so that a silent camera still leaves a record of what the base did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceSample {
    /// Mission time, seconds.
    pub time_s: f64,
    /// Whether a camera frame arrived in this tick.
    #[serde(default = "frame_default")]
    pub frame: bool,
    /// Robot pose in the map.
    pub pose: Pose2,
    /// Pan, radians.
    pub pan_rad: f32,
    /// Tilt, radians.
    pub tilt_rad: f32,
    /// Distance driven so far, metres.
    pub distance_m: f64,
    /// The room the robot is in, by the floor map.
    pub room: Option<u16>,
    /// Probability of the target per room.
    pub target_rooms: BTreeMap<u16, f32>,
    /// Fused objects known so far.
    pub objects: usize,
    /// Executed forward speed, m/s.
    pub linear_mps: f32,
    /// Executed turn rate, rad/s.
    #[serde(default)]
    pub angular_rps: f32,
    /// Why the governor is stopping the base, if it is.
    pub stop_reason: Option<String>,
}

impl TraceSample {
    /// Whether the base was commanded to move (drive or turn) in this tick.
    pub fn is_moving(&self) -> bool {
        self.linear_mps.abs() > 1e-3 || self.angular_rps.abs() > 1e-3
    }
}

fn frame_default() -> bool {
    true
}

/// A room's scene belief after an update.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeliefSample {
    /// Mission time, seconds.
    pub time_s: f64,
    /// The room.
    pub room: u16,
    /// Probability per scene class, taxonomy order.
    pub probabilities: Vec<f32>,
    /// What the robot said the room was (`SceneBelief::class`, the settled class).
    #[serde(default)]
    pub class: Option<u16>,
}

/// A decision: a new navigation goal, with the camera pose when it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionPoint {
    /// Mission time, seconds.
    pub time_s: f64,
    /// Robot pose when deciding.
    pub pose: Pose2,
    /// Pan when deciding, radians.
    pub pan_rad: f32,
    /// The goal chosen.
    pub goal: Pose2,
    /// Why (from the planner).
    pub reason: String,
}

/// Everything traced over a mission.
#[derive(Debug, Clone, PartialEq, Default, Resource, Serialize, Deserialize)]
pub struct MissionTrace {
    /// Per-frame samples.
    pub samples: Vec<TraceSample>,
    /// Scene-belief updates.
    pub beliefs: Vec<BeliefSample>,
    /// Navigation decisions.
    pub decisions: Vec<DecisionPoint>,
    /// Where and when the target was found.
    pub found: Option<FoundAt>,
    /// The true objects some frame showed in view ([`in_view`]), by the simulator's
    /// truth: what fusion should end with about as many objects as. None without truth.
    #[serde(default)]
    pub objects_in_view: Option<u32>,
}

/// Whether a frame showed a true object well enough for a detector to be asked to find
/// it: its visible mask box at least `MIN_VIEW_SIDE_PX` on both sides (half the side
/// fusion's view model expects of a 640-pixel-wide frame).
pub fn in_view(o: &VisibleObject) -> bool {
    let [x1, y1, x2, y2] = o.bbox_2d;
    x2 - x1 >= MIN_VIEW_SIDE_PX && y2 - y1 >= MIN_VIEW_SIDE_PX && o.pixels > 0
}

/// See [`in_view`].
pub const MIN_VIEW_SIDE_PX: f32 = 24.0;

/// The target detection that ended the search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FoundAt {
    /// Mission time, seconds.
    pub time_s: f64,
    /// Map position, metres.
    pub position: [f32; 3],
    /// Detection confidence.
    pub confidence: f32,
}

/// Installs the trace collector in the `Record` stage.
pub struct TracePlugin;

impl Plugin for TracePlugin {
    fn name(&self) -> &str {
        "trace"
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        app.init_resource::<MissionTrace>()
            .add_systems(Stage::Record, (record_trace, count_objects_in_view).chain());
        Ok(())
    }
}

/// Appends this tick's sample, belief updates, decisions and detection.
#[allow(clippy::too_many_arguments)]
fn record_trace(
    clock: Res<MissionClock>,
    status: Res<MissionStatus>,
    map: Option<Res<FloorMap>>,
    target: Option<Res<TargetBelief>>,
    drive: Res<SafeDriveCommand>,
    robot: Query<(&RobotPose, Option<&PanTiltState>), With<Robot>>,
    rooms: Query<(&Room, &SceneBelief)>,
    objects: Query<&DetectedObject>,
    mut frames: MessageReader<FrameCaptured>,
    mut scenes: MessageReader<SceneObserved>,
    mut goals: MessageReader<NavigationGoal>,
    mut found: MessageReader<TargetFound>,
    mut trace: ResMut<MissionTrace>,
) {
    let (pose, pan_tilt) = robot
        .single()
        .map(|(p, pt)| (p.0, pt.copied().unwrap_or_default()))
        .unwrap_or_default();
    for goal in goals.read() {
        trace.decisions.push(DecisionPoint {
            time_s: clock.time_s,
            pose,
            pan_rad: pan_tilt.pan_rad,
            goal: goal.pose,
            reason: goal.reason.clone(),
        });
    }
    let updated: Vec<u16> = scenes.read().map(|s| s.room.0).collect();
    for (room, belief) in rooms.iter().filter(|(r, _)| updated.contains(&r.id.0)) {
        trace.beliefs.push(BeliefSample {
            time_s: clock.time_s,
            room: room.id.0,
            probabilities: belief.probabilities.clone(),
            class: Some(belief.class().0.0),
        });
    }
    if let Some(f) = found.read().last() {
        trace.found.get_or_insert(FoundAt {
            time_s: f.stamp_s,
            position: f.position.to_array(),
            confidence: f.confidence,
        });
    }
    let frame = frames.read().count() > 0;
    let sample = TraceSample {
        time_s: clock.time_s,
        frame,
        pose,
        pan_rad: pan_tilt.pan_rad,
        tilt_rad: pan_tilt.tilt_rad,
        distance_m: status.distance_m,
        room: map
            .as_ref()
            .and_then(|m| m.rooms.room_at(glam::Vec2::new(pose.x, pose.y)))
            .map(|r| r.0),
        target_rooms: target
            .map(|t| t.rooms.iter().map(|(r, p)| (r.0, *p)).collect())
            .unwrap_or_default(),
        objects: objects.iter().count(),
        linear_mps: drive.linear_mps(),
        angular_rps: drive.angular_rps(),
        stop_reason: drive.stop_reason().map(|r| format!("{r:?}")),
    };
    trace.samples.push(sample);
}

/// Counts the distinct true objects the frames have shown in view (simulation only).
fn count_objects_in_view(
    truth: Option<Res<WorldTruth>>,
    latest: Res<LatestFrame>,
    mut frames: MessageReader<FrameCaptured>,
    mut seen: Local<BTreeSet<u32>>,
    mut trace: ResMut<MissionTrace>,
) {
    if frames.read().count() == 0 {
        return;
    }
    let Some(truth) = truth else { return };
    let Some(frame) = latest.0.as_ref().and_then(|f| truth.frame_at(f.stamp_s)) else {
        return;
    };
    seen.extend(frame.objects.iter().filter(|o| in_view(o)).map(|o| o.id.0));
    trace.objects_in_view = Some(seen.len() as u32);
}
