//! garvey-eval: the evaluation harness, everything that measures the search in simulation.
//! It runs on the simulator, so it may depend on garvey-sim and on any plugin crate; no
//! plugin crate and nothing the robot's binary needs without the simulator depends on it.
//!
//! - [`episode`]: one headless episode with SPL inputs; [`suite`]: suites and batches;
//!   [`metrics`]: time-SPL, percentiles and the share found over time; [`shard`]: a
//!   batch split across machines (`--shard I/N`) and merged back (`--merge`);
//!   [`batch_report`]: the batch JSON, which a merge reads back.
//! - [`kinematic_world`]: a light kinematic stand-in for the simulator, role `world`,
//!   name `kinematic`, for fast planner tests.
//! - [`scene_oracle`]: a ground-truth scene baseline, role `scene`, name `oracle`.
//! - [`segmentation`]: rooms segmented in simulated robot maps, scored against the
//!   generator's (`garvey map eval`).
//! - [`prior_learning`]: the scene priors counted over generated training worlds
//!   (`garvey-learn-priors` writes `assets/priors.toml` with them; garvey-search loads it).

pub mod batch_report;
pub mod episode;
pub mod kinematic_world;
pub mod metrics;
pub mod prior_learning;
pub mod scene_oracle;
pub mod segmentation;
pub mod shard;
pub mod suite;

/// Registers the kinematic world (`world = "kinematic"`) and the ground-truth scene oracle
/// (`scene = "oracle"`).
pub fn register(registry: &mut garvey_core::PluginRegistry) {
    scene_oracle::register(registry);
    kinematic_world::register(registry);
}
