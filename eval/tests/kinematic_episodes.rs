//! Short end-to-end episodes on the kinematic stand-in world: the planners, the
//! navigation layer, the viewpoint selector, the governor and the scene oracle together,
//! a few seconds each.

use garvey_core::App;
use garvey_core::SearchPolicy;
use garvey_core::ecs::{MissionClock, MissionOutcome, SearchGoal};
use garvey_core::mission::{ActiveMission, Mission};
use garvey_core::plugin::PluginSettings;
use garvey_core::taxonomy::Taxonomy;
use garvey_eval::episode::run_app;
use garvey_eval::kinematic_world::{KinematicConfig, KinematicWorldPlugin};
use garvey_eval::scene_oracle::{SceneOracleConfig, SceneOraclePlugin};
use garvey_navigation::{NavigationConfig, NavigationPlugin};
use garvey_search::policies::{ExhaustivePolicy, IndirectPolicy};
use garvey_search::{SearchConfig, SearchPlugin};
use garvey_viewpoint::{ViewpointConfig, ViewpointPlugin};

fn app(seed: u64, policy: Box<dyn SearchPolicy>, nbv: bool, budget_s: f64) -> App {
    let text = format!(
        "[mission]\nname = \"t\"\nseed = {seed}\n[world]\nbuilding = \"apartment\"\n[target]\nclass = \"keys\"\n[budget]\ntime_s = {budget_s:?}\n"
    );
    let m = Mission::from_toml_str(&text, "test").unwrap();
    let tax = Taxonomy::embedded();
    let mut app = App::new();
    app.insert_resource(MissionClock::with_step(0.2))
        .insert_resource(SearchGoal {
            target: tax.object_id("keys").unwrap(),
            confirm_confidence: 0.5,
            confirm_frames: 3,
        })
        .insert_resource(ActiveMission {
            file: m.file.clone(),
            seed,
            origin: "test".into(),
        });
    app.add_plugin(KinematicWorldPlugin {
        config: KinematicConfig::default(),
    })
    .unwrap();
    app.add_plugin(SceneOraclePlugin {
        config: SceneOracleConfig::default(),
    })
    .unwrap();
    app.add_plugin(
        SearchPlugin::from_settings(policy, &PluginSettings::empty("planner", "test")).unwrap(),
    )
    .unwrap();
    // The planner only asks for routes and looks; the navigation layer drives.
    app.add_plugin(NavigationPlugin {
        config: NavigationConfig::default(),
    })
    .unwrap();
    app.add_plugin(ViewpointPlugin {
        active: nbv,
        config: ViewpointConfig::default(),
    })
    .unwrap();
    let _ = SearchConfig::default();
    app
}

#[test]
fn indirect_search_finds_the_keys_in_a_few_apartments() {
    let mut found = 0;
    for seed in [1u64, 2, 3] {
        let mut a = app(
            seed,
            Box::new(IndirectPolicy::new(SearchConfig::default().planning)),
            true,
            400.0,
        );
        let run = run_app(&mut a, 400.0).unwrap();
        eprintln!(
            "seed {seed}: {:?} in {:.0} s, {:.1} m, {} collisions",
            run.outcome, run.time_s, run.path_m, run.collisions
        );
        if matches!(run.outcome, MissionOutcome::Found { .. }) {
            found += 1;
        }
        // Collisions are measured, not asserted here: the kinematic stand-in stops the base
        // dead on any contact, so they are a figure of the batch report (see the lead's note).
    }
    assert!(found >= 2, "found {found} of 3");
}

#[test]
fn exhaustive_and_fixed_camera_also_run_to_an_outcome() {
    let mut a = app(4, Box::new(ExhaustivePolicy), false, 300.0);
    let run = run_app(&mut a, 300.0).unwrap();
    assert!(
        !matches!(run.outcome, MissionOutcome::Aborted { .. }),
        "{:?}",
        run.outcome
    );
}
