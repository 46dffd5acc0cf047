//! One module per subcommand.

pub mod batch;
pub mod check;
pub mod mission;
pub mod perception;
pub mod replay;
pub mod ros2;
pub mod sim;
pub mod sim_export;
pub mod sim_map;
pub mod sim_render;
pub mod soor;
