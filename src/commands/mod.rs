//! One module per subcommand.

pub mod check;
pub mod replay;
pub mod ros2;
pub mod soor;
