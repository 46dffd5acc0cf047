//! The plugin registry of the `garvey` binary: every plugin crate registers its plugins
//! here under their roles, so mission files can select them by name. The simulator's
//! plugins (and the evaluation plugins that need it) come with the `sim` feature, the ROS 2
//! bridge with `ros2`.

use garvey_core::PluginRegistry;

/// A registry holding every plugin this binary ships.
pub fn plugins() -> PluginRegistry {
    let mut registry = PluginRegistry::new();
    // Each plugin crate adds one line here: `garvey_<crate>::register(&mut registry);`
    garvey_record::register(&mut registry);
    #[cfg(feature = "ros2")]
    garvey_ros2::register(&mut registry);
    #[cfg(feature = "sim")]
    garvey_sim::register(&mut registry);
    garvey_soor::register(&mut registry);
    garvey_perception::register(&mut registry);
    garvey_search::register(&mut registry);
    garvey_navigation::register(&mut registry);
    #[cfg(feature = "sim")]
    garvey_eval::register(&mut registry);
    garvey_viewpoint::register(&mut registry);
    // The example planner of examples/nearest_surface, a crate of its own.
    garvey_example_nearest_surface::register(&mut registry);
    registry
}

#[cfg(all(test, feature = "sim"))]
mod tests {
    use garvey_core::mission::Mission;
    use garvey_core::taxonomy::Taxonomy;

    /// Systems that touch the same data with no order between them run in whatever order
    /// the schedule's sort gives, which any added plugin may flip (the trace recorder did:
    /// the same seed's run changed between `garvey batch` and `garvey mission`). Every
    /// scenario, with each planner and viewpoint and the recorder `garvey mission` adds,
    /// must have none.
    #[test]
    fn every_scenario_schedule_orders_every_pair_of_conflicting_systems() {
        let registry = super::plugins();
        let taxonomy = Taxonomy::embedded();
        let mut checked = 0;
        for entry in std::fs::read_dir("scenarios").unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            // robot.toml is the real robot's (ROS 2 world), not a simulated mission.
            if !name.ends_with(".toml") || name == "robot.toml" {
                continue;
            }
            for (planner, viewpoint) in [
                ("indirect", "nbv"),
                ("exhaustive", "nbv"),
                ("random", "fixed"),
            ] {
                let mut mission = Mission::load(&path).unwrap();
                mission.set_plugin("perception", "oracle");
                mission.set_plugin("planner", planner);
                mission.set_plugin("viewpoint", viewpoint);
                mission.validate(&taxonomy, &registry).unwrap();
                let mut app = mission.build_app(taxonomy.clone(), &registry, 1).unwrap();
                app.add_plugin(garvey_mission::trace::TracePlugin).unwrap();
                let pairs = app.ambiguous_system_pairs().unwrap();
                assert_eq!(
                    pairs, 0,
                    "{name} with {planner} and {viewpoint}: {pairs} unordered pairs"
                );
                checked += 1;
            }
        }
        assert!(checked >= 15, "only {checked} apps checked");
    }
}
