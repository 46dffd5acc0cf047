//! A chair wedged into a gap that no new route leaves backs out along the way it came.
//!
//! Apartment seed 17 (simulator world, oracle perception and scene): after 76 s the chair
//! stands beside the living room's coffee table with 8 cm to spare all round, where the
//! route planner's margins fit nowhere. Without backing out, every action was
//! unreachable and the episode ended "nothing left to search"; the keys were on the key
//! dish by the entrance.
//!
//! Since then the planner looks around from the start first and finds those keys at once,
//! so the test runs the planner and viewpoint as they were when the chair got trapped: no
//! look-around from where it stands, no pan sweep during look-arounds, and the detection
//! model's old 10-pixel floor, on the generator's plan (`map = "truth"`), where it was
//! trapped: on the robot map, now the default, the chair takes other routes.

use garvey_core::ecs::MissionOutcome;
use garvey_core::mission::{BuildingKind, Mission};
use garvey_core::taxonomy::Taxonomy;
use garvey_eval::episode::{EpisodeSpec, run_app};
use garvey_search::SearchRuntime;

#[test]
fn a_trapped_chair_backs_out_along_its_trail_and_finds_the_keys() {
    let spec = EpisodeSpec {
        building: BuildingKind::Apartment,
        seed: 17,
        target: "keys".into(),
        budget_s: 600.0,
        planner: "indirect".into(),
        perception: "oracle".into(),
        viewpoint: "nbv".into(),
        scene: "oracle".into(),
        world: "sim".into(),
        map: garvey_sim::map_source::MapSource::Truth,
        map_defects: None,
        camera: None,
        placement: Default::default(),
        start: Default::default(),
    };
    let mut registry = garvey_core::PluginRegistry::new();
    garvey_sim::register(&mut registry);
    garvey_perception::register(&mut registry);
    garvey_search::register(&mut registry);
    garvey_navigation::register(&mut registry);
    garvey_eval::register(&mut registry);
    garvey_viewpoint::register(&mut registry);
    let tax = Taxonomy::embedded();
    let text = spec
        .mission_toml()
        .replace(
            "planner = \"indirect\"",
            "planner = { use = \"indirect\", planning = { look_here = false }, detection = { min_pixels = 10.0 } }",
        )
        .replace(
            "viewpoint = \"nbv\"",
            "viewpoint = { use = \"nbv\", sweep_look_arounds = false }",
        );
    assert!(text.contains("look_here = false") && text.contains("sweep_look_arounds"));
    let m = Mission::from_toml_str(&text, "seed 17").unwrap();
    m.validate(&tax, &registry).unwrap();
    let mut app = m.build_app(tax, &registry, spec.seed).unwrap();
    let run = run_app(&mut app, spec.budget_s).unwrap();
    let rt = app.world.resource::<SearchRuntime>();
    let backed_out: Vec<&String> = rt
        .decisions
        .iter()
        .map(|(_, d)| d)
        .filter(|d| d.starts_with("trapped at"))
        .collect();
    assert!(
        !backed_out.is_empty(),
        "never backed out; decisions: {:?}",
        rt.decisions
    );
    assert!(
        matches!(run.outcome, MissionOutcome::Found { .. }),
        "{:?} after {backed_out:?}",
        run.outcome
    );
    assert_eq!(run.collisions, 0);
}
