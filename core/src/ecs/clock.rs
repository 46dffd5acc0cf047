//! Mission time. The simulator advances it by a fixed step; on the real robot the ROS
//! bridge sets it from message stamps.

use bevy_ecs::prelude::Resource;

/// Seconds since the mission started, and the tick count.
#[derive(Debug, Clone, Copy, PartialEq, Resource)]
pub struct MissionClock {
    /// Ticks run so far.
    pub tick: u64,
    /// Mission time at the start of the current tick, seconds.
    pub time_s: f64,
    /// Length of one tick, seconds.
    pub dt_s: f64,
    /// When true, [`crate::App::update`] leaves the time alone (an external source sets it).
    pub external: bool,
}

impl Default for MissionClock {
    fn default() -> Self {
        Self {
            tick: 0,
            time_s: 0.0,
            dt_s: 0.1,
            external: false,
        }
    }
}

impl MissionClock {
    /// A clock with a fixed step.
    pub fn with_step(dt_s: f64) -> Self {
        Self {
            dt_s,
            ..Self::default()
        }
    }

    /// The mission time the next [`crate::App::update`] runs at: one step on, except on the
    /// first tick and where an external source sets the time (then the time as it stands).
    pub fn upcoming_s(&self) -> f64 {
        match self.tick > 0 && !self.external {
            true => self.time_s + self.dt_s,
            false => self.time_s,
        }
    }
}
