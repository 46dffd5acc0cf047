//! The plugin registry of the `garvey` binary: every plugin crate registers its plugins
//! here under their roles, so mission files can select them by name.

use garvey_core::PluginRegistry;

/// A registry holding every plugin this binary ships.
pub fn plugins() -> PluginRegistry {
    let mut registry = PluginRegistry::new();
    // Each plugin crate adds one line here: `garvey_<crate>::register(&mut registry);`
    garvey_record::register(&mut registry);
    garvey_ros2::register(&mut registry);
    garvey_sim::register(&mut registry);
    garvey_soor::register(&mut registry);
    garvey_perception::register(&mut registry);
    garvey_search::register(&mut registry);
    garvey_viewpoint::register(&mut registry);
    registry
}
