//! [`PerceptionPlugin`]: runs a [`Detector`] on each new frame in `Stage::Perceive`,
//! emits [`ObjectsObserved`], and keeps [`DetectedObject`] entities in step with the
//! fused objects (spawned, updated, despawned when stale), each assigned to the room of
//! the [`FloorMap`] its centre stands in.
//!
//! Registered in the role `perception` as `oracle` (simulator truth, [`OracleConfig`])
//! and `onnx` (the Faster R-CNN + Frustum PointNet pipeline, [`OnnxPipelineConfig`]);
//! both take a `fusion` table ([`FusionConfig`]).

use crate::detector::{Detection3d, Detector, FrameInput, FrameWarnings, StageLatency};
use crate::fusion::{FrameView, FusionConfig, FusionInput, ObjectFusion};
use crate::oracle::{OracleConfig, OracleDetector};
use crate::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    DetectedObject, FloorMap, FrameCaptured, LatestFrame, ObjectId, ObjectsObserved, WorldTruth,
};
use garvey_core::plugin::PluginSettings;
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, CoreError, Plugin, PluginRegistry, Stage};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Mutex;

/// Splits a plugin's settings into its `fusion` table and the rest, so a mission writes
/// `perception = { use = "oracle", miss_rate = 0.1, fusion = { stale_after_s = 3.0 } }`
/// and unknown keys in either part are still refused.
pub fn split_settings<T: serde::de::DeserializeOwned>(
    settings: &PluginSettings,
) -> Result<(T, FusionConfig), CoreError> {
    let mut rest = settings.clone();
    let fusion = match rest.table.remove("fusion") {
        Some(v) => {
            let mut f = settings.clone();
            f.role = format!("{}.fusion", settings.role);
            f.table = match v {
                toml::Value::Table(t) => t,
                other => {
                    return Err(CoreError::Invalid {
                        origin: format!("{} [plugins.{}]", settings.origin, settings.role),
                        message: format!("`fusion` must be a table, not {}", other.type_str()),
                    });
                }
            };
            f.parse()?
        }
        None => FusionConfig::default(),
    };
    Ok((rest.parse()?, fusion))
}

/// Counters the plugin keeps, for reports and tests.
#[derive(Debug, Clone, Default, PartialEq, Resource, Serialize, Deserialize)]
pub struct PerceptionStats {
    /// Frames processed.
    pub frames: u64,
    /// Detections emitted.
    pub detections: u64,
    /// Frames the detector failed on (logged, skipped).
    pub failed_frames: u64,
    /// Warnings summed over frames (empty frustums, invalid boxes, unknown classes).
    pub warnings: FrameWarnings,
    /// Stage timings summed over frames, milliseconds.
    pub latency_sum: StageLatency,
}

/// The running detector and fusion state.
#[derive(Resource)]
pub struct PerceptionState {
    // A Mutex makes the boxed detector Sync for the ECS; only this system touches it.
    detector: Mutex<Box<dyn Detector>>,
    /// The fused objects.
    pub fusion: ObjectFusion,
    entities: HashMap<ObjectId, Entity>,
}

/// The perception plugin.
pub struct PerceptionPlugin {
    name: &'static str,
    fusion: FusionConfig,
    detector: Mutex<Option<Box<dyn Detector>>>,
}

impl PerceptionPlugin {
    /// The plugin slot it fills.
    pub const ROLE: &'static str = "perception";

    /// A plugin around any detector.
    pub fn new(name: &'static str, detector: Box<dyn Detector>, fusion: FusionConfig) -> Self {
        Self {
            name,
            fusion,
            detector: Mutex::new(Some(detector)),
        }
    }

    /// The oracle over the embedded taxonomy.
    pub fn oracle(
        config: OracleConfig,
        fusion: FusionConfig,
        taxonomy: &Taxonomy,
    ) -> Result<Self, CoreError> {
        let detector = OracleDetector::new(config, taxonomy).map_err(plugin_error("oracle"))?;
        Ok(Self::new("perception-oracle", Box::new(detector), fusion))
    }

    /// The ONNX pipeline; fails naming the model file when one is missing or corrupt.
    pub fn onnx(
        config: OnnxPipelineConfig,
        fusion: FusionConfig,
        taxonomy: &Taxonomy,
    ) -> Result<Self, CoreError> {
        let detector = OnnxPipeline::load(&config, taxonomy).map_err(plugin_error("onnx"))?;
        Ok(Self::new("perception-onnx", Box::new(detector), fusion))
    }

    /// The perception system: one detector run per new frame, then fusion and entities.
    #[allow(clippy::too_many_arguments)]
    fn perceive(
        mut state: ResMut<PerceptionState>,
        mut stats: ResMut<PerceptionStats>,
        latest: Res<LatestFrame>,
        mut captured: MessageReader<FrameCaptured>,
        truth: Option<Res<WorldTruth>>,
        map: Option<Res<FloorMap>>,
        mut observed: MessageWriter<ObjectsObserved>,
        mut commands: Commands,
        mut objects: Query<&mut DetectedObject>,
    ) {
        if captured.read().last().is_none() {
            return;
        }
        let Some(frame) = latest.0.as_ref() else {
            return;
        };
        // The simulator's truth of this very frame, when there is a simulator.
        let input = FrameInput {
            frame,
            truth: truth
                .as_ref()
                .and_then(|t| t.frame_at(frame.stamp_s))
                .map(|f| f.objects.as_slice()),
        };
        let result = {
            let mut detector = state.detector.lock().unwrap_or_else(|e| e.into_inner());
            detector.detect(&input)
        };
        let detections = match result {
            Ok(d) => d,
            Err(e) => {
                stats.failed_frames += 1;
                tracing::warn!("perception: frame at {:.2} s skipped: {e}", frame.stamp_s);
                return;
            }
        };
        stats.frames += 1;
        stats.detections += detections.detections.len() as u64;
        stats.warnings.accumulate(&detections.warnings);
        stats.latency_sum.accumulate(&detections.latency);
        if detections.warnings.total() > 0 {
            tracing::debug!(
                "perception: frame at {:.2} s: {:?}",
                frame.stamp_s,
                detections.warnings
            );
        }
        let inputs: Vec<FusionInput> = detections
            .detections
            .iter()
            .map(Detection3d::fusion_input)
            .collect();
        let view = FrameView::new(frame);
        let update = state
            .fusion
            .update_in_view(frame.stamp_s, &inputs, |b| view.shows(b));
        for id in &update.removed {
            if let Some(e) = state.entities.remove(id) {
                commands.entity(e).despawn();
            }
        }
        let room_of = |p: glam::Vec3| map.as_ref().and_then(|m| m.rooms.room_at(p.truncate()));
        for id in update.created.iter().chain(&update.updated) {
            let Some(o) = state.fusion.get(*id) else {
                continue;
            };
            let component = DetectedObject {
                id: o.id,
                class: o.class,
                bbox: o.bbox,
                confidence: o.confidence,
                observations: o.observations,
                last_seen_s: o.last_seen_s,
                room: room_of(o.bbox.center),
            };
            match state.entities.get(id).copied() {
                Some(e) => {
                    if let Ok(mut c) = objects.get_mut(e) {
                        *c = component;
                    }
                }
                None => {
                    let e = commands.spawn(component).id();
                    state.entities.insert(*id, e);
                }
            }
        }
        observed.write(ObjectsObserved {
            stamp_s: frame.stamp_s,
            detections: detections
                .detections
                .iter()
                .map(|d| d.to_message())
                .collect(),
        });
    }
}

fn plugin_error<E: std::fmt::Display>(name: &'static str) -> impl Fn(E) -> CoreError {
    move |e| CoreError::Plugin {
        plugin: format!("perception = \"{name}\""),
        message: e.to_string(),
    }
}

impl Plugin for PerceptionPlugin {
    fn name(&self) -> &str {
        self.name
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let detector = self
            .detector
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .ok_or_else(|| CoreError::Plugin {
                plugin: self.name.into(),
                message: "built twice".into(),
            })?;
        app.insert_resource(detector.target_origin());
        app.insert_resource(PerceptionState {
            detector: Mutex::new(detector),
            fusion: ObjectFusion::new(self.fusion),
            entities: HashMap::new(),
        })
        .init_resource::<PerceptionStats>()
        .add_message::<ObjectsObserved>()
        .add_systems(Stage::Perceive, Self::perceive);
        Ok(())
    }
}

/// Registers `perception = "oracle"` and `perception = "onnx"`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register(PerceptionPlugin::ROLE, "oracle", |s| {
        let (config, fusion) = split_settings::<OracleConfig>(s)?;
        Ok(Box::new(PerceptionPlugin::oracle(
            config,
            fusion,
            &Taxonomy::embedded(),
        )?))
    });
    registry.register(PerceptionPlugin::ROLE, "onnx", |s| {
        let (config, fusion) = split_settings::<OnnxPipelineConfig>(s)?;
        Ok(Box::new(PerceptionPlugin::onnx(
            config,
            fusion,
            &Taxonomy::embedded(),
        )?))
    });
}
