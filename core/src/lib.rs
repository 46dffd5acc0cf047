//! garvey-core: the pieces every other garvey crate stands on — the App, the plugin
//! contract and the types plugins exchange (ground truth included). Depends on no other
//! garvey crate and on nothing heavy (bevy_ecs, glam, serde, toml).
//!
//! - [`app`]: the [`App`] around a bevy_ecs `World` and its staged `Schedule`.
//! - [`plugin`]: the [`Plugin`] contract and the [`PluginRegistry`] that builds plugins by name.
//! - [`ecs`]: components, resources and messages of the robot's world, and a simulator's
//!   ground truth ([`ecs::WorldTruth`]).
//! - [`geometry`]: gravity-aligned oriented boxes, IoU and box-to-box distances.
//! - [`frames`]: rigid transforms between upright-depth, upright-camera, optical, base_link, map.
//! - [`taxonomy`]: object and scene classes, loaded from `assets/taxonomy.toml`, and the
//!   Frustum PointNets class list.
//! - [`mission`]: mission files (TOML) with errors that name file, line and column.
//! - [`policy`]: the [`SearchPolicy`] contract a search planner implements.
//! - [`shutdown`]: the process's one stop request (signals, Ctrl-C).
//! - [`detection_model`], [`coverage`]: the detection-probability model and the floor
//!   coverage grid, shared by the search planner and the viewpoint selector.
//!
//! Nothing here depends on the simulator, ONNX Runtime or ROS: those live in their own crates.

pub mod app;
pub mod coverage;
pub mod detection_model;
pub mod ecs;
pub mod error;
pub mod frames;
pub mod geometry;
pub mod mission;
pub mod plugin;
pub mod policy;
pub mod safety;
pub mod shutdown;
pub mod taxonomy;
pub mod testing;
pub mod toml_error;

pub use app::{App, NavFeedbackSet, NavSet, PlannerSet, Stage, ViewpointSet};
pub use error::CoreError;
pub use plugin::{Plugin, PluginRegistry};
pub use policy::{ActionOffer, PolicyView, SearchPolicy};

/// Everything a plugin author usually needs, in one `use`.
pub mod prelude {
    pub use crate::app::{App, NavFeedbackSet, NavSet, PlannerSet, Stage, ViewpointSet};
    pub use crate::ecs::*;
    pub use crate::error::CoreError;
    pub use crate::frames::RigidTransform;
    pub use crate::geometry::{Aabb, OrientedBox};
    pub use crate::plugin::{Plugin, PluginRegistry, PluginSettings};
    pub use crate::policy::{ActionOffer, PolicyView, SearchPolicy};
    pub use crate::taxonomy::{ObjectClassId, SceneClassId, Taxonomy};
    pub use bevy_ecs::prelude::*;
    pub use glam::{Vec2, Vec3};
}
