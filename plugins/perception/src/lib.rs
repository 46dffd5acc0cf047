//! garvey-perception: from an RGB-D frame to persistent objects in the world.
//! Depends on garvey-core, garvey-onnx and garvey-dataset, never on the simulator: the
//! oracle detector reads core's ground truth (`WorldTruth`), whoever fills it.
//!
//! The pipeline of the thesis: 2D proposals (a Faster R-CNN exported to ONNX) ->
//! frustum point clouds -> Frustum PointNet v1 amodal 3D boxes -> association across
//! frames into [`garvey_core::ecs::DetectedObject`] entities. An oracle detector built
//! from simulator ground truth (core's `VisibleObject`s) stands in for the networks in fast scenario tests.
//!
//! Pure modules (no ECS): [`image_prep`], [`detector_labels`], [`proposals`], [`frustum`], [`box_decode`], [`oracle`],
//! [`fusion`]. The [`detector::Detector`] trait is what the plugin runs.

pub mod box_decode;
pub mod dataset_frames;
pub mod detector;
pub mod detector_labels;
pub mod draw;
pub mod error;
pub mod evaluation;
pub mod frustum;
pub mod fusion;
pub mod image_prep;
pub mod metrics;
pub mod oracle;
pub mod pipeline;
pub mod plugin;
pub mod proposals;
pub mod target_detector;
pub mod target_eval;
pub mod target_verifier;

pub use error::PerceptionError;
pub use plugin::{PerceptionPlugin, PerceptionStats, register};
