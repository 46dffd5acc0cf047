//! `/map` in: a nav_msgs/OccupancyGrid checked and turned into garvey's grid, pure so it
//! is tested without DDS. Anything that would make the grid lie about the building, or
//! exhaust memory, is refused with what is wrong.

use garvey_core::ecs::OccupancyGrid;
use garvey_maps::nav2;
use garvey_ros_msgs::msgs::OccupancyGrid as OccupancyGridMessage;

/// The most cells a map may have: 5000 x 5000, a 250 m square at 5 cm. The planner keeps
/// several grids of the map's size.
pub const MAX_MAP_CELLS: usize = 25_000_000;

/// The coarsest resolution taken, metres per cell: coarser cells are wider than the
/// chair's clearance, and doorways vanish in them.
pub const MAX_RESOLUTION_M: f32 = 1.0;

/// The grid of a `/map` message, or why it is refused.
pub fn grid_of_message(m: &OccupancyGridMessage) -> Result<OccupancyGrid, String> {
    let info = &m.info;
    let (width, height) = (info.width as usize, info.height as usize);
    if width == 0 || height == 0 {
        return Err(format!("an empty map ({width} x {height} cells)"));
    }
    let cells = width.saturating_mul(height);
    if cells > MAX_MAP_CELLS {
        return Err(format!(
            "{width} x {height} cells is more than the {MAX_MAP_CELLS} garvey takes"
        ));
    }
    if m.data.len() != cells {
        return Err(format!(
            "data has {} values for {width} x {height} cells",
            m.data.len()
        ));
    }
    let resolution = info.resolution;
    if !(resolution.is_finite() && resolution > 0.0 && resolution <= MAX_RESOLUTION_M) {
        return Err(format!(
            "resolution {resolution} m is not within 0..{MAX_RESOLUTION_M} m"
        ));
    }
    let p = &info.origin.position;
    let yaw = info.origin.orientation.yaw();
    if !(p.x.is_finite() && p.y.is_finite() && yaw.is_finite()) {
        return Err(format!(
            "origin ({}, {}, yaw {yaw}) is not finite",
            p.x, p.y
        ));
    }
    // map_server and slam_toolbox publish axis-aligned maps; a rotated one would need
    // every cell lookup rotated.
    if yaw.abs() > 1e-3 {
        return Err(format!(
            "the origin is rotated (yaw {yaw:.4} rad); only axis-aligned maps are taken"
        ));
    }
    let origin = glam::Vec2::new(p.x as f32, p.y as f32);
    Ok(nav2::from_ros_grid(
        width, height, resolution, origin, &m.data,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::CellState;
    use garvey_ros_msgs::msgs::Quaternion;

    fn message(width: u32, height: u32, data: Vec<i8>) -> OccupancyGridMessage {
        let mut m = OccupancyGridMessage::default();
        m.info.width = width;
        m.info.height = height;
        m.info.resolution = 0.05;
        m.info.origin.position.x = -1.0;
        m.info.origin.position.y = 2.0;
        m.info.origin.orientation = Quaternion::from_yaw(0.0);
        m.data = data;
        m
    }

    #[test]
    fn a_map_server_grid_becomes_the_same_grid() {
        let g = grid_of_message(&message(3, 2, vec![0, 100, -1, 0, 50, 0])).unwrap();
        assert_eq!((g.width, g.height, g.resolution_m), (3, 2, 0.05));
        assert_eq!(g.origin, glam::Vec2::new(-1.0, 2.0));
        use CellState::*;
        // Row-major from the origin, as nav_msgs defines it; 50 is neither free nor
        // occupied under map_server's thresholds.
        assert_eq!(g.cells, [Free, Occupied, Unknown, Free, Unknown, Free]);
    }

    #[test]
    fn bad_maps_are_refused_with_what_is_wrong() {
        let ok = || message(2, 2, vec![0; 4]);
        let cases: [(OccupancyGridMessage, &str); 6] = [
            (message(0, 2, vec![]), "an empty map (0 x 2 cells)"),
            (
                message(2, 2, vec![0; 3]),
                "data has 3 values for 2 x 2 cells",
            ),
            (message(100_000, 100_000, vec![]), "more than the 25000000"),
            (
                OccupancyGridMessage {
                    info: garvey_ros_msgs::msgs::MapMetaData {
                        resolution: f32::NAN,
                        ..ok().info
                    },
                    ..ok()
                },
                "resolution NaN m",
            ),
            (
                {
                    let mut m = ok();
                    m.info.origin.position.x = f64::INFINITY;
                    m
                },
                "is not finite",
            ),
            (
                {
                    let mut m = ok();
                    m.info.origin.orientation = Quaternion::from_yaw(0.5);
                    m
                },
                "the origin is rotated",
            ),
        ];
        for (m, want) in cases {
            let e = grid_of_message(&m).unwrap_err();
            assert!(e.contains(want), "{e} (wanted {want})");
        }
    }
}
