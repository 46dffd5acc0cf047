//! garvey-navigation: the `navigation` slot, the layer between a planner and the safety
//! governor. A planner asks for a route to be driven (or to stop, hold, turn in place) with
//! core's `NavRequest`; this plugin alone turns that into the `DriveRequest` the governor
//! checks, in `NavSet` after the planners, and says what happened in `NavFeedback`.
//! Depends on garvey-core and the garvey-nav library only.
//!
//! - [`drive`]: one tick's command executed, pure: route following and the footprint guard.
//! - [`nav2_goals`]: a route handed to Nav2 instead (`navigator = "nav2"`), pure: the
//!   goal, the status the planner reads and the velocity passed on.
//! - [`NavigationPlugin`]: `navigation = "follower"` (the default), its settings
//!   (`[plugins.navigation]`) and its systems.

pub mod drive;
pub mod nav2_goals;
mod plugin;

pub use plugin::{NavigationConfig, NavigationPlugin, Navigator, register};
