//! How the mission is going.

use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};

/// How a mission ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum MissionOutcome {
    /// The target was detected with confidence.
    Found {
        /// Mission time, seconds.
        time_s: f64,
    },
    /// The time or distance budget ran out, or nothing is left to search.
    NotFound {
        /// Why the search stopped.
        reason: String,
    },
    /// Something broke (a sensor, a plugin).
    Aborted {
        /// What broke.
        reason: String,
    },
}

/// The mission's progress, written by the planner and read by reporters.
#[derive(Debug, Clone, PartialEq, Resource, Default, Serialize, Deserialize)]
pub struct MissionStatus {
    /// Set once the mission is over.
    pub outcome: Option<MissionOutcome>,
    /// Distance driven, metres.
    pub distance_m: f64,
    /// Collisions counted by the simulator or the bumper.
    pub collisions: u32,
}

impl MissionStatus {
    /// True once an outcome is set.
    pub fn is_over(&self) -> bool {
        self.outcome.is_some()
    }
}
