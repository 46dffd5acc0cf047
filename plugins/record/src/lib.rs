//! garvey-record: ROS 2 message types, MCAP recording and replay. A plugin crate that
//! depends on garvey-core only (and the mcap/cdr crates); the ROS 2 bridge reads its
//! message types, which are the one definition of them.
//!
//! - [`msgs`], [`msg_defs`], [`cdr`]: ROS 2 messages as serde structs in wire order, their
//!   `.msg` definitions and CDR payloads. Shared with the DDS bridge in `garvey-ros2`.
//! - [`image`], [`pairing`]: ROS images to garvey frames, with checks; RGB/depth pairing.
//! - [`writer`], [`reader`]: the MCAP writer (ROS 2 profile) and a reader that survives
//!   files cut off mid-write.
//! - [`interop`]: the pinned Python environment of the interop tests.

pub mod cdr;
pub mod error;
pub mod image;
pub mod interop;
pub mod msg_defs;
pub mod msgs;
pub mod pairing;
pub mod plugin;
pub mod reader;
pub mod replay;
pub mod scene;
pub mod writer;

pub use error::RecordError;
pub use plugin::{RecordPlugin, install_ctrl_c_handler, register, stop_requested};
