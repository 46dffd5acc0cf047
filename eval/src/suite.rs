//! Suites of seeded episodes (`scenarios/suites/*.toml`) and their batch evaluation:
//! episodes in parallel (rayon), a crash reported as a failed episode with its seed, and
//! the summary `garvey batch` prints (success rate, SPL, path, time, collisions).
//!
//! ```toml
//! [suite]
//! building = "apartment"
//! target = "keys"
//! budget_s = 600
//! seed_range = [1, 100]     # or seeds = [1, 5, 9]
//! ```
//! Optional: `name`, `description`, `planner`, `perception`, `viewpoint`, `scene`, `world`,
//! `map`, `map_defects`, `camera`, `placement` (`lost`) and `start` (`random_room`).

use crate::episode::{EpisodeResult, EpisodeSpec, run_episode};
use crate::metrics;
use garvey_core::CoreError;
use garvey_core::mission::{BuildingKind, CameraSection};
use garvey_core::plugin::PluginRegistry;
use garvey_core::taxonomy::Taxonomy;
use garvey_core::toml_error::{config_error, config_error_at};
use garvey_maps::robot_map::RobotMapDefects;
use garvey_sim::generate::{StartPlace, TargetPlacement};
use garvey_sim::map_source::MapSource;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::Spanned;

/// A suite file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The one section.
    pub suite: SuiteSection,
}

/// `[suite]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteSection {
    /// Name for reports; the file name when absent.
    #[serde(default)]
    pub name: Option<String>,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// Apartment or office.
    pub building: BuildingKind,
    /// Target class.
    pub target: Spanned<String>,
    /// Mission time budget per episode, seconds.
    pub budget_s: Spanned<f64>,
    /// Explicit seeds.
    #[serde(default)]
    pub seeds: Option<Spanned<Vec<u64>>>,
    /// First and last seed, inclusive.
    #[serde(default)]
    pub seed_range: Option<Spanned<[u64; 2]>>,
    /// Planner plugin (default `indirect`).
    #[serde(default = "d_planner")]
    pub planner: String,
    /// Perception plugin (default `oracle`).
    #[serde(default = "d_perception")]
    pub perception: String,
    /// Viewpoint plugin (default `nbv`).
    #[serde(default = "d_viewpoint")]
    pub viewpoint: String,
    /// Scene plugin (default `soor` when registered, else `oracle`).
    #[serde(default)]
    pub scene: Option<String>,
    /// World plugin (default `sim`).
    #[serde(default = "d_world")]
    pub world: String,
    /// The floor map the robot is handed: `robot` (a robot map, rooms segmented by
    /// garvey; the default) or `truth` (the generator's plan, an ablation; see
    /// `garvey_sim::map_source`).
    #[serde(default)]
    pub map: MapSource,
    /// The robot map's defects (`[suite.map_defects]`: noise_cells, missing,
    /// missing_blob_radius_m, door_closed_probability, door_thickness_m); the simulator's
    /// default when absent.
    #[serde(default)]
    pub map_defects: Option<RobotMapDefects>,
    /// The camera (`[suite.camera]`, the fields of a mission's `[robot.camera]`); the
    /// mission default when absent.
    #[serde(default)]
    pub camera: Option<CameraSection>,
    /// Where the target lies: `table` (the placement table's odds, the default) or
    /// `lost` (never on the support, in the room, the table makes most likely: the first
    /// place a person looks has been looked at).
    #[serde(default)]
    pub placement: TargetPlacement,
    /// Where the chair starts: `entrance` (the default) or `random_room`.
    #[serde(default)]
    pub start: StartPlace,
}

fn d_planner() -> String {
    "indirect".into()
}
fn d_perception() -> String {
    "oracle".into()
}
fn d_viewpoint() -> String {
    "nbv".into()
}
fn d_world() -> String {
    "sim".into()
}

/// A parsed, checked suite.
#[derive(Debug, Clone)]
pub struct Suite {
    /// Name.
    pub name: String,
    /// Settings.
    pub section: SuiteSection,
    /// The seeds to run, in order.
    pub seeds: Vec<u64>,
}

impl Suite {
    /// Reads a suite file.
    pub fn load(path: &Path) -> Result<Self, CoreError> {
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
        let stem = path
            .file_stem()
            .map_or("suite".into(), |s| s.to_string_lossy().into_owned());
        Self::from_toml_str(&text, &path.display().to_string(), &stem)
    }

    /// Parses and checks suite text: seeds given one way and not empty, a positive budget,
    /// a target the taxonomy knows.
    pub fn from_toml_str(text: &str, origin: &str, default_name: &str) -> Result<Self, CoreError> {
        let file: SuiteFile = toml::from_str(text).map_err(|e| config_error(origin, text, &e))?;
        let s = file.suite;
        let at = |offset: usize, m: String| config_error_at(origin, text, offset, m);
        let seeds = match (&s.seeds, &s.seed_range) {
            (Some(_), Some(r)) => {
                return Err(at(
                    r.span().start,
                    "give `seeds` or `seed_range`, not both".into(),
                ));
            }
            (Some(list), None) => {
                if list.get_ref().is_empty() {
                    return Err(at(
                        list.span().start,
                        "the suite has no episodes: `seeds` is empty".into(),
                    ));
                }
                list.get_ref().clone()
            }
            (None, Some(r)) => {
                let [a, b] = *r.get_ref();
                if b < a {
                    return Err(at(
                        r.span().start,
                        format!(
                            "the suite has no episodes: seed_range [{a}, {b}] is empty (first > last)"
                        ),
                    ));
                }
                (a..=b).collect()
            }
            (None, None) => {
                return Err(CoreError::Invalid {
                    origin: format!("{origin}: [suite]"),
                    message: "the suite has no episodes: give `seeds = [...]` or `seed_range = [first, last]`".into(),
                });
            }
        };
        let b = *s.budget_s.get_ref();
        if !(b.is_finite() && b > 0.0) {
            return Err(at(
                s.budget_s.span().start,
                format!("budget_s must be a positive number of seconds, got {b}"),
            ));
        }
        Taxonomy::embedded()
            .object_id(s.target.get_ref())
            .map_err(|e| at(s.target.span().start, e.to_string()))?;
        Ok(Self {
            name: s.name.clone().unwrap_or_else(|| default_name.to_string()),
            section: s,
            seeds,
        })
    }

    /// The episode for one seed, with plugin overrides.
    pub fn episode(
        &self,
        seed: u64,
        choice: &PluginChoices,
        registry: &PluginRegistry,
    ) -> EpisodeSpec {
        let s = &self.section;
        let scene = choice.scene.clone().or(s.scene.clone()).unwrap_or_else(|| {
            if registry.contains("scene", "soor") {
                "soor".into()
            } else {
                "oracle".into()
            }
        });
        EpisodeSpec {
            building: s.building,
            seed,
            target: s.target.get_ref().clone(),
            budget_s: *s.budget_s.get_ref(),
            planner: choice.planner.clone().unwrap_or(s.planner.clone()),
            perception: choice.perception.clone().unwrap_or(s.perception.clone()),
            viewpoint: choice.viewpoint.clone().unwrap_or(s.viewpoint.clone()),
            scene,
            world: s.world.clone(),
            map: choice.map.unwrap_or(s.map),
            map_defects: s.map_defects.clone(),
            camera: s.camera,
            placement: s.placement,
            start: s.start,
        }
    }
}

/// Plugin choices from the command line (override the suite's).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PluginChoices {
    /// Planner.
    pub planner: Option<String>,
    /// Perception.
    pub perception: Option<String>,
    /// Viewpoint.
    pub viewpoint: Option<String>,
    /// Scene.
    pub scene: Option<String>,
    /// The robot's floor map.
    pub map: Option<MapSource>,
}

/// The figures of one batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchSummary {
    /// Suite name.
    pub suite: String,
    /// Planner used.
    pub planner: String,
    /// Viewpoint used.
    pub viewpoint: String,
    /// Perception used.
    pub perception: String,
    /// The floor map the robot had (`robot`, or `truth`: the simulator's plan).
    #[serde(default)]
    pub map: MapSource,
    /// What reported the target, in words ("target detector (target_detector.onnx)", or
    /// "simulator truth (...)", an ablation).
    #[serde(default)]
    pub target: String,
    /// Valid episodes run (every figure below is over these).
    pub episodes: usize,
    /// Episodes whose target has no drivable viewpoint, not run (ObjectNav's validity
    /// rule, [`crate::episode`]): seed and why.
    #[serde(default)]
    pub invalid: Vec<(u64, String)>,
    /// Fraction found within budget.
    pub success_rate: f64,
    /// Mean SPL over the valid episodes.
    pub spl: f64,
    /// Mean path driven over the valid episodes, metres.
    pub mean_path_m: f64,
    /// Mean time to find over successful episodes, seconds.
    pub mean_time_s: f64,
    /// Median time to find over successful episodes, seconds ([`crate::metrics`]).
    #[serde(default)]
    pub p50_time_s: f64,
    /// 90th percentile of the time to find over successful episodes, seconds.
    #[serde(default)]
    pub p90_time_s: f64,
    /// Mean time-SPL over the valid episodes ([`crate::metrics`]).
    #[serde(default)]
    pub time_spl: f64,
    /// Total collisions.
    pub collisions: u32,
    /// Episodes that crashed or could not start: seed and error.
    pub failed: Vec<(u64, String)>,
    /// Wall-clock seconds for the whole batch.
    pub wall_s: f64,
    /// Every episode, the invalid ones included.
    pub results: Vec<EpisodeResult>,
}

impl BatchSummary {
    /// Summarises episode results.
    pub fn from_results(
        suite: &str,
        spec: &EpisodeSpec,
        results: Vec<EpisodeResult>,
        wall_s: f64,
    ) -> Self {
        let valid: Vec<&EpisodeResult> = results.iter().filter(|r| r.valid).collect();
        let n = valid.len().max(1) as f64;
        let found: Vec<&EpisodeResult> = valid.iter().copied().filter(|r| r.success).collect();
        let found_s = metrics::found_times_s(&results);
        Self {
            suite: suite.into(),
            planner: spec.planner.clone(),
            viewpoint: spec.viewpoint.clone(),
            perception: spec.perception.clone(),
            map: spec.map,
            target: results
                .iter()
                .find_map(|r| r.target_source.as_ref())
                .map(|t| {
                    let ablation = if t.simulator_truth {
                        " (an ablation)"
                    } else {
                        ""
                    };
                    format!("{}{ablation}", t.description)
                })
                .unwrap_or_else(|| "unknown (no episode ran)".into()),
            episodes: valid.len(),
            invalid: results
                .iter()
                .filter(|r| !r.valid)
                .map(|r| (r.seed, r.outcome.clone()))
                .collect(),
            success_rate: found.len() as f64 / n,
            spl: valid.iter().map(|r| r.spl).sum::<f64>() / n,
            mean_path_m: valid.iter().map(|r| r.path_m).sum::<f64>() / n,
            mean_time_s: if found.is_empty() {
                f64::NAN
            } else {
                found.iter().map(|r| r.time_s).sum::<f64>() / found.len() as f64
            },
            p50_time_s: metrics::quantile(&found_s, 0.5),
            p90_time_s: metrics::quantile(&found_s, 0.9),
            time_spl: valid.iter().map(|r| r.time_spl).sum::<f64>() / n,
            collisions: valid.iter().map(|r| r.collisions).sum(),
            failed: results
                .iter()
                .filter_map(|r| r.error.as_ref().map(|e| (r.seed, e.clone())))
                .collect(),
            wall_s,
            results,
        }
    }
}

/// Runs every episode of a suite on `jobs` threads; `progress` is called after each
/// episode with the number done. A panicking episode becomes a failed result.
pub fn run_suite(
    suite: &Suite,
    choice: &PluginChoices,
    registry: &PluginRegistry,
    jobs: usize,
    progress: &(dyn Fn(usize, &EpisodeResult) + Sync),
) -> Result<BatchSummary, String> {
    let taxonomy = Taxonomy::embedded();
    let t0 = std::time::Instant::now();
    let done = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let first = suite.episode(suite.seeds[0], choice, registry);
    for (role, name) in [
        ("planner", &first.planner),
        ("perception", &first.perception),
        ("viewpoint", &first.viewpoint),
        ("scene", &first.scene),
        ("world", &first.world),
    ] {
        if !registry.contains(role, name) {
            let known = registry.known(role);
            return Err(format!(
                "unknown {role} plugin `{name}`; known {role} plugins: {}",
                if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                }
            ));
        }
    }
    let results: Vec<EpisodeResult> = pool.install(|| {
        suite
            .seeds
            .par_iter()
            .map(|&seed| {
                let spec = suite.episode(seed, choice, registry);
                let e0 = std::time::Instant::now();
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_episode(&spec, registry, &taxonomy)
                }));
                let r = match r {
                    Ok(Ok(r)) => r,
                    Ok(Err(e)) => EpisodeResult::failed(seed, e, e0.elapsed().as_secs_f64()),
                    Err(panic) => {
                        let msg = panic
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_else(|| "unknown panic".into());
                        EpisodeResult::failed(
                            seed,
                            format!("panicked: {msg}"),
                            e0.elapsed().as_secs_f64(),
                        )
                    }
                };
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                progress(n, &r);
                r
            })
            .collect()
    });
    Ok(BatchSummary::from_results(
        &suite.name,
        &first,
        results,
        t0.elapsed().as_secs_f64(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_three_line_suite_parses_with_defaults() {
        let s = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\nseed_range = [3, 5]\n",
            "s.toml",
            "s",
        )
        .unwrap();
        assert_eq!(s.seeds, vec![3, 4, 5]);
        assert_eq!(s.section.planner, "indirect");
        assert_eq!(s.name, "s");
        assert_eq!(s.section.camera, None);
    }

    #[test]
    fn a_suite_camera_reaches_every_episode_and_a_misspelt_field_is_refused() {
        let text = "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\nseeds = [1]\n\n\
                    [suite.camera]\nwidth = 640\nheight = 480\n";
        let s = Suite::from_toml_str(text, "s.toml", "s").unwrap();
        let spec = s.episode(1, &PluginChoices::default(), &PluginRegistry::new());
        let camera = spec.camera.unwrap();
        assert_eq!((camera.width, camera.height), (640, 480));
        assert_eq!(camera.rate_hz, CameraSection::default().rate_hz);
        let err = Suite::from_toml_str(&text.replace("height", "heigth"), "s.toml", "s")
            .unwrap_err()
            .to_string();
        assert!(err.contains("s.toml:9:") && err.contains("heigth"), "{err}");
    }

    #[test]
    fn empty_and_bad_suites_are_refused_with_line_numbers() {
        let err = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\nseeds = []\n",
            "s.toml",
            "s",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("s.toml:5:") && err.contains("no episodes"),
            "{err}"
        );
        let err = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\n",
            "s.toml",
            "s",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("no episodes"), "{err}");
        let err = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"kyes\"\nbudget_s = 300\nseeds = [1]\n",
            "s.toml",
            "s",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("s.toml:3:") && err.contains("keys"), "{err}");
        let err = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudjet_s = 300\nseeds = [1]\n",
            "s.toml",
            "s",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("s.toml:4:1") && err.contains("budget_s"),
            "{err}"
        );
    }

    #[test]
    fn invalid_episodes_count_in_no_figure() {
        let ok = |seed, success, path_m| EpisodeResult {
            seed,
            success,
            outcome: if success {
                "found"
            } else {
                "not found: budget"
            }
            .into(),
            time_s: 10.0,
            path_m,
            collisions: 1,
            shortest_path_m: Some(2.0),
            spl: if success { 0.5 } else { 0.0 },
            valid: true,
            wall_s: 1.0,
            error: None,
            target_source: None,
            shortest_time_s: Some(4.0),
            time_spl: if success { 0.4 } else { 0.0 },
        };
        let results = vec![
            ok(1, true, 4.0),
            ok(2, false, 8.0),
            EpisodeResult::invalid(3, "no pose within reach".into(), 0.1),
        ];
        let spec = Suite::from_toml_str(
            "[suite]\nbuilding = \"apartment\"\ntarget = \"keys\"\nbudget_s = 300\nseeds = [1, 2, 3]\n",
            "s.toml",
            "s",
        )
        .unwrap()
        .episode(1, &PluginChoices::default(), &PluginRegistry::new());
        let s = BatchSummary::from_results("s", &spec, results, 1.0);
        assert_eq!(s.episodes, 2);
        assert_eq!(s.success_rate, 0.5);
        assert_eq!(s.mean_path_m, 6.0);
        assert_eq!(s.spl, 0.25);
        assert_eq!(s.time_spl, 0.2);
        assert_eq!((s.p50_time_s, s.p90_time_s), (10.0, 10.0));
        assert_eq!(s.collisions, 2);
        assert!(s.failed.is_empty());
        assert_eq!(s.invalid.len(), 1);
        assert_eq!(s.invalid[0].0, 3);
        assert!(
            s.invalid[0].1.starts_with("invalid: no pose"),
            "{:?}",
            s.invalid
        );
        assert_eq!(s.results.len(), 3);
    }

    #[test]
    fn the_shipped_suites_parse() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/suites");
        let a = Suite::load(&root.join("apartments_keys.toml")).unwrap();
        assert_eq!(a.seeds.len(), 100);
        let o = Suite::load(&root.join("offices_phone.toml")).unwrap();
        assert_eq!(o.seeds.len(), 50);
        // The lost-object suites: one per target in apartments, three in offices.
        let mut lost: Vec<_> = std::fs::read_dir(root.join("lost"))
            .unwrap()
            .map(|e| Suite::load(&e.unwrap().path()).unwrap())
            .collect();
        lost.sort_by(|a, b| a.name.cmp(&b.name));
        assert_eq!(lost.len(), 9);
        for s in &lost {
            assert_eq!(s.section.placement, TargetPlacement::Lost, "{}", s.name);
            assert_eq!(s.section.start, StartPlace::RandomRoom, "{}", s.name);
            assert!(s.seeds.len() >= 50, "{}", s.name);
        }
    }
}
