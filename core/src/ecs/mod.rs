//! The robot's world as bevy_ecs data: components on entities (the robot, objects, rooms),
//! resources (clock, map, latest frame, mission, a simulator's ground truth), and messages
//! between stages.
//!
//! These are the only types stages share; a plugin never calls another plugin.

mod clock;
mod map;
mod messages;
mod mission_state;
mod nav;
mod objects;
mod robot;
mod rooms;
mod search;
mod sensing;
mod truth;

pub use clock::MissionClock;
pub use map::{CellState, Doorway, FloorMap, MapOrigin, OccupancyGrid, RoomGraph, RoomRegion};
pub use messages::{
    Detection, FrameCaptured, MissionEnded, NavigationGoal, ObjectsObserved, SceneObserved,
    TargetFound, ViewRequest,
};
pub use mission_state::{MissionOutcome, MissionStatus};
pub use nav::{
    ExternalGoalState, ExternalNavGoal, ExternalNavProgress, ExternalVelocity, FollowRoute, Leg,
    LiveObstacles, NavCommand, NavFeedback, NavProfile, NavRequest, NavStatus, Route,
};
pub use objects::{DetectedObject, ObjectId, TargetOrigin};
pub use robot::{BaseVelocity, PanTiltLimits, PanTiltState, Robot, RobotPose};
pub use rooms::{InspectionState, Room, RoomId, SceneBelief};
pub use search::{
    ActionKind, CameraControl, Candidate, FOUND_RADIUS_M, FoundTarget, IntendedAction, SearchGoal,
    SearchIntent, SearchPhase, SearchView, SurfaceBelief, SurfaceHypothesis, TargetBelief,
    set_aside_note,
};
pub use sensing::{CameraIntrinsics, LatestFrame, RgbdFrame};
pub use truth::{
    BuildingTruth, FrameTruth, ObjectTruth, RoomPlan, TruthObjectId, VisibleObject, WallTruth,
    WorldTruth,
};
