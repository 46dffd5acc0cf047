//! garvey-search: indirect object search: the target belief, the search runner that
//! turns any [`garvey_core::SearchPolicy`] into routes and navigation requests (core's
//! `NavRequest`; the navigation plugin drives them), and the built-in policies. Depends on
//! garvey-core and the navigation library garvey-nav only: no plugin crate, no simulator.
//!
//! Pure modules (no ECS), each tested alone:
//! - [`priors`]: P(target | scene) and P(target on support | scene), learned by counting
//!   over generated training worlds, stored with provenance in `assets/priors.toml`.
//! - [`belief`]: the target belief over rooms and surfaces, with negative evidence.
//! - [`frontier`]: frontiers of a map being built (free next to unknown), with a pose
//!   to look from each: what the runner explores when nothing known is left to search;
//!   and the frontiers of the floor the camera has not had in view, for `frontier`.
//! - [`planner`]: the candidate actions every policy is offered, with gains and costs.
//! - [`policies`]: the built-in [`garvey_core::SearchPolicy`]s, `indirect`, `exhaustive`,
//!   `frontier` and `random`, one module each.
//!
//! ECS glue:
//! - [`plugin`]: [`SearchPlugin`], the search runner behind the role `planner`: it runs
//!   whichever policy the slot names, and publishes core's `SearchIntent` and `SearchView`.
//!
//! The crate does not know the simulator: episodes, suites, the kinematic test world, the
//! ground-truth scene oracle and the counting of the priors live in garvey-eval.

pub mod belief;
pub mod frontier;
pub mod planner;
pub mod plugin;
pub mod policies;
pub mod priors;

pub use plugin::{SearchConfig, SearchPlugin, SearchRuntime, SearchTuning};

/// Registers the planners (`indirect`, `exhaustive`, `frontier`, `random`).
pub fn register(registry: &mut garvey_core::PluginRegistry) {
    plugin::register(registry);
}
