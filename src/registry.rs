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

    /// A floor map update mid-mission (a `/map` update, a map that grew) is taken by every
    /// plugin that plans or believes on the map: the scene plugin's rooms, the search and
    /// the navigation layer. The mission starts on a map that lacks the kitchen (its
    /// floor unknown, no room), where the mug is; the full map arrives after 10 s, and the
    /// mug is found in it.
    #[test]
    fn a_floor_map_update_mid_mission_is_taken_and_the_new_room_searched() {
        use garvey_core::ecs::{CellState, FloorMap, MissionOutcome, MissionStatus, Room};
        use garvey_search::SearchRuntime;
        let text = r#"
[mission]
name = "map_update"
seed = 1
[world]
building = "apartment"
[target]
class = "mug"
[plugins]
world = "sim"
perception = "oracle"
scene = "soor"
planner = "indirect"
viewpoint = "nbv"
[budget]
time_s = 300
"#;
        let registry = super::plugins();
        let taxonomy = Taxonomy::embedded();
        let mission = Mission::from_toml_str(text, "map_update.toml").unwrap();
        mission.validate(&taxonomy, &registry).unwrap();
        let mut app = mission.build_app(taxonomy.clone(), &registry, 1).unwrap();
        let full = app.world.resource::<FloorMap>().clone();
        // The kitchen of apartment 1 (where the mug is) is the room holding (13, -1.5).
        let kitchen = full
            .rooms
            .room_at(glam::Vec2::new(13.0, -1.5))
            .expect("apartment 1 has its kitchen there");
        let mut partial = full.clone();
        let region = full
            .rooms
            .rooms
            .iter()
            .find(|r| r.id == kitchen)
            .unwrap()
            .clone();
        partial.rooms.rooms.retain(|r| r.id != kitchen);
        partial.rooms.doorways.clear();
        let g = &mut partial.grid;
        for y in 0..g.height {
            for x in 0..g.width {
                let p = g.center_of(x, y);
                if region.contains(p) {
                    g.set(x, y, CellState::Unknown);
                }
            }
        }
        app.insert_resource(partial);
        let tick = |app: &mut garvey_core::App, until_s: f64| {
            while app.time_s() < until_s && !app.world.resource::<MissionStatus>().is_over() {
                app.update();
            }
        };
        tick(&mut app, 10.0);
        assert!(!app.world.resource::<MissionStatus>().is_over());
        let rooms_before = app.world.query::<&Room>().iter(&app.world).count();
        assert_eq!(rooms_before, full.rooms.rooms.len() - 1);
        app.insert_resource(full.clone());
        tick(&mut app, 300.0);
        let rooms: Vec<_> = app
            .world
            .query::<&Room>()
            .iter(&app.world)
            .map(|r| r.id)
            .collect();
        assert_eq!(rooms.len(), full.rooms.rooms.len(), "{rooms:?}");
        assert!(rooms.contains(&kitchen));
        let rt = app.world.resource::<SearchRuntime>();
        assert_eq!(rt.map_updates, 1);
        assert!(
            rt.vantages.contains_key(&kitchen),
            "the kitchen is reachable now"
        );
        let outcome = app.world.resource::<MissionStatus>().outcome.clone();
        assert!(
            matches!(outcome, Some(MissionOutcome::Found { .. })),
            "{outcome:?}"
        );
    }
}
