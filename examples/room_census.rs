//! A complete garvey plugin: counts the fused objects in each room every tick.
use garvey_core::prelude::*;
use std::collections::BTreeMap;
/// Objects per room, refreshed every tick.
#[derive(Resource, Default, Debug)]
pub struct RoomCensus(pub BTreeMap<RoomId, usize>);
/// Settings from the mission file's `[plugins.census]` table.
#[derive(serde::Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CensusConfig {
    /// Ignore objects seen fewer times than this.
    pub min_observations: u32,
}
pub struct RoomCensusPlugin(pub CensusConfig);
impl Plugin for RoomCensusPlugin {
    fn name(&self) -> &str {
        "census"
    }
    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let min = self.0.min_observations;
        let count = move |objects: Query<&DetectedObject>, mut census: ResMut<RoomCensus>| {
            census.0.clear();
            let seen = objects.iter().filter(|o| o.observations >= min);
            for room in seen.filter_map(|o| o.room) {
                *census.0.entry(room).or_default() += 1;
            }
        };
        app.init_resource::<RoomCensus>()
            .add_systems(Stage::Understand, count);
        Ok(())
    }
}
/// Makes `[plugins] census = "room_census"` work in mission files.
pub fn register(registry: &mut PluginRegistry) {
    registry.register("census", "room_census", |s| {
        Ok(Box::new(RoomCensusPlugin(s.parse()?)))
    });
}

fn main() -> Result<(), CoreError> {
    let mut registry = PluginRegistry::new();
    register(&mut registry);
    let mut app = App::new();
    app.add_boxed_plugin(registry.build(&PluginSettings::empty("census", "room_census"))?)?;
    app.update();
    println!("{:?}", app.world.resource::<RoomCensus>());
    Ok(())
}
