//! garvey-soor: recognise a room's scene class from the 3D layout of the objects in it.
//! Depends on garvey-core, garvey-onnx and garvey-dataset; no plugin crate, no
//! simulator. It writes each room's `SceneBelief`, which the planner reads.
//!
//! - [`encoding`]: SOOR-3D (`SOOR.md`), a pure function from boxes to tokens, in the
//!   `words` and `pairs` layouts, with the co-occurrence restriction.
//! - [`encoding2d`]: the original pixel-space SOOR on image boxes, for the 2D-vs-3D
//!   comparison.
//! - [`scene`]: scenes with labels, from `label_dimension/` files or straight from boxes.
//! - [`classifier`]: the GRU (and the baselines) through `garvey-onnx`, batched, returning
//!   full distributions; sidecars are checked against the graph and the taxonomy.
//! - [`fusion`]: per-room fusion of frame-level distributions into a `SceneBelief`.
//! - [`eval`]: accuracy, groups, confusion matrices, detector-noise models.
//! - [`plugin`]: [`SoorPlugin`], the `Understand`-stage systems, registered as
//!   role `scene`, name `soor`.

pub mod classifier;
pub mod encoding;
pub mod encoding2d;
pub mod error;
pub mod eval;
pub mod fusion;
pub mod plugin;
pub mod scene;

pub use encoding::{
    DistanceThresholds, EncoderConfig, Layout, PairWords, Restriction, SceneObject, SizeThresholds,
    Vocabulary, encode_scene,
};
pub use error::SoorError;
pub use plugin::{SoorConfig, SoorPlugin, register};
