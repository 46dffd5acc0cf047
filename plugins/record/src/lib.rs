//! garvey-record: MCAP recording (`record = "mcap"`) and replay of ROS 2 bags. A plugin
//! crate on garvey-core and the message library garvey-ros-msgs (no plugin crate); the
//! messages it writes are the ones the DDS bridge sends.
//!
//! - [`writer`], [`reader`]: the MCAP writer (ROS 2 profile) and a reader that survives
//!   files cut off mid-write.
//! - [`replay`]: a bag's camera, odometry and TF messages as paired garvey frames.
//! - [`plugin`]: [`RecordPlugin`], the recorder as a plugin, and the Ctrl-C handler.

pub mod error;
pub mod plugin;
pub mod reader;
pub mod replay;
pub mod writer;

pub use error::RecordError;
pub use plugin::{RecordPlugin, install_ctrl_c_handler, register, stop_requested};
