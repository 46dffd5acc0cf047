//! The workspace's dependency rules, checked on the manifests with cargo itself:
//! - a plugin crate (`plugins/*`) depends on no other plugin crate: plugins meet through
//!   the contracts in garvey-core, never through each other; the libraries they share
//!   (garvey-nav, garvey-ros-msgs) depend on garvey-core only;
//! - garvey-search and garvey-perception (normal and dev edges, transitively) reach neither
//!   the simulator (garvey-sim) nor its physics (rapier3d);
//! - the robot's binary (`--no-default-features --features ros2`) links neither.

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The simulator's crates, which only the `sim` feature of the binary may pull in.
const SIMULATOR: [&str; 2] = ["garvey-sim", "rapier3d"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs cargo with `args` in the workspace root and returns its stdout.
fn cargo(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run cargo");
    assert!(
        out.status.success(),
        "cargo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("cargo prints UTF-8")
}

/// Every package `cargo tree` prints for `args` (with `--prefix none`), by name.
fn tree(args: &[&str]) -> BTreeSet<String> {
    let mut all = vec!["tree", "--prefix", "none"];
    all.extend_from_slice(args);
    cargo(&all)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

fn simulator_in(packages: &BTreeSet<String>) -> Vec<&str> {
    SIMULATOR
        .into_iter()
        .filter(|s| packages.contains(*s))
        .collect()
}

/// Every edge `plugin -> plugin` between crates under `plugins/`, of any kind (normal,
/// dev, build), as "from -> to".
fn plugin_to_plugin_edges() -> Vec<String> {
    let meta: Value =
        serde_json::from_str(&cargo(&["metadata", "--format-version", "1", "--no-deps"]))
            .expect("cargo metadata is JSON");
    let plugins = root().join("plugins");
    let is_plugin = |p: &Path| p.starts_with(&plugins);
    let mut edges = Vec::new();
    for package in meta["packages"].as_array().expect("packages") {
        let manifest = Path::new(package["manifest_path"].as_str().expect("manifest_path"));
        if !is_plugin(manifest) {
            continue;
        }
        let name = package["name"].as_str().expect("name");
        for dep in package["dependencies"].as_array().expect("dependencies") {
            let Some(path) = dep["path"].as_str() else {
                continue;
            };
            if is_plugin(Path::new(path)) {
                let kind = dep["kind"].as_str().unwrap_or("normal");
                edges.push(format!(
                    "{name} -> {} ({kind})",
                    dep["name"].as_str().expect("name")
                ));
            }
        }
    }
    edges.sort();
    edges.dedup();
    edges
}

#[test]
fn no_plugin_crate_depends_on_another() {
    let edges = plugin_to_plugin_edges();
    assert!(
        edges.is_empty(),
        "plugin crates depend on each other: {edges:#?}"
    );
}

/// The libraries plugins share (navigation, ROS 2 messages) are as plain as core: no
/// plugin crate and no simulator below them, or the rule above would be a formality.
#[test]
fn shared_libraries_depend_on_core_only() {
    let meta: Value =
        serde_json::from_str(&cargo(&["metadata", "--format-version", "1", "--no-deps"]))
            .expect("cargo metadata is JSON");
    for library in ["garvey-nav", "garvey-ros-msgs"] {
        let package = meta["packages"]
            .as_array()
            .expect("packages")
            .iter()
            .find(|p| p["name"] == library)
            .unwrap_or_else(|| panic!("no package {library}"));
        let local: Vec<&str> = package["dependencies"]
            .as_array()
            .expect("dependencies")
            .iter()
            .filter(|d| d["path"].is_string())
            .map(|d| d["name"].as_str().expect("name"))
            .collect();
        assert_eq!(local, ["garvey-core"], "{library} depends on {local:?}");
    }
}

#[test]
fn search_perception_and_navigation_do_not_reach_the_simulator() {
    for package in ["garvey-search", "garvey-perception", "garvey-navigation"] {
        let deps = tree(&["-p", package, "-e", "normal,dev"]);
        assert!(deps.contains(package), "cargo tree printed no {package}");
        let sim = simulator_in(&deps);
        assert!(sim.is_empty(), "{package} depends on {sim:?}");
    }
}

#[test]
fn the_robot_binary_links_no_simulator() {
    let deps = tree(&[
        "-p",
        "garvey",
        "--no-default-features",
        "--features",
        "ros2",
        "-e",
        "normal",
    ]);
    assert!(deps.contains("garvey-ros2"), "the ros2 build has no bridge");
    let sim = simulator_in(&deps);
    assert!(sim.is_empty(), "the ros2 build links {sim:?}");
}
