//! garvey-nav: how the chair gets somewhere: the occupancy grid inflated by its clearance,
//! A* and distance fields, routes its rectangle can drive, path following and the
//! footprint guard. A library, not a plugin: depends on garvey-core only, and has no ECS.
//!
//! - [`nav_grid`]: clearance-inflated occupancy grid, A*, distance fields.
//! - [`route`]: routes the chair's rectangle can drive: A* over cell and heading, with
//!   turns in place and reversing.
//! - [`follower`]: pure-pursuit path following and depth-image obstacle clearance.
//! - [`footprint_guard`]: rolls every drive command out with the chair's rectangle and
//!   swaps in the nearest safe one.
//! - [`obstacle_layer`]: the live obstacle layer, what depth sees that the map lacks,
//!   marked, cleared when seen through, and forgotten after a decay time.
//!
//! Planners and runners (garvey-search, garvey-eval) call these; the safety governor in
//! core still has the last word on every command.

pub mod follower;
pub mod footprint_guard;
pub mod nav_grid;
pub mod obstacle_layer;
pub mod route;
