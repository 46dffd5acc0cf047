//! garvey-sim: the simulated world every scenario test runs in and all training data
//! comes from.
//!
//! - [`world`]: the plain description of a generated building (rooms, walls, furniture
//!   as composite primitives, targets). Generation writes it; physics, the camera, the
//!   exporter and the map drawer read it.

pub mod world;
