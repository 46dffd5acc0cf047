//! garvey-viewpoint: where the pan-tilt camera looks next. Depends on garvey-core only:
//! what the search is doing and knows it reads from core's `SearchIntent` and `SearchView`,
//! and it writes `ViewRequest`s and `CameraControl`.
//!
//! - [`nbv`]: the pure next-best-view selection (expected scene information gain while the
//!   room class is uncertain, expected target detection while searching, minus slew cost).
//! - [`sweep`]: the pan sweep of a look-around (nearer end of the range, then across).
//! - [`ViewpointPlugin`]: the `viewpoint` slot, `nbv` or the `fixed` ablation; it writes
//!   [`garvey_core::ecs::ViewRequest`] messages in `Stage::Decide`.

pub mod nbv;
mod plugin;
pub mod sweep;

pub use plugin::{ViewpointConfig, ViewpointPlugin, register};
