//! garvey-maps: the robot's floor map as files and as rooms — Nav2 map_server maps read and
//! written, room segmentation into a room graph with stable ids, user-drawn rooms files,
//! segmentation scores and SLAM-like defects. Of the garvey crates it depends on garvey-core only.
//!
//! - [`nav2`]: the ROS map_server format (YAML + PGM/PNG) and nav_msgs/OccupancyGrid data.
//! - [`segment`]: an [`OccupancyGrid`](garvey_core::ecs::OccupancyGrid) cut into rooms and
//!   doorways ([`segment::segment`], [`segment::SegmentConfig`]).
//! - [`stable`]: room ids kept across reruns as the map grows.
//! - [`rooms_file`]: rooms drawn by a user (TOML) laid on a grid.
//! - [`score`]: a segmentation against the true rooms.
//! - [`draw`]: a segmentation as a picture (rooms coloured, doorways marked).
//! - [`mapping`]: a grid built from depth images and camera poses (log-odds ray casting),
//!   for a robot without a map.
//! - [`live_map`]: a map built as the robot drives (frames folded in, the chair's floor
//!   free, rooms cut again every so often with their ids kept).
//! - [`holes`]: small unknown specks of a given map counted as floor.
//! - [`robot_map`]: a true grid made to look like a SLAM map (noise, holes, closed doors).
//!
//! Every module is pure: no ECS, no I/O except `nav2` and `rooms_file`'s loaders.

pub mod draw;
pub mod error;
pub mod holes;
pub mod live_map;
pub mod mapping;
pub mod nav2;
mod raster;
pub mod robot_map;
pub mod rooms_file;
pub mod score;
pub mod segment;
pub mod stable;

pub use error::MapError;
pub use segment::{SegmentConfig, Segmentation, segment};
