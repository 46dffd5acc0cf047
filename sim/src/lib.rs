//! garvey-sim: the simulated world every scenario test runs in and all training data
//! comes from.
//!
//! - [`world`]: the plain description of a generated building (rooms, walls, furniture
//!   as composite primitives, targets). Generation writes it; physics, the camera, the
//!   exporter and the map drawer read it.
//! - [`generate`]: procedural buildings, the furniture library, layout grammars, target
//!   placement and robot viewpoints.
//! - [`map_drawing`]: the floor plan as a PNG (`garvey sim map`).
//! - [`camera`]: the ray-cast RGB-D camera with instance and class masks.
//! - [`ground_truth`]: per-frame truth: visible objects, 2D and 3D boxes, the room.
//! - [`physics`]: the Rapier world: static colliders, the wheelchair, the pan-tilt unit.
//! - [`plugin`]: [`plugin::SimPlugin`], the simulator as garvey-core's `Sense`/`Act` provider.
//! - [`export`]: SUN RGB-D-layout export of rendered frames and their truth (`garvey sim export`).
//! - [`testing`]: small hand-made worlds for tests and benchmarks.

pub mod camera;
pub mod export;
pub mod generate;
pub mod ground_truth;
pub mod map_drawing;
pub mod physics;
pub mod plugin;
pub mod testing;
pub mod world;

/// Registers the simulator's plugins: [`plugin::SimPlugin`] as role `world`, name `sim`.
pub fn register(registry: &mut garvey_core::PluginRegistry) {
    plugin::register(registry);
}
