//! garvey-sim: the simulated world every scenario test runs in and all training data
//! comes from. Depends on garvey-core and garvey-dataset (and Rapier), never on a plugin
//! or on garvey-mission; what others may know of its world it writes as core's truth.
//!
//! - [`world`]: the plain description of a generated building (rooms, walls, furniture
//!   as composite primitives, targets). Generation writes it; physics, the camera and
//!   the exporter read it, and [`world::SimWorld::truth`] is what core's ground truth
//!   reports of it.
//! - [`generate`]: procedural buildings, the furniture library, layout grammars, target
//!   placement and robot viewpoints.
//! - [`camera`]: the ray-cast RGB-D camera with instance and class masks.
//! - [`ground_truth`]: per-frame truth (core's `FrameTruth`): visible objects, 2D and 3D
//!   boxes, the room.
//! - [`physics`]: the Rapier world: static colliders, the wheelchair, the pan-tilt unit.
//! - [`plugin`]: [`plugin::SimPlugin`], the simulator as garvey-core's `Sense`/`Act` provider;
//!   it fills core's `WorldTruth` and takes the generator's options as its settings.
//! - [`export`]: SUN RGB-D-layout export of rendered frames and their truth (`garvey sim export`).
//! - [`testing`]: small hand-made worlds for tests and benchmarks.
//! - [`unmapped`]: obstacles in the world but not in the robot's map (`[plugins.world]
//!   unmapped`), for the live obstacle layer.

pub mod camera;
pub mod export;
pub mod export_targets;
pub mod generate;
pub mod ground_truth;
pub mod map_source;
pub mod physics;
pub mod plugin;
pub mod testing;
pub mod unmapped;
pub mod world;

/// Registers the simulator's plugins: [`plugin::SimPlugin`] as role `world`, name `sim`.
pub fn register(registry: &mut garvey_core::PluginRegistry) {
    plugin::register(registry);
}
