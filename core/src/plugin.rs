//! The plugin contract and the registry that builds plugins by name from a mission file.
//!
//! A plugin is a small type whose `build` only wires: resources, messages and systems
//! into stages. Plugins never call each other; stages talk through the world.

use crate::app::App;
use crate::error::CoreError;
use crate::policy::SearchPolicy;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;

/// A unit of behaviour that adds systems and resources to an [`App`].
pub trait Plugin: Send + Sync + 'static {
    /// A stable name, used in logs and to refuse adding the same plugin twice.
    fn name(&self) -> &str;
    /// Registers resources, messages and systems.
    fn build(&self, app: &mut App) -> Result<(), CoreError>;
}

/// The settings a mission file gives one plugin: the keys of its `[plugins.<role>]` table
/// other than `use`.
#[derive(Debug, Clone, Default)]
pub struct PluginSettings {
    /// The slot (perception, planner, ...).
    pub role: String,
    /// The chosen implementation.
    pub name: String,
    /// Its settings.
    pub table: toml::Table,
    /// Where they came from ("scenarios/x.toml:12:1"), for errors.
    pub origin: String,
}

impl PluginSettings {
    /// Settings with no keys, for building a plugin outside a mission file.
    pub fn empty(role: &str, name: &str) -> Self {
        Self {
            role: role.into(),
            name: name.into(),
            table: toml::Table::new(),
            origin: "defaults".into(),
        }
    }

    /// The sub-table `key` as settings of their own (empty when absent), e.g. a search
    /// policy's own keys under `[plugins.planner.policy]`.
    pub fn section(&self, key: &str) -> Self {
        let table = match self.table.get(key) {
            Some(toml::Value::Table(t)) => t.clone(),
            _ => toml::Table::new(),
        };
        Self {
            role: format!("{}.{key}", self.role),
            name: self.name.clone(),
            table,
            origin: self.origin.clone(),
        }
    }

    /// Deserialises the settings into the plugin's config type. Use
    /// `#[serde(deny_unknown_fields, default)]` on it so typos are refused.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, CoreError> {
        toml::Value::Table(self.table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| CoreError::Invalid {
                origin: format!("{} [plugins.{}]", self.origin, self.role),
                message: format!("settings for `{}`: {}", self.name, e.message().trim()),
            })
    }
}

/// Builds a plugin from its settings.
pub type PluginFactory =
    Box<dyn Fn(&PluginSettings) -> Result<Box<dyn Plugin>, CoreError> + Send + Sync>;

/// Builds a search policy from the settings of the `planner` slot.
pub type PolicyFactory =
    Box<dyn Fn(&PluginSettings) -> Result<Box<dyn SearchPolicy>, CoreError> + Send + Sync>;

/// Builds the plugin that runs a search policy (the search runner: target belief,
/// candidate actions, navigation goals) from the policy and the `planner` slot's settings.
pub type PolicyRunnerFactory = Box<
    dyn Fn(Box<dyn SearchPolicy>, &PluginSettings) -> Result<Box<dyn Plugin>, CoreError>
        + Send
        + Sync,
>;

/// Maps (role, name) to a plugin constructor.
#[derive(Default)]
pub struct PluginRegistry {
    factories: BTreeMap<String, BTreeMap<String, PluginFactory>>,
    policies: BTreeMap<String, PolicyFactory>,
    policy_runner: Option<PolicyRunnerFactory>,
}

/// The slot search policies fill.
pub const PLANNER_ROLE: &str = "planner";

impl PluginRegistry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers a constructor for `name` in `role`, replacing any earlier one.
    pub fn register<F>(&mut self, role: &str, name: &str, factory: F) -> &mut Self
    where
        F: Fn(&PluginSettings) -> Result<Box<dyn Plugin>, CoreError> + Send + Sync + 'static,
    {
        self.factories
            .entry(role.to_string())
            .or_default()
            .insert(name.to_string(), Box::new(factory));
        self
    }

    /// Registers a search policy: `[plugins] planner = "name"` then runs the search
    /// runner (see [`Self::set_policy_runner`]) with it. The one line a planner crate needs.
    pub fn register_policy<F>(&mut self, name: &str, factory: F) -> &mut Self
    where
        F: Fn(&PluginSettings) -> Result<Box<dyn SearchPolicy>, CoreError> + Send + Sync + 'static,
    {
        self.policies.insert(name.to_string(), Box::new(factory));
        self
    }

    /// Sets the plugin that runs every registered search policy (garvey-search's runner).
    pub fn set_policy_runner<F>(&mut self, factory: F) -> &mut Self
    where
        F: Fn(Box<dyn SearchPolicy>, &PluginSettings) -> Result<Box<dyn Plugin>, CoreError>
            + Send
            + Sync
            + 'static,
    {
        self.policy_runner = Some(Box::new(factory));
        self
    }

    /// Builds the plugin `settings.name` for `settings.role`; unknown names list the known ones.
    pub fn build(&self, settings: &PluginSettings) -> Result<Box<dyn Plugin>, CoreError> {
        if settings.role == PLANNER_ROLE
            && let Some(policy) = self.policies.get(&settings.name)
        {
            let runner = self
                .policy_runner
                .as_ref()
                .ok_or_else(|| CoreError::Plugin {
                    plugin: settings.name.clone(),
                    message:
                        "a search policy needs the search runner (garvey-search's `register`), \
                          and none is registered"
                            .into(),
                })?;
            return runner(policy(settings)?, settings);
        }
        let factory = self
            .factories
            .get(&settings.role)
            .and_then(|m| m.get(&settings.name))
            .ok_or_else(|| CoreError::UnknownPlugin {
                role: settings.role.clone(),
                name: settings.name.clone(),
                known: self.known(&settings.role),
            })?;
        factory(settings)
    }

    /// Whether `name` is registered for `role`.
    pub fn contains(&self, role: &str, name: &str) -> bool {
        self.factories
            .get(role)
            .is_some_and(|m| m.contains_key(name))
            || (role == PLANNER_ROLE && self.policies.contains_key(name))
    }

    /// Names registered for a role (search policies included for `planner`), sorted.
    pub fn known(&self, role: &str) -> Vec<String> {
        let mut names: Vec<String> = self
            .factories
            .get(role)
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        if role == PLANNER_ROLE {
            names.extend(self.policies.keys().cloned());
            names.sort();
            names.dedup();
        }
        names
    }

    /// Every role with at least one plugin, sorted.
    pub fn roles(&self) -> Vec<String> {
        let mut roles: Vec<String> = self.factories.keys().cloned().collect();
        if !self.policies.is_empty() && !roles.iter().any(|r| r == PLANNER_ROLE) {
            roles.push(PLANNER_ROLE.to_string());
            roles.sort();
        }
        roles
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::Stage;
    use bevy_ecs::prelude::*;
    use serde::Deserialize;

    #[derive(Resource, Default)]
    struct Greeting(String);

    #[derive(Deserialize, Default)]
    #[serde(deny_unknown_fields, default)]
    struct HelloConfig {
        word: String,
    }

    struct HelloPlugin(HelloConfig);

    impl Plugin for HelloPlugin {
        fn name(&self) -> &str {
            "hello"
        }
        fn build(&self, app: &mut App) -> Result<(), CoreError> {
            let word = self.0.word.clone();
            app.init_resource::<Greeting>()
                .add_systems(Stage::Decide, move |mut g: ResMut<Greeting>| {
                    g.0 = word.clone()
                });
            Ok(())
        }
    }

    fn registry() -> PluginRegistry {
        let mut r = PluginRegistry::new();
        r.register("greeter", "hello", |s| {
            Ok(Box::new(HelloPlugin(s.parse()?)))
        });
        r
    }

    #[test]
    fn builds_a_registered_plugin_by_name() {
        let mut settings = PluginSettings::empty("greeter", "hello");
        settings
            .table
            .insert("word".into(), toml::Value::String("hi".into()));
        let plugin = registry().build(&settings).unwrap();
        let mut app = App::new();
        app.add_boxed_plugin(plugin).unwrap();
        app.update();
        assert_eq!(app.world.resource::<Greeting>().0, "hi");
        assert_eq!(app.plugin_names(), ["hello"]);
        assert!(
            app.add_plugin(HelloPlugin(HelloConfig::default())).is_err(),
            "same plugin twice"
        );
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = registry()
            .build(&PluginSettings::empty("greeter", "howdy"))
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("unknown greeter plugin `howdy`") && err.contains("hello"),
            "{err}"
        );
    }

    #[test]
    fn bad_settings_name_the_field() {
        let mut settings = PluginSettings::empty("greeter", "hello");
        settings
            .table
            .insert("wrod".into(), toml::Value::String("hi".into()));
        let err = registry().build(&settings).err().unwrap().to_string();
        assert!(err.contains("wrod"), "{err}");
    }
}
