//! garvey-mission: one mission, end to end.
//!
//! - [`trace`]: a `Record`-stage plugin that samples the robot, the beliefs and the
//!   decisions every camera frame into a [`trace::MissionTrace`].
//! - [`runner`]: ticks an [`garvey_core::App`] until the mission has an outcome or the
//!   budget runs out, reporting progress.
//! - [`report`]: the summary and `report.json`.

pub mod plots;
pub mod report;
pub mod runner;
pub mod trace;
