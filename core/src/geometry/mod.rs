//! Gravity-aligned 3D boxes and the measures garvey needs on them: corners, volume,
//! axis-aligned extent in another frame, oriented 3D IoU, and box-to-box distances.
//!
//! Pure value types and functions; no ECS. All lengths in metres, z is up.

mod aabb;
mod oriented_box;
mod polygon;

pub use aabb::Aabb;
pub use oriented_box::OrientedBox;
pub use polygon::{
    convex_polygon_area, convex_polygon_distance, convex_polygon_intersection,
    point_segment_distance,
};
