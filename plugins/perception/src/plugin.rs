//! [`PerceptionPlugin`]: runs a [`Detector`] on each new frame in `Stage::Perceive`,
//! emits [`ObjectsObserved`], and keeps [`DetectedObject`] entities in step with the
//! fused objects (spawned, updated, despawned when stale), each assigned to the room of
//! the [`FloorMap`] its centre stands in.
//!
//! Registered in the role `perception` as `oracle` (simulator truth, [`OracleConfig`])
//! and `onnx` (the Faster R-CNN + Frustum PointNet pipeline, [`OnnxPipelineConfig`]);
//! both take a `fusion` table ([`FusionConfig`]) and `max_consecutive_failures`: that many
//! frames in a row on which the detector fails (an ONNX Runtime error, a bad model output)
//! end the mission as `Aborted`, so a broken detector stops the chair (the planner asks the
//! navigation layer to stop once the mission is over, the same tick) instead of searching
//! blind forever.

use crate::detector::{Detection3d, Detector, FrameInput, FrameWarnings, StageLatency};
use crate::fusion::{FrameView, FusionConfig, FusionInput, ObjectFusion};
use crate::oracle::{OracleConfig, OracleDetector};
use crate::pipeline::{OnnxPipeline, OnnxPipelineConfig};
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    DetectedObject, FloorMap, FrameCaptured, LatestFrame, MissionEnded, MissionOutcome,
    MissionStatus, ObjectId, ObjectsObserved, WorldTruth,
};
use garvey_core::plugin::PluginSettings;
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, CoreError, Plugin, PluginRegistry, Stage};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Mutex;

/// The default of `max_consecutive_failures`: two seconds of frames at the default 5 Hz.
pub const DEFAULT_MAX_CONSECUTIVE_FAILURES: u32 = 10;

/// The settings every perception plugin takes besides its detector's own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedSettings {
    /// The `fusion` table.
    pub fusion: FusionConfig,
    /// Frames in a row the detector may fail on before the mission is aborted (1 or more).
    pub max_consecutive_failures: u32,
}

impl Default for SharedSettings {
    fn default() -> Self {
        Self {
            fusion: FusionConfig::default(),
            max_consecutive_failures: DEFAULT_MAX_CONSECUTIVE_FAILURES,
        }
    }
}

/// Splits a plugin's settings into the shared ones (its `fusion` table and
/// `max_consecutive_failures`) and the rest, so a mission writes
/// `perception = { use = "oracle", miss_rate = 0.1, fusion = { stale_after_s = 3.0 } }`
/// and unknown keys in either part are still refused.
pub fn split_settings<T: serde::de::DeserializeOwned>(
    settings: &PluginSettings,
) -> Result<(T, SharedSettings), CoreError> {
    let mut rest = settings.clone();
    let invalid = |message: String| CoreError::Invalid {
        origin: format!("{} [plugins.{}]", settings.origin, settings.role),
        message,
    };
    let fusion = match rest.table.remove("fusion") {
        Some(v) => {
            let mut f = settings.clone();
            f.role = format!("{}.fusion", settings.role);
            f.table = match v {
                toml::Value::Table(t) => t,
                other => {
                    return Err(invalid(format!(
                        "`fusion` must be a table, not {}",
                        other.type_str()
                    )));
                }
            };
            f.parse()?
        }
        None => FusionConfig::default(),
    };
    let max_consecutive_failures = match rest.table.remove("max_consecutive_failures") {
        None => DEFAULT_MAX_CONSECUTIVE_FAILURES,
        Some(toml::Value::Integer(n)) if n >= 1 && n <= i64::from(u32::MAX) => n as u32,
        Some(other) => {
            return Err(invalid(format!(
                "max_consecutive_failures: must be a whole number of frames, 1 or more, got {other}"
            )));
        }
    };
    Ok((
        rest.parse()?,
        SharedSettings {
            fusion,
            max_consecutive_failures,
        },
    ))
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
    /// Frames failed since the last one that succeeded.
    #[serde(default)]
    pub consecutive_failures: u32,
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
    max_consecutive_failures: u32,
}

/// The perception plugin.
pub struct PerceptionPlugin {
    name: &'static str,
    fusion: FusionConfig,
    max_consecutive_failures: u32,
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
            max_consecutive_failures: DEFAULT_MAX_CONSECUTIVE_FAILURES,
            detector: Mutex::new(Some(detector)),
        }
    }

    /// Frames in a row the detector may fail on before the mission is aborted (at least 1).
    pub fn with_max_consecutive_failures(mut self, n: u32) -> Self {
        self.max_consecutive_failures = n.max(1);
        self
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
        (mut status, mut ended): (ResMut<MissionStatus>, MessageWriter<MissionEnded>),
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
                stats.consecutive_failures += 1;
                let limit = state.max_consecutive_failures;
                if stats.consecutive_failures < limit {
                    tracing::warn!("perception: frame at {:.2} s skipped: {e}", frame.stamp_s);
                } else if status.outcome.is_none() {
                    let outcome = MissionOutcome::Aborted {
                        reason: format!(
                            "perception failed on {} frames in a row (max_consecutive_failures = {limit}); the last, at {:.2} s: {e}",
                            stats.consecutive_failures, frame.stamp_s
                        ),
                    };
                    tracing::error!(?outcome, "mission ended");
                    status.outcome = Some(outcome.clone());
                    ended.write(MissionEnded { outcome });
                }
                return;
            }
        };
        stats.consecutive_failures = 0;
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
            .update_in_view(frame.stamp_s, &inputs, |class, b| {
                !detections.not_looked_for.contains(&class) && view.shows(b)
            });
        for id in &update.removed {
            if let Some(e) = state.entities.remove(id) {
                commands.entity(e).despawn();
            }
        }
        let room_of = |p: glam::Vec3| {
            map.as_ref()
                .and_then(|m| m.rooms.room_of_object(p.truncate()))
        };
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
            max_consecutive_failures: self.max_consecutive_failures,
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
        let (config, shared) = split_settings::<OracleConfig>(s)?;
        Ok(Box::new(
            PerceptionPlugin::oracle(config, shared.fusion, &Taxonomy::embedded())?
                .with_max_consecutive_failures(shared.max_consecutive_failures),
        ))
    });
    registry.register(PerceptionPlugin::ROLE, "onnx", |s| {
        let (config, shared) = split_settings::<OnnxPipelineConfig>(s)?;
        Ok(Box::new(
            PerceptionPlugin::onnx(config, shared.fusion, &Taxonomy::embedded())?
                .with_max_consecutive_failures(shared.max_consecutive_failures),
        ))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detector::FrameDetections;
    use crate::error::PerceptionError;
    use garvey_core::ecs::{CameraIntrinsics, RgbdFrame};
    use garvey_core::frames::{CameraFrames, CameraMount, Pose2};

    /// Fails on every frame whose number is in `fail`, returns nothing otherwise.
    struct FlakyDetector {
        frame: u32,
        fail: Vec<u32>,
    }

    impl Detector for FlakyDetector {
        fn name(&self) -> &str {
            "flaky"
        }
        fn detect(&mut self, _: &FrameInput<'_>) -> Result<FrameDetections, PerceptionError> {
            let n = self.frame;
            self.frame += 1;
            if self.fail.contains(&n) {
                Err(PerceptionError::Model {
                    path: "detector.onnx".into(),
                    message: "ONNX Runtime: out of memory".into(),
                })
            } else {
                Ok(FrameDetections::default())
            }
        }
    }

    fn app(fail: &[u32], limit: u32) -> App {
        let mut app = App::new();
        let detector = Box::new(FlakyDetector {
            frame: 0,
            fail: fail.to_vec(),
        });
        app.add_plugin(
            PerceptionPlugin::new("perception-flaky", detector, FusionConfig::default())
                .with_max_consecutive_failures(limit),
        )
        .unwrap();
        app
    }

    /// Runs `ticks` ticks, each with a new frame; the tick the mission ended on, if it did.
    fn run(app: &mut App, ticks: u32) -> Option<u32> {
        for t in 0..ticks {
            let stamp_s = f64::from(t) * 0.2;
            app.world.resource_mut::<LatestFrame>().0 = Some(RgbdFrame {
                stamp_s,
                intrinsics: CameraIntrinsics::zed2_like(8, 6),
                frames: CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, 0.0),
                rgb: vec![0; 8 * 6 * 3],
                depth_m: vec![1.0; 8 * 6],
            });
            app.world.write_message(FrameCaptured { stamp_s });
            app.update();
            if app.world.resource::<MissionStatus>().is_over() {
                return Some(t);
            }
        }
        None
    }

    #[test]
    fn consecutive_failures_abort_the_mission_with_the_reason() {
        let mut a = app(&[0, 1, 2, 3, 4, 5], 3);
        assert_eq!(run(&mut a, 10), Some(2));
        let Some(MissionOutcome::Aborted { reason }) =
            a.world.resource::<MissionStatus>().outcome.clone()
        else {
            panic!("expected an abort");
        };
        assert!(
            reason.contains("3 frames in a row") && reason.contains("out of memory"),
            "{reason}"
        );
        assert_eq!(a.world.resource::<PerceptionStats>().failed_frames, 3);
    }

    #[test]
    fn a_good_frame_resets_the_count() {
        // Failures on frames 0-1 and 3-4: never 3 in a row.
        let mut a = app(&[0, 1, 3, 4], 3);
        assert_eq!(run(&mut a, 12), None);
        let stats = a.world.resource::<PerceptionStats>();
        assert_eq!((stats.failed_frames, stats.consecutive_failures), (4, 0));
        assert_eq!(stats.frames, 8);
    }

    #[test]
    fn the_limit_is_a_setting_of_one_or_more() {
        let parse = |table: &str| {
            let settings = PluginSettings {
                role: "perception".into(),
                name: "oracle".into(),
                table: toml::from_str(table).unwrap(),
                origin: "m.toml:3:1".into(),
            };
            split_settings::<toml::Table>(&settings).map(|(_, s)| s.max_consecutive_failures)
        };
        assert_eq!(parse("").unwrap(), DEFAULT_MAX_CONSECUTIVE_FAILURES);
        assert_eq!(parse("max_consecutive_failures = 4").unwrap(), 4);
        for bad in [
            "max_consecutive_failures = 0",
            "max_consecutive_failures = 2.5",
        ] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains("max_consecutive_failures: must be"), "{e}");
        }
    }
}
