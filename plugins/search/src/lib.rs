//! garvey-search: indirect object search.
//!
//! Pure modules (no ECS), each tested alone:
//! - [`priors`]: P(target | scene) and P(target on support | scene), learned by counting
//!   over generated training worlds, stored with provenance in `assets/priors.toml`.
//! - [`belief`]: the target belief over rooms and surfaces, with negative evidence.
//! - [`nav_grid`]: clearance-inflated occupancy grid, A*, distance fields.
//! - [`follower`]: pure-pursuit path following and depth-image obstacle clearance.
//! - [`footprint_guard`]: rolls every drive command out with the chair's rectangle and
//!   swaps in the nearest safe one.
//! - [`route`]: routes the chair's rectangle can drive: A* over cell and heading, with
//!   turns in place and reversing.
//! - [`planner`]: the candidate actions every policy is offered, with gains and costs.
//! - [`policies`]: the built-in [`garvey_core::SearchPolicy`]s, `indirect`, `exhaustive`
//!   and `random`, one module each.
//!
//! ECS glue and evaluation:
//! - [`plugin`]: [`SearchPlugin`], the search runner behind the role `planner`: it runs
//!   whichever policy the slot names, and publishes core's `SearchIntent` and `SearchView`.
//! - [`scene_oracle`]: a ground-truth scene baseline, role `scene`, name `oracle`.
//! - [`kinematic_world`]: a light kinematic stand-in for the simulator, role `world`,
//!   name `kinematic`, for fast planner tests.
//! - [`episode`]: one headless episode with SPL inputs; [`suite`]: suites and batches.

pub mod belief;
pub mod episode;
pub mod follower;
pub mod footprint_guard;
pub mod kinematic_world;
pub mod nav_grid;
pub mod planner;
pub mod plugin;
pub mod policies;
pub mod priors;
pub mod route;
pub mod scene_oracle;
pub mod suite;

pub use plugin::{SearchConfig, SearchPlugin, SearchRuntime};

/// Registers the planners (`indirect`, `exhaustive`, `random`) and the ground-truth scene
/// oracle (`scene = "oracle"`).
pub fn register(registry: &mut garvey_core::PluginRegistry) {
    plugin::register(registry);
    scene_oracle::register(registry);
    kinematic_world::register(registry);
}
