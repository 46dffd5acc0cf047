//! Mission files: one TOML file declares the world, the robot, the target, which plugins
//! run with which settings, the budget and the pass criteria.
//!
//! Unknown keys are refused everywhere. Errors name the file, line and column, show the
//! line, and suggest the key that was probably meant.
//!
//! ```toml
//! [mission]
//! name = "apartment_keys"
//! seed = 7
//!
//! [world]
//! building = "apartment"
//!
//! [target]
//! class = "keys"
//!
//! [plugins]
//! perception = "oracle"                              # shorthand: the name only
//! planner = { use = "indirect", horizon = 3 }      # or a table: `use` plus settings
//! navigation = "follower"                            # the default: garvey drives itself
//!
//! [budget]
//! time_s = 600
//! ```

use crate::app::App;
use crate::ecs::{MissionClock, PanTiltLimits, SearchGoal};
use crate::error::CoreError;
use crate::plugin::{PluginRegistry, PluginSettings};
use crate::safety::SafetyLimits;
use crate::taxonomy::Taxonomy;
use crate::toml_error::{config_error, config_error_at, line_column};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A whole mission file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionFile {
    /// Name, seed, description.
    pub mission: MissionSection,
    /// The building to search.
    pub world: WorldSection,
    /// The robot's limits and camera.
    #[serde(default)]
    pub robot: RobotSection,
    /// What to find.
    pub target: TargetSection,
    /// Which implementation fills each plugin slot.
    #[serde(default)]
    pub plugins: BTreeMap<String, Spanned<PluginChoice>>,
    /// When to give up.
    pub budget: BudgetSection,
    /// What counts as a pass in tests.
    #[serde(default)]
    pub pass: PassCriteria,
    /// Scripted events (sensor dropouts, ...).
    #[serde(default)]
    pub events: Vec<MissionEvent>,
}

/// `[mission]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSection {
    /// Short name, used for report folders.
    pub name: String,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// World and noise seed; `--seed` overrides it.
    #[serde(default)]
    pub seed: u64,
}

/// The kind of building the simulator generates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BuildingKind {
    /// 4–8 rooms of a home.
    Apartment,
    /// 6–12 rooms of an office floor.
    Office,
}

/// `[world]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSection {
    /// Apartment or office.
    pub building: BuildingKind,
    /// Number of rooms; the generator picks within its range when absent.
    #[serde(default)]
    pub rooms: Option<u32>,
    /// Scene classes the building must contain (others are generated around them).
    #[serde(default)]
    pub scenes: Vec<Spanned<String>>,
    /// A taxonomy other than the embedded one.
    #[serde(default)]
    pub taxonomy: Option<PathBuf>,
}

/// Keys `[world]` once had that are a world generator's own settings now (the simulator's:
/// `world = { use = "sim", clutter = 3.0 }`), so that an old mission file is told exactly
/// what to change instead of only "unknown field".
const MOVED_WORLD_KEYS: [&str; 3] = ["clutter", "target_scene", "closed_scenes"];

/// The error for a `[world]` key that moved to the world plugin's settings, when `err`
/// is one.
fn moved_world_key(mut err: CoreError) -> CoreError {
    if let CoreError::Config {
        message,
        suggestion,
        ..
    } = &mut err
        && message.contains("expected one of `building`")
        && let Some(key) = MOVED_WORLD_KEYS
            .iter()
            .find(|k| message.starts_with(&format!("unknown field `{k}`")))
    {
        *message = format!(
            "`{key}` is no longer a `[world]` key: it is the simulator's setting now. Move \
             it into the world plugin's settings: under `[plugins]` write \
             `world = {{ use = \"sim\", {key} = ... }}` (or `{key} = ...` in a \
             `[plugins.world]` table with `use = \"sim\"`) and delete it from `[world]`"
        );
        *suggestion = None;
    }
    err
}

/// `[robot]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// Velocity, acceleration and watchdog limits.
    pub safety: SafetyLimits,
    /// Pan-tilt ranges and slew rate.
    pub pan_tilt: PanTiltLimits,
    /// Camera resolution, rate and range.
    pub camera: CameraSection,
}

/// `[robot.camera]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Frames per second.
    pub rate_hz: f32,
    /// Depth beyond this is invalid, metres.
    pub max_range_m: f32,
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            rate_hz: 5.0,
            max_range_m: 10.0,
        }
    }
}

/// `[target]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// Object class of the lost thing; must be in the taxonomy.
    pub class: Spanned<String>,
    /// Fused detection confidence (noisy-or of the frames' scores) at which it counts as
    /// found...
    #[serde(default = "default_confirm")]
    pub confirm_confidence: f32,
    /// ...once seen in at least this many frames: one frame's detection of a few pixels
    /// is not enough to stop the search.
    #[serde(default = "default_confirm_frames")]
    pub confirm_frames: u32,
}

fn default_confirm() -> f32 {
    0.5
}

fn default_confirm_frames() -> u32 {
    2
}

/// `[budget]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetSection {
    /// Mission time limit, seconds.
    pub time_s: f64,
    /// Distance limit, metres.
    #[serde(default)]
    pub distance_m: Option<f64>,
}

/// `[pass]`: checked by tests and by `garvey mission`'s exit code.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PassCriteria {
    /// The target must be found within this many seconds.
    pub find_within_s: Option<f64>,
    /// At most this many collisions.
    pub max_collisions: Option<u32>,
    /// At least this fraction of visited rooms classified correctly (top-1).
    pub min_room_accuracy: Option<f32>,
    /// The expected outcome; `not_found` for missions that must fail cleanly.
    pub expect: Option<ExpectedOutcome>,
}

/// The outcome a scenario expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpectedOutcome {
    /// The target is found.
    Found,
    /// The search ends without it, cleanly and with a reason.
    NotFound,
}

/// `[[events]]`: something scripted that happens during the mission.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum MissionEvent {
    /// The camera delivers nothing for a while.
    CameraDropout {
        /// Mission time it starts, seconds.
        at_s: f64,
        /// How long, seconds.
        duration_s: f64,
    },
    /// The emergency stop is pressed for a while.
    EmergencyStop {
        /// Mission time it starts, seconds.
        at_s: f64,
        /// How long, seconds.
        duration_s: f64,
    },
}

impl MissionEvent {
    /// Whether the event is in force at mission time `t_s`.
    pub fn active_at(&self, t_s: f64) -> bool {
        let (MissionEvent::CameraDropout { at_s, duration_s }
        | MissionEvent::EmergencyStop { at_s, duration_s }) = self;
        t_s >= *at_s && t_s < at_s + duration_s
    }
}

/// Which plugin fills a slot: `perception = "oracle"` or
/// `perception = { use = "oracle", miss_rate = 0.2 }` (or a `[plugins.perception]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct PluginChoice {
    /// The plugin's registered name.
    pub name: String,
    /// Its settings: every key but `use`.
    pub settings: toml::Table,
}

impl<'de> Deserialize<'de> for PluginChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct ChoiceVisitor;
        impl<'de> Visitor<'de> for ChoiceVisitor {
            type Value = PluginChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a plugin name, or a table with `use = \"name\"` and its settings")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<PluginChoice, E> {
                Ok(PluginChoice {
                    name: v.to_string(),
                    settings: toml::Table::new(),
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PluginChoice, A::Error> {
                let mut settings = toml::Table::new();
                let mut name = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key == "use" {
                        name = Some(map.next_value::<String>()?);
                    } else {
                        settings.insert(key, map.next_value::<toml::Value>()?);
                    }
                }
                let name = name.ok_or_else(|| de::Error::missing_field("use"))?;
                Ok(PluginChoice { name, settings })
            }
        }
        d.deserialize_any(ChoiceVisitor)
    }
}

/// A parsed mission file with its source, for errors that point into it.
#[derive(Debug, Clone)]
pub struct Mission {
    /// The parsed content.
    pub file: MissionFile,
    /// Where it came from.
    pub origin: String,
    /// The text, to turn spans into lines.
    pub text: String,
}

impl Mission {
    /// Reads and parses a mission file.
    pub fn load(path: &Path) -> Result<Self, CoreError> {
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses mission text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, CoreError> {
        let file: MissionFile =
            toml::from_str(text).map_err(|e| moved_world_key(config_error(origin, text, &e)))?;
        Ok(Self {
            file,
            origin: origin.to_string(),
            text: text.to_string(),
        })
    }

    /// Checks what parsing cannot: classes against the taxonomy, plugin names against the
    /// registry (and their settings), numbers that must be positive.
    pub fn validate(
        &self,
        taxonomy: &Taxonomy,
        registry: &PluginRegistry,
    ) -> Result<(), CoreError> {
        let at = |span: std::ops::Range<usize>, message: String| {
            config_error_at(&self.origin, &self.text, span.start, message)
        };
        let target = &self.file.target.class;
        taxonomy
            .object_id(target.get_ref())
            .map_err(|e| at(target.span(), e.to_string()))?;
        let w = &self.file.world;
        for scene in &w.scenes {
            taxonomy
                .scene_id(scene.get_ref())
                .map_err(|e| at(scene.span(), e.to_string()))?;
        }
        for (role, choice) in &self.file.plugins {
            let settings = self.plugin_settings_spanned(role, choice);
            registry
                .build(&settings)
                .map_err(|e| at(choice.span(), e.to_string()))?;
        }
        let b = &self.file.budget;
        if !(b.time_s.is_finite() && b.time_s > 0.0) {
            return Err(self.invalid(
                "budget.time_s",
                format!("must be a positive number of seconds, got {}", b.time_s),
            ));
        }
        if let Some(d) = b.distance_m.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(self.invalid(
                "budget.distance_m",
                format!("must be a positive number of metres, got {d}"),
            ));
        }
        let c = &self.file.robot.camera;
        if c.width == 0
            || c.height == 0
            || c.rate_hz.is_nan()
            || c.rate_hz <= 0.0
            || c.max_range_m.is_nan()
            || c.max_range_m <= 0.0
        {
            return Err(self.invalid(
                "robot.camera",
                "width, height, rate_hz and max_range_m must be positive".into(),
            ));
        }
        self.file.robot.safety.validate(&self.origin)?;
        self.file
            .robot
            .pan_tilt
            .validate()
            .map_err(|m| self.invalid("robot.pan_tilt", m))?;
        if !(0.0..=1.0).contains(&self.file.target.confirm_confidence) {
            return Err(self.invalid("target.confirm_confidence", "must be within 0..1".into()));
        }
        Ok(())
    }

    fn invalid(&self, field: &str, message: String) -> CoreError {
        CoreError::Invalid {
            origin: format!("{}: {field}", self.origin),
            message,
        }
    }

    fn plugin_settings_spanned(
        &self,
        role: &str,
        choice: &Spanned<PluginChoice>,
    ) -> PluginSettings {
        let (line, column) = line_column(&self.text, choice.span().start);
        PluginSettings {
            role: role.to_string(),
            name: choice.get_ref().name.clone(),
            table: choice.get_ref().settings.clone(),
            origin: format!("{}:{line}:{column}", self.origin),
        }
    }

    /// The settings for a plugin slot, or the slot's default plugin with no settings.
    pub fn plugin_settings(&self, role: &str, default: &str) -> PluginSettings {
        match self.file.plugins.get(role) {
            Some(choice) => self.plugin_settings_spanned(role, choice),
            None => PluginSettings::empty(role, default),
        }
    }

    /// Overrides a slot's plugin (from a CLI flag), keeping no settings of the old one.
    pub fn set_plugin(&mut self, role: &str, name: &str) {
        let span = self
            .file
            .plugins
            .get(role)
            .map(|c| c.span())
            .unwrap_or(0..0);
        self.file.plugins.insert(
            role.to_string(),
            Spanned::new(
                span,
                PluginChoice {
                    name: name.to_string(),
                    settings: toml::Table::new(),
                },
            ),
        );
    }
}

/// The plugin slots a mission fills, in build order, with the plugin each gets when the
/// mission file does not say. `None`: the slot stays empty unless the file names one.
pub const PLUGIN_SLOTS: [(&str, Option<&str>); 7] = [
    ("world", Some("sim")),
    ("perception", Some("onnx")),
    ("scene", Some("soor")),
    ("planner", Some("indirect")),
    ("navigation", Some("follower")),
    ("viewpoint", Some("nbv")),
    ("record", None),
];

/// The mission being run, as a resource: every plugin's `build` and systems read the
/// building, seed, target, budget and events from here rather than from their own files.
#[derive(Debug, Clone, bevy_ecs::prelude::Resource)]
pub struct ActiveMission {
    /// The parsed file.
    pub file: MissionFile,
    /// The seed in force (the file's, or `--seed`).
    pub seed: u64,
    /// Where the file came from.
    pub origin: String,
}

impl Mission {
    /// Builds an [`App`] for this mission: the mission, taxonomy, safety limits, clock and
    /// search goal as resources, then one plugin per slot in [`PLUGIN_SLOTS`] order, then
    /// any extra slots the file names, alphabetically.
    pub fn build_app(
        &self,
        taxonomy: Taxonomy,
        registry: &PluginRegistry,
        seed: u64,
    ) -> Result<App, CoreError> {
        let target = taxonomy
            .object_id(self.file.target.class.get_ref())
            .map_err(|e| {
                config_error_at(
                    &self.origin,
                    &self.text,
                    self.file.target.class.span().start,
                    e.to_string(),
                )
            })?;
        let mut app = App::new();
        let dt_s = (1.0 / self.file.robot.camera.rate_hz as f64).clamp(0.01, 1.0);
        app.insert_resource(taxonomy)
            .insert_resource(self.file.robot.safety)
            .insert_resource(MissionClock::with_step(dt_s))
            .insert_resource(SearchGoal {
                target,
                confirm_confidence: self.file.target.confirm_confidence,
                confirm_frames: self.file.target.confirm_frames.max(1),
            })
            .insert_resource(ActiveMission {
                file: self.file.clone(),
                seed,
                origin: self.origin.clone(),
            });
        let mut roles: Vec<(String, Option<String>)> = PLUGIN_SLOTS
            .iter()
            .map(|(r, d)| (r.to_string(), d.map(str::to_string)))
            .collect();
        for role in self.file.plugins.keys() {
            if !roles.iter().any(|(r, _)| r == role) {
                roles.push((role.clone(), None));
            }
        }
        for (role, default) in roles {
            let settings = match (self.file.plugins.get(&role), default) {
                (Some(choice), _) => self.plugin_settings_spanned(&role, choice),
                (None, Some(d)) => PluginSettings::empty(&role, &d),
                (None, None) => continue,
            };
            let plugin = registry.build(&settings)?;
            app.add_boxed_plugin(plugin)?;
        }
        Ok(app)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::App;
    use crate::plugin::Plugin;

    const GOOD: &str = r#"
[mission]
name = "apartment_keys"
seed = 3

[world]
building = "apartment"
scenes = ["kitchen", "bedroom"]

[target]
class = "keys"

[plugins]
perception = "oracle"
planner = { use = "indirect", horizon = 2 }

[budget]
time_s = 300

[[events]]
at_s = 20
kind = "camera_dropout"
duration_s = 2
"#;

    struct Nop(&'static str);
    impl Plugin for Nop {
        fn name(&self) -> &str {
            self.0
        }
        fn build(&self, _: &mut App) -> Result<(), CoreError> {
            Ok(())
        }
    }

    fn registry() -> PluginRegistry {
        let mut r = PluginRegistry::new();
        r.register("perception", "oracle", |_| Ok(Box::new(Nop("oracle"))));
        r.register("planner", "indirect", |s| {
            #[derive(Deserialize)]
            #[serde(deny_unknown_fields)]
            #[allow(dead_code)]
            struct Cfg {
                horizon: u32,
            }
            let _: Cfg = s.parse()?;
            Ok(Box::new(Nop("indirect")))
        });
        r
    }

    #[test]
    fn a_good_file_parses_and_validates() {
        let m = Mission::from_toml_str(GOOD, "good.toml").unwrap();
        m.validate(&Taxonomy::embedded(), &registry()).unwrap();
        assert_eq!(m.file.mission.seed, 3);
        assert_eq!(
            m.plugin_settings("planner", "x").table["horizon"].as_integer(),
            Some(2)
        );
        assert_eq!(m.plugin_settings("viewpoint", "nbv").name, "nbv");
        assert_eq!(
            m.file.events[0],
            MissionEvent::CameraDropout {
                at_s: 20.0,
                duration_s: 2.0
            }
        );
        assert!(m.file.events[0].active_at(21.0) && !m.file.events[0].active_at(22.0));
    }

    #[test]
    fn misspelt_key_names_line_column_and_suggestion() {
        let bad = GOOD.replace("seed = 3", "sede = 3");
        let err = Mission::from_toml_str(&bad, "bad.toml").unwrap_err();
        match &err {
            CoreError::Config {
                line,
                column,
                suggestion,
                ..
            } => {
                assert_eq!((*line, *column), (4, 1));
                assert_eq!(suggestion.as_deref(), Some("seed"));
            }
            other => panic!("wrong error {other:?}"),
        }
        let text = err.to_string();
        assert!(
            text.starts_with("bad.toml:4:1: unknown field `sede`"),
            "{text}"
        );
        assert!(text.contains("did you mean `seed`?"), "{text}");
    }

    /// An old file's generator key in `[world]` says where it went, at its line.
    #[test]
    fn a_moved_world_key_says_where_it_went() {
        let old = GOOD.replace("scenes = [\"kitchen\", \"bedroom\"]", "clutter = 3.0");
        let err = Mission::from_toml_str(&old, "old.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("old.toml:8:1: `clutter` is no longer a `[world]` key"),
            "{err}"
        );
        assert!(
            err.contains("world = { use = \"sim\", clutter = ... }"),
            "{err}"
        );
        assert!(err.contains("clutter = 3.0"), "{err}");
    }

    #[test]
    fn syntax_error_has_line_and_column() {
        let bad = GOOD.replace("time_s = 300", "time_s = = 300");
        let err = Mission::from_toml_str(&bad, "bad.toml").unwrap_err();
        let CoreError::Config { line, .. } = err else {
            panic!("{err:?}")
        };
        assert_eq!(line, 18);
    }

    #[test]
    fn unknown_class_points_at_its_line() {
        let bad = GOOD.replace("class = \"keys\"", "class = \"kyes\"");
        let m = Mission::from_toml_str(&bad, "bad.toml").unwrap();
        let err = m
            .validate(&Taxonomy::embedded(), &registry())
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("bad.toml:11:9: unknown object class `kyes`"),
            "{err}"
        );
        assert!(err.contains("keys"), "{err}");
    }

    #[test]
    fn unknown_plugin_lists_known_ones_at_its_line() {
        let bad = GOOD.replace("perception = \"oracle\"", "perception = \"magic\"");
        let m = Mission::from_toml_str(&bad, "bad.toml").unwrap();
        let err = m
            .validate(&Taxonomy::embedded(), &registry())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("bad.toml:14:14:"), "{err}");
        assert!(err.contains("known perception plugins: oracle"), "{err}");
        let bad = GOOD.replace("horizon = 2", "horizn = 2");
        let m = Mission::from_toml_str(&bad, "bad.toml").unwrap();
        let err = m
            .validate(&Taxonomy::embedded(), &registry())
            .unwrap_err()
            .to_string();
        assert!(err.contains("horizn"), "{err}");
    }

    #[test]
    fn build_app_fills_slots_in_order_with_defaults() {
        let mut r = registry();
        for (role, name) in [
            ("world", "sim"),
            ("scene", "soor"),
            ("navigation", "follower"),
            ("viewpoint", "nbv"),
            ("extra", "thing"),
        ] {
            r.register(role, name, move |_| Ok(Box::new(Nop(name))));
        }
        let text = GOOD.replace("[budget]", "[plugins.extra]\nuse = \"thing\"\n\n[budget]");
        let m = Mission::from_toml_str(&text, "good.toml").unwrap();
        let app = m.build_app(Taxonomy::embedded(), &r, 42).unwrap();
        assert_eq!(
            app.plugin_names(),
            [
                "sim", "oracle", "soor", "indirect", "follower", "nbv", "thing"
            ]
        );
        assert_eq!(app.world.resource::<ActiveMission>().seed, 42);
        let goal = app.world.resource::<SearchGoal>();
        assert_eq!(Taxonomy::embedded().object_name(goal.target), "keys");
    }

    #[test]
    fn safety_limits_above_a_hard_ceiling_are_refused_by_name() {
        let fast = format!("{GOOD}\n[robot.safety]\nmax_linear_mps = 50\n");
        let m = Mission::from_toml_str(&fast, "fast.toml").unwrap();
        let err = m
            .validate(&Taxonomy::embedded(), &registry())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("safety.max_linear_mps") && err.contains("ceiling of 1.5"),
            "{err}"
        );
    }

    #[test]
    fn bad_numbers_are_refused() {
        let bad = GOOD.replace("time_s = 300", "time_s = -1");
        let m = Mission::from_toml_str(&bad, "bad.toml").unwrap();
        assert!(
            m.validate(&Taxonomy::embedded(), &registry())
                .unwrap_err()
                .to_string()
                .contains("budget.time_s")
        );
    }
}
