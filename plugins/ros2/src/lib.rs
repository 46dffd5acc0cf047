//! garvey-ros2: garvey as a ROS 2 node (ros2-client, no ROS installation needed): it
//! fills the `world` slot on the real chair. Depends on garvey-core and, for the message
//! types it shares with recordings, garvey-ros-msgs; never on the simulator.
//!
//! - [`config`]: node, domain, topic names (ZED2 defaults, both name generations), QoS.
//! - [`bridge`]: the DDS threads: subscriptions, decoding, pairing, the safety timer,
//!   publications.
//! - [`map_topic`]: `/map` (nav_msgs/OccupancyGrid) checked and turned into a grid.
//! - [`nav2_client`]: Nav2's `NavigateToPose` action client (`navigate_to_pose = true`).
//! - [`output_guard`]: the I/O thread's own rules: when to force zero, the clamp and ramp
//!   of what it publishes, which queued images to decode.
//! - [`plugin`]: [`Ros2Plugin`], the bridge as the `Sense` provider and `Act` consumer.
//!
//! Message types and image decoding are shared with recording and live in
//! `garvey_ros_msgs::msgs` and `garvey_ros_msgs::image`.

pub mod bridge;
pub mod config;
pub mod map_topic;
pub mod nav2_client;
pub mod output_guard;
pub mod plugin;

pub use config::Ros2Config;
pub use plugin::{Ros2Plugin, register};
