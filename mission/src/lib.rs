//! garvey-mission: one mission, end to end.
//!
//! - [`trace`]: a `Record`-stage plugin that samples the robot, the beliefs and the
//!   decisions every camera frame into a [`trace::MissionTrace`].
//! - [`runner`]: ticks an [`garvey_core::App`] until the mission has an outcome or the
//!   budget runs out, reporting progress.
//! - [`report`]: the summary and `report.json`; [`plots`]: `beliefs.png`, `target.png`.
//! - [`sim_view`]: ground truth and `map.png` for simulated missions.

pub mod plots;
pub mod report;
pub mod runner;
pub mod sim_view;
pub mod trace;
