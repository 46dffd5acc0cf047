//! [`SoorPlugin`]: the `Understand`-stage systems that turn each frame's detections into
//! per-room scene beliefs. Registered as role `scene`, name `soor`.
//!
//! Per tick: spawn `Room` entities from the `FloorMap` if there are none; then, for every
//! `ObjectsObserved` message, find the rooms its detections stand in (by box centre) and
//! classify each of them, all in one batch, from
//! - `belief = "object_memory"` (default): every persistent object perception has fused
//!   into that room so far (`DetectedObject`, over frames and viewpoints); the room's
//!   `SceneBelief` becomes that distribution. A room seen piecewise (through a doorway,
//!   from a few viewpoints) is classified on the union of its pieces, the way the model is
//!   trained, instead of multiplying many small-view guesses into a confident wrong one.
//!   Rooms without persistent objects (no perception plugin spawning them) fall back to:
//! - `belief = "frames"`: the frame's own detections in that room, fused into the belief
//!   by log-linear pooling (`fusion.rs`).
//!
//! Boxes are expressed in the encoding frame (the current camera's upright frame from
//! `LatestFrame`, or the room frame). One `SceneObserved` is written per classified room.

use crate::classifier::SceneClassifier;
use crate::encoding::SceneObject;
use crate::fusion::FusionRule;
use garvey_core::ecs::{
    DetectedObject, FloorMap, InspectionState, LatestFrame, ObjectsObserved, Room, RoomId,
    SceneBelief, SceneObserved,
};
use garvey_core::frames::RigidTransform;
use garvey_core::geometry::OrientedBox;
use garvey_core::prelude::*;
use garvey_core::taxonomy::Taxonomy;
use glam::{Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Which frame boxes are encoded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EncodingFrame {
    /// The current camera's upright frame (x right, y forward, z up), as the models are
    /// trained (SUN RGB-D depth coordinates). Falls back to the room frame before the
    /// first camera frame arrives.
    #[default]
    UprightCamera,
    /// The room's frame: x along its longest wall, y across, z up; independent of where
    /// the robot stands.
    Room,
}

/// What a room's belief is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeliefSource {
    /// The classification of all persistent objects fused into the room so far
    /// (`DetectedObject`); falls back to `Frames` for a room that has none.
    #[default]
    ObjectMemory,
    /// Log-linear pooling of the per-frame classifications of the frame's detections.
    Frames,
}

/// Settings of `scene = "soor"` in a mission file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoorConfig {
    /// The classifier model (`.onnx`, with its `.toml` sidecar beside it). Relative paths
    /// are tried from the working directory, then from the garvey checkout.
    pub model: PathBuf,
    /// The encoding frame.
    pub frame: EncodingFrame,
    /// Detections (and persistent objects, by their confidence) below this score are
    /// ignored.
    pub min_score: f32,
    /// What a room's belief is computed from.
    pub belief: BeliefSource,
    /// The belief fusion rule of `belief = "frames"`.
    pub fusion: FusionRule,
    /// `belief = "object_memory"` follows the classification of the room's objects as a
    /// running mean with this time constant, seconds (0: the latest classification alone).
    /// The same memory classified from the next viewpoint, or with one false object more
    /// or less, gives another answer; raw, the ONNX missions' rooms changed their top
    /// class on 12-23 % of their frames.
    pub settle_s: f32,
    /// What the robot says a room is changes only when another class leads the one it
    /// said by more than this (`SceneBelief::settle`).
    pub settle_margin: f32,
}

impl Default for SoorConfig {
    fn default() -> Self {
        Self {
            model: PathBuf::from("assets/models/soor_gru_pairs.onnx"),
            frame: EncodingFrame::UprightCamera,
            min_score: 0.3,
            belief: BeliefSource::default(),
            fusion: FusionRule::default(),
            settle_s: 2.5,
            settle_margin: 0.05,
        }
    }
}

/// Resolves a model path: as given, else relative to the garvey checkout.
pub fn resolve_model_path(p: &Path) -> PathBuf {
    if p.is_absolute() || p.exists() {
        return p.to_path_buf();
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p);
    if repo.exists() { repo } else { p.to_path_buf() }
}

/// The plugin: a loaded classifier and its settings.
pub struct SoorPlugin {
    config: SoorConfig,
    classifier: Mutex<Option<SceneClassifier>>,
    /// The name it was chosen by (`soor`, or a baseline's: [`SCENE_BASELINES`]).
    name: &'static str,
}

/// The scene baselines a search is compared against, each this plugin with another
/// embedded model: (name in mission files, default model). `cooccurrence` is the SOOR GRU
/// on `Object(i) Object(j)` words only (what objects are in the room, not where), and
/// `bag_of_objects` counts objects per class: what the 3D relations add to the search.
pub const SCENE_BASELINES: [(&str, &str); 2] = [
    ("cooccurrence", "assets/models/soor_cooccurrence.onnx"),
    ("bag_of_objects", "assets/models/scene_bag_of_objects.onnx"),
];

/// The plugin's state in the world.
#[derive(Resource)]
pub struct SoorRuntime {
    /// The classifier (ORT sessions need `&mut` to run).
    pub classifier: Mutex<SceneClassifier>,
    /// Settings.
    pub config: SoorConfig,
}

impl SoorPlugin {
    /// The role this plugin fills.
    pub const ROLE: &'static str = "scene";
    /// Its name in mission files.
    pub const NAME: &'static str = "soor";

    /// Loads the model named in `config`, checked against `taxonomy`.
    pub fn new(config: SoorConfig, taxonomy: &Taxonomy) -> Result<Self, CoreError> {
        Self::named(Self::NAME, config, taxonomy)
    }

    /// [`SoorPlugin::new`], reported under `name` (a baseline of [`SCENE_BASELINES`]).
    pub fn named(
        name: &'static str,
        config: SoorConfig,
        taxonomy: &Taxonomy,
    ) -> Result<Self, CoreError> {
        for (field, v) in [
            ("settle_s", config.settle_s),
            ("settle_margin", config.settle_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CoreError::Plugin {
                    plugin: format!("scene = \"{name}\""),
                    message: format!("{field} must be a number of 0 or more, not {v}"),
                });
            }
        }
        let path = resolve_model_path(&config.model);
        let classifier = SceneClassifier::load(&path, taxonomy).map_err(|e| CoreError::Plugin {
            plugin: format!("scene = \"{name}\""),
            message: e.to_string(),
        })?;
        Ok(Self {
            config,
            classifier: Mutex::new(Some(classifier)),
            name,
        })
    }

    /// Spawns a `Room` (with a uniform `SceneBelief`) per map room, and keeps them in step
    /// with the map when it is replaced (a `/map` update): a room whose id is still there
    /// keeps its belief and takes the new polygon, a new room starts uniform, and a room
    /// gone from the map is despawned. Room ids are kept stable by the map's source.
    pub fn spawn_rooms(
        mut commands: Commands,
        map: Option<Res<FloorMap>>,
        taxonomy: Res<Taxonomy>,
        rooms: Query<(Entity, &Room)>,
    ) {
        let Some(map) = map else { return };
        if !rooms.is_empty() && !map.is_changed() {
            return;
        }
        let mut existing: BTreeMap<RoomId, Entity> = BTreeMap::new();
        for (e, room) in &rooms {
            match map.rooms.rooms.iter().find(|r| r.id == room.id) {
                Some(r) => {
                    // Through commands, as spawning is: no write access to rooms here, so
                    // nothing that reads them in this stage needs ordering against it.
                    if room.polygon != r.polygon {
                        commands.entity(e).insert(Room {
                            id: r.id,
                            polygon: r.polygon.clone(),
                        });
                    }
                    existing.insert(room.id, e);
                }
                None => commands.entity(e).despawn(),
            }
        }
        for r in map
            .rooms
            .rooms
            .iter()
            .filter(|r| !existing.contains_key(&r.id))
        {
            commands.spawn((
                Room {
                    id: r.id,
                    polygon: r.polygon.clone(),
                },
                SceneBelief::uniform(taxonomy.num_scenes()),
                InspectionState::default(),
            ));
        }
    }

    /// Adds a uniform belief to rooms that have none.
    pub fn add_missing_beliefs(
        mut commands: Commands,
        taxonomy: Res<Taxonomy>,
        rooms: Query<Entity, (With<Room>, Without<SceneBelief>)>,
    ) {
        for e in &rooms {
            commands
                .entity(e)
                .insert(SceneBelief::uniform(taxonomy.num_scenes()));
        }
    }

    /// Classifies, for each frame, the rooms it saw objects in (see the module header)
    /// and updates their beliefs.
    pub fn classify_frames(
        runtime: Res<SoorRuntime>,
        map: Option<Res<FloorMap>>,
        latest: Res<LatestFrame>,
        mut observed: MessageReader<ObjectsObserved>,
        mut scenes: MessageWriter<SceneObserved>,
        mut rooms: Query<(&Room, &mut SceneBelief)>,
        // When each room's memory belief was last updated, for the running mean.
        (memory, mut updated_s): (Query<&DetectedObject>, Local<BTreeMap<RoomId, f64>>),
    ) {
        let Some(map) = map else {
            observed.clear();
            return;
        };
        let config = &runtime.config;
        let mut classifier = runtime.classifier.lock().unwrap_or_else(|e| e.into_inner());
        for msg in observed.read() {
            let mut groups: BTreeMap<RoomId, Vec<(u16, OrientedBox)>> = BTreeMap::new();
            for d in &msg.detections {
                if d.score < config.min_score || !d.bbox_map.is_valid() {
                    continue;
                }
                let c = d.bbox_map.center;
                if let Some(room) = map.rooms.room_of_object(Vec2::new(c.x, c.y)) {
                    groups
                        .entry(room)
                        .or_default()
                        .push((d.class.0, d.bbox_map));
                }
            }
            let mut remembered = Vec::new();
            if config.belief == BeliefSource::ObjectMemory {
                for (room, boxes) in groups.iter_mut() {
                    let objects = room_memory(&memory, *room, config.min_score);
                    if !objects.is_empty() {
                        *boxes = objects;
                        remembered.push(*room);
                    }
                }
            }
            let mut ids = Vec::new();
            let mut objects: Vec<Vec<SceneObject>> = Vec::new();
            for (room, boxes) in &groups {
                let encoding_from_map = match (config.frame, &latest.0) {
                    (EncodingFrame::UprightCamera, Some(frame)) => {
                        frame.frames.map_from_upright_depth().inverse()
                    }
                    _ => match map.rooms.rooms.iter().find(|r| r.id == *room) {
                        Some(r) => room_frame(&r.polygon).inverse(),
                        None => RigidTransform::IDENTITY,
                    },
                };
                ids.push(*room);
                objects.push(
                    boxes
                        .iter()
                        .map(|(c, b)| scene_object(*c, b, &encoding_from_map))
                        .collect(),
                );
            }
            let refs: Vec<&[SceneObject]> = objects.iter().map(Vec::as_slice).collect();
            let results = match classifier.classify_batch(&refs) {
                Ok(r) => r,
                Err(e) => {
                    tracing::warn!("scene classification failed: {e}");
                    continue;
                }
            };
            for ((room, probs), objs) in ids.iter().zip(results).zip(&objects) {
                let Some(probs) = probs else { continue };
                for (r, mut belief) in &mut rooms {
                    if r.id != *room {
                        continue;
                    }
                    if remembered.contains(room) {
                        let dt = updated_s.get(room).map(|t| msg.stamp_s - t);
                        let weight = memory_weight(dt, config.settle_s);
                        set_belief(&mut belief, &probs, objs.len(), weight);
                        updated_s.insert(*room, msg.stamp_s);
                    } else {
                        config.fusion.fuse(&mut belief, &probs, objs.len());
                    }
                    belief.settle(config.settle_margin);
                }
                scenes.write(SceneObserved {
                    room: *room,
                    stamp_s: msg.stamp_s,
                    probabilities: probs,
                    objects: objs.len(),
                });
            }
        }
    }
}

/// The persistent objects fused into `room` with at least `min_confidence`, in id order
/// (so the classifier sees the same input for the same memory).
pub fn room_memory(
    memory: &Query<&DetectedObject>,
    room: RoomId,
    min_confidence: f32,
) -> Vec<(u16, OrientedBox)> {
    let mut v: Vec<&DetectedObject> = memory
        .iter()
        .filter(|o| o.room == Some(room) && o.confidence >= min_confidence && o.bbox.is_valid())
        .collect();
    v.sort_by_key(|o| o.id);
    v.into_iter().map(|o| (o.class.0, o.bbox)).collect()
}

/// The weight of a room's new memory classification, `dt_s` after its last one (None: its
/// first): 1 - exp(-dt / settle_s), so the running mean forgets at the same rate whatever
/// the camera's frame rate; 1 for the first and when `settle_s` is 0.
pub fn memory_weight(dt_s: Option<f64>, settle_s: f32) -> f32 {
    match dt_s {
        Some(dt) if settle_s > 0.0 => {
            (1.0 - (-(dt.max(0.0) as f32) / settle_s).exp()).clamp(0.0, 1.0)
        }
        _ => 1.0,
    }
}

/// `belief = "object_memory"`: the belief follows the classification of everything seen
/// in the room, `weight` of the way from what it was (1: it becomes the classification);
/// `evidence` is the number of objects it rests on.
pub fn set_belief(belief: &mut SceneBelief, probs: &[f32], objects: usize, weight: f32) {
    if objects == 0 || probs.len() != belief.probabilities.len() {
        return;
    }
    let w = if belief.frames == 0 {
        1.0
    } else {
        weight.clamp(0.0, 1.0)
    };
    for (b, p) in belief.probabilities.iter_mut().zip(probs) {
        *b += w * (p - *b);
    }
    let sum: f32 = belief.probabilities.iter().sum();
    if sum > 0.0 {
        belief.probabilities.iter_mut().for_each(|b| *b /= sum);
    }
    belief.evidence = objects as f32;
    belief.frames += 1;
}

/// A map-frame box as an encoder object in the frame `encoding_from_map` maps into.
pub fn scene_object(
    class: u16,
    b: &OrientedBox,
    encoding_from_map: &RigidTransform,
) -> SceneObject {
    let a = b.aabb_in(encoding_from_map);
    SceneObject {
        class,
        min: a.min.to_array().map(f64::from),
        max: a.max.to_array().map(f64::from),
    }
}

/// map_from_room: origin at the polygon's vertex centroid, x along its longest edge.
pub fn room_frame(polygon: &[Vec2]) -> RigidTransform {
    let n = polygon.len();
    let centroid = polygon.iter().copied().sum::<Vec2>() / n.max(1) as f32;
    let mut best = (0.0f32, Vec2::X);
    for i in 0..n {
        let e = polygon[(i + 1) % n] - polygon[i];
        if e.length() > best.0 {
            best = (e.length(), e);
        }
    }
    let yaw = best.1.y.atan2(best.1.x);
    RigidTransform::new(
        Quat::from_rotation_z(yaw),
        Vec3::new(centroid.x, centroid.y, 0.0),
    )
}

impl Plugin for SoorPlugin {
    fn name(&self) -> &str {
        self.name
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let classifier = self
            .classifier
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .ok_or_else(|| CoreError::Plugin {
                plugin: "scene = \"soor\"".into(),
                message: "built twice".into(),
            })?;
        app.insert_resource(SoorRuntime {
            classifier: Mutex::new(classifier),
            config: self.config.clone(),
        })
        .add_message::<ObjectsObserved>()
        .add_message::<SceneObserved>()
        .add_systems(
            Stage::Understand,
            (
                Self::spawn_rooms,
                Self::add_missing_beliefs,
                Self::classify_frames,
            )
                .chain(),
        );
        Ok(())
    }
}

/// Registers `scene = "soor"` and the baselines `cooccurrence` and `bag_of_objects`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register(SoorPlugin::ROLE, SoorPlugin::NAME, |s| {
        let config: SoorConfig = s.parse()?;
        Ok(Box::new(SoorPlugin::new(config, &Taxonomy::embedded())?))
    });
    for (name, model) in SCENE_BASELINES {
        registry.register(SoorPlugin::ROLE, name, move |s| {
            let mut config: SoorConfig = s.parse()?;
            if !s.table.contains_key("model") {
                config.model = PathBuf::from(model);
            }
            Ok(Box::new(SoorPlugin::named(
                name,
                config,
                &Taxonomy::embedded(),
            )?))
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_memory_belief_follows_its_classifications_as_a_running_mean() {
        // The first classification is taken whole; later ones move it by their weight.
        assert_eq!(memory_weight(None, 2.5), 1.0);
        assert_eq!(memory_weight(Some(0.2), 0.0), 1.0);
        let w = memory_weight(Some(0.2), 2.5);
        assert!((w - (1.0 - (-0.08f32).exp())).abs() < 1e-6, "{w}");
        // Three frames at 15 Hz weigh what one frame at 5 Hz does.
        let w15 = memory_weight(Some(1.0 / 15.0), 2.5);
        assert!(((1.0 - w15).powi(3) - (1.0 - w)).abs() < 1e-3);
        let mut b = SceneBelief::uniform(3);
        set_belief(&mut b, &[0.8, 0.1, 0.1], 4, w);
        assert!(
            (b.probabilities[0] - 0.8).abs() < 1e-6,
            "{:?}",
            b.probabilities
        );
        // One view that calls it class 1 moves the belief, not its class.
        set_belief(&mut b, &[0.1, 0.8, 0.1], 5, w);
        b.settle(0.05);
        assert_eq!(b.class().0, garvey_core::taxonomy::SceneClassId(0));
        assert!((b.probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!((b.frames, b.evidence), (2, 5.0));
        // Sustained, it does.
        for _ in 0..40 {
            set_belief(&mut b, &[0.1, 0.8, 0.1], 5, w);
            b.settle(0.05);
        }
        assert_eq!(b.class().0, garvey_core::taxonomy::SceneClassId(1));
    }

    #[test]
    fn settle_settings_must_be_numbers_of_zero_or_more() {
        let mut registry = PluginRegistry::new();
        register(&mut registry);
        let mut settings = garvey_core::plugin::PluginSettings::empty("scene", "soor");
        settings
            .table
            .insert("settle_s".into(), toml::Value::Float(-1.0));
        let err = registry.build(&settings).err().unwrap().to_string();
        assert!(err.contains("settle_s") && err.contains("-1"), "{err}");
    }

    #[test]
    fn the_scene_baselines_load_their_own_models_and_go_by_their_names() {
        let mut registry = PluginRegistry::new();
        register(&mut registry);
        for (name, model) in SCENE_BASELINES {
            let plugin = registry
                .build(&garvey_core::plugin::PluginSettings::empty("scene", name))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(plugin.name(), name);
            assert!(model.contains(name.split('_').next().unwrap()), "{model}");
        }
        let soor = registry
            .build(&garvey_core::plugin::PluginSettings::empty("scene", "soor"))
            .unwrap();
        assert_eq!(soor.name(), "soor");
    }

    #[test]
    fn room_frame_follows_the_longest_wall() {
        let poly = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 6.0),
            Vec2::new(-3.0, 6.0),
            Vec2::new(-3.0, 0.0),
        ];
        let t = room_frame(&poly);
        let p = t.inverse().transform_point(Vec3::new(-1.5, 5.0, 1.0));
        assert!((p - Vec3::new(2.0, 0.0, 1.0)).length() < 1e-5, "{p}");
    }

    #[test]
    fn boxes_become_their_extent_in_the_encoding_frame() {
        let b = OrientedBox::new(Vec3::new(2.0, 0.0, 0.5), Vec3::new(2.0, 1.0, 1.0), 0.0);
        let o = scene_object(
            3,
            &b,
            &RigidTransform::from_yaw_translation(std::f32::consts::FRAC_PI_2, Vec3::ZERO),
        );
        assert_eq!(o.class, 3);
        assert!(
            (o.min[0] + 0.5).abs() < 1e-5 && (o.max[1] - 3.0).abs() < 1e-5,
            "{o:?}"
        );
    }
}
