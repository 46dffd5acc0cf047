//! garvey-ros-msgs: ROS 2 messages as garvey sends, records and reads them, defined once
//! for the DDS bridge (garvey-ros2) and the MCAP recorder and replay (garvey-record). A
//! library, not a plugin: depends on garvey-core only, and has no ECS.
//!
//! - [`msgs`], [`msg_defs`], [`cdr`]: ROS 2 messages as serde structs in wire order, their
//!   `.msg` definitions and CDR payloads.
//! - [`image`], [`pairing`]: ROS images to garvey frames, with checks; RGB/depth pairing.
//! - [`scene`]: the world's objects and rooms as markers and Foxglove scene updates.
//! - [`tf`]: the TF tree from `/tf`, poses looked up along chains (map -> odom -> base_link).
//! - [`interop`]: the pinned Python environment of the interop tests (`tests/python-env.sh`).

pub mod cdr;
pub mod image;
pub mod interop;
pub mod msg_defs;
pub mod msgs;
pub mod pairing;
pub mod scene;
pub mod tf;
