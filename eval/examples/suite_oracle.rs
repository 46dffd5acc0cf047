//! Runs a suite (or its first N seeds) with the oracle detector and the oracle scene, the
//! way `garvey batch --scene oracle` does, from this crate alone (no SOOR models needed):
//!
//! `cargo run -p garvey-eval --example suite_oracle -- SUITE [PLANNER] [JOBS] [LIMIT] [VIEWPOINT]`
//!
//! Prints the summary as one JSON line and a line per episode on stderr.

use garvey_eval::suite::{PluginChoices, Suite, run_suite};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let mut suite = Suite::load(std::path::Path::new(&arg(
        1,
        "scenarios/suites/apartments_keys.toml",
    )))
    .unwrap_or_else(|e| panic!("{e}"));
    let limit: usize = arg(4, "0").parse().unwrap();
    if limit > 0 {
        suite.seeds.truncate(limit);
    }
    let mut registry = garvey_core::PluginRegistry::new();
    garvey_sim::register(&mut registry);
    garvey_perception::register(&mut registry);
    garvey_search::register(&mut registry);
    garvey_navigation::register(&mut registry);
    garvey_eval::register(&mut registry);
    garvey_viewpoint::register(&mut registry);
    let choices = PluginChoices {
        planner: Some(arg(2, "indirect")),
        perception: Some("oracle".into()),
        viewpoint: Some(arg(5, "nbv")),
        scene: Some("oracle".into()),
        map: None,
    };
    let jobs: usize = arg(3, "2").parse().unwrap();
    let progress = |n: usize, r: &garvey_eval::episode::EpisodeResult| {
        eprintln!(
            "{n:3} seed {:3} {:>5} {:6.1} s {:6.1} m coll {} spl {:.3} wall {:.1} s {}",
            r.seed, r.success, r.time_s, r.path_m, r.collisions, r.spl, r.wall_s, r.outcome
        );
    };
    let s = run_suite(&suite, &choices, &registry, jobs, &progress).unwrap();
    println!(
        "{{\"suite\": \"{}\", \"planner\": \"{}\", \"viewpoint\": \"{}\", \"episodes\": {}, \"success_rate\": {:.4}, \"spl\": {:.4}, \"mean_path_m\": {:.2}, \"mean_time_s\": {:.1}, \"collisions\": {}, \"wall_s\": {:.1}, \"failed\": {}}}",
        s.suite,
        s.planner,
        s.viewpoint,
        s.episodes,
        s.success_rate,
        s.spl,
        s.mean_path_m,
        s.mean_time_s,
        s.collisions,
        s.wall_s,
        s.failed.len()
    );
}
