//! One module per subcommand. Those that need the simulator (`sim`, `mission`, `batch`)
//! exist only with the `sim` feature, `ros2` only with the `ros2` feature.

#[cfg(feature = "sim")]
pub mod batch;
pub mod check;
pub mod map;
#[cfg(feature = "sim")]
pub mod map_eval;
pub mod map_from_bag;
#[cfg(feature = "sim")]
pub mod mission;
pub mod perception;
pub mod perception_targets;
pub mod progress;
pub mod replay;
#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "sim")]
pub mod sim_export;
#[cfg(feature = "sim")]
pub mod sim_export_targets;
#[cfg(feature = "sim")]
pub mod sim_map;
#[cfg(feature = "sim")]
pub mod sim_render;
pub mod soor;
