//! garvey-mission: one mission, end to end — runs it, traces it, reports it, draws it.
//! Depends on garvey-core only (no plugin crate, no simulator): what it knows of the world
//! as it really is comes from core's ground truth (`WorldTruth`), which a simulator fills.
//!
//! - [`trace`]: a `Record`-stage plugin that samples the robot, the beliefs and the
//!   decisions every camera frame into a [`trace::MissionTrace`].
//! - [`runner`]: ticks an [`garvey_core::App`] until the mission has an outcome or the
//!   budget runs out, reporting progress.
//! - [`report`]: the summary, the ground truth it is judged against, and `report.json`;
//!   [`plots`]: `beliefs.png`, `target.png`.
//! - [`found_share`]: a batch's `found_share.png`, the share of episodes found over
//!   mission time per planner (`garvey batch --report`).
//! - [`run_folder`]: the run folder's safe name, and its files written atomically.
//! - [`map_drawing`]: the one map drawer: a building's floor plan (`garvey sim map`) and,
//!   drawn over it, a simulated mission's `map.png`.

mod fonts;
pub mod found_share;
pub mod map_drawing;
pub mod plots;
pub mod report;
pub mod run_folder;
pub mod runner;
pub mod trace;
