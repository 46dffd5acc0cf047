//! garvey-navigation: the `navigation` slot, the layer between a planner and the safety
//! governor. A planner asks for a route to be driven (or to stop, hold, turn in place) with
//! core's `NavRequest`; this plugin alone turns that into the `DriveRequest` the governor
//! checks, in `NavSet` after the planners, and says what happened in `NavFeedback`.
//! Depends on garvey-core and the garvey-nav library only.
//!
//! - [`drive`]: one tick's command executed, pure: route following and the footprint guard.
//! - [`NavigationPlugin`]: `navigation = "follower"` (the default), its settings
//!   (`[plugins.navigation]`) and its systems.

pub mod drive;
mod plugin;

pub use plugin::{NavigationConfig, NavigationPlugin, register};
