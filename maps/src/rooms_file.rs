//! Rooms drawn by a user, for maps where segmentation is not wanted or not good enough: a
//! TOML file of `[[room]]` tables, each an optional `name` and a `polygon` of `[x, y]`
//! map points (metres), laid on a grid to find the doorways between them.
//!
//! ```toml
//! [[room]]
//! name = "kitchen"
//! polygon = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
//! ```

use crate::MapError;
use crate::Segmentation;
use crate::raster::NONE;
use crate::segment::from_labels;
use garvey_core::ecs::{CellState, OccupancyGrid, RoomGraph, RoomId, RoomRegion};
use garvey_core::toml_error::line_column;
use glam::Vec2;
use serde::Deserialize;
use std::path::Path;

/// One room of a rooms file; its [`RoomId`] is its index in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct UserRoom {
    /// What the user called it, if anything.
    pub name: Option<String>,
    /// Outline in map coordinates, at least three vertices, either winding.
    pub polygon: Vec<Vec2>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    room: Vec<RawRoom>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoom {
    name: Option<String>,
    polygon: Vec<[f64; 2]>,
}

/// Reads a rooms file.
pub fn load_rooms(path: &Path) -> Result<Vec<UserRoom>, MapError> {
    let text = std::fs::read_to_string(path).map_err(|source| MapError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_rooms(&text, path)
}

/// Parses a rooms file's text; `path` names it in errors.
pub fn parse_rooms(text: &str, path: &Path) -> Result<Vec<UserRoom>, MapError> {
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
        MapError::Syntax {
            path: path.to_path_buf(),
            line: Some(line),
            column: Some(column),
            message: e.message().trim().to_string(),
        }
    })?;
    raw.room
        .into_iter()
        .enumerate()
        .map(|(index, room)| {
            check_room(room).map_err(|(field, message)| MapError::Room {
                path: path.to_path_buf(),
                index,
                field,
                message,
            })
        })
        .collect()
}

/// At least three finite vertices.
fn check_room(room: RawRoom) -> Result<UserRoom, (&'static str, String)> {
    if room.polygon.len() < 3 {
        return Err((
            "polygon",
            format!("has {} vertices, needs at least 3", room.polygon.len()),
        ));
    }
    if let Some(k) = room
        .polygon
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err((
            "polygon",
            format!("vertex {k} {:?} is not finite", room.polygon[k]),
        ));
    }
    Ok(UserRoom {
        name: room.name,
        polygon: room
            .polygon
            .iter()
            .map(|p| Vec2::new(p[0] as f32, p[1] as f32))
            .collect(),
    })
}

/// The rooms laid on `grid`: each free cell belongs to the first room whose polygon holds
/// its centre; doorways are the pieces of border where two rooms' free cells touch (any
/// length). Rooms keep the user's polygons, ids are file indices.
pub fn rasterize(grid: &OccupancyGrid, rooms: &[UserRoom]) -> Segmentation {
    let regions: Vec<RoomRegion> = rooms
        .iter()
        .enumerate()
        .map(|(i, r)| RoomRegion {
            id: RoomId(i as u16),
            polygon: r.polygon.clone(),
        })
        .collect();
    let labels: Vec<u32> = (0..grid.cells.len())
        .map(|i| {
            let (x, y) = (i % grid.width, i / grid.width);
            let c = grid.center_of(x, y);
            let free = grid.cells[i] == CellState::Free;
            free.then(|| regions.iter().position(|r| r.contains(c)))
                .flatten()
                .map_or(NONE, |k| k as u32)
        })
        .collect();
    let mut s = from_labels(grid, &labels, rooms.len(), 0.0);
    s.graph.rooms = regions;
    s
}

/// The room graph of `rooms` on `grid` ([`rasterize`]'s).
pub fn apply(grid: &OccupancyGrid, rooms: &[UserRoom]) -> RoomGraph {
    rasterize(grid, rooms).graph
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::tests::two_rooms;

    const FILE: &str = r#"
[[room]]
name = "kitchen"
polygon = [[0.0, 0.0], [3.25, 0.0], [3.25, 3.4], [0.0, 3.4]]

[[room]]
polygon = [[3.25, 0.0], [6.5, 0.0], [6.5, 3.4], [3.25, 3.4]]
"#;

    #[test]
    fn parses_names_and_polygons() {
        let rooms = parse_rooms(FILE, Path::new("rooms.toml")).unwrap();
        assert_eq!(rooms.len(), 2);
        assert_eq!(rooms[0].name.as_deref(), Some("kitchen"));
        assert_eq!(rooms[1].name, None);
        assert_eq!(rooms[1].polygon[1], Vec2::new(6.5, 0.0));
    }

    #[test]
    fn errors_name_file_room_and_field() {
        let two = FILE.replace(", [3.25, 3.4], [0.0, 3.4]]", "]");
        let err = parse_rooms(&two, Path::new("rooms.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "rooms.toml: room 0: field `polygon`: has 2 vertices, needs at least 3"
        );
        let err = parse_rooms(
            &FILE.replace("[6.5, 0.0]", "[nan, 0.0]"),
            Path::new("r.toml"),
        )
        .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("r.toml: room 1: field `polygon`: vertex 1"),
            "{err}"
        );
        let err = parse_rooms(&FILE.replace("name =", "nmae ="), Path::new("r.toml")).unwrap_err();
        assert!(err.to_string().starts_with("r.toml:3:"), "{err}");
    }

    #[test]
    fn doorways_where_rooms_touch() {
        let rooms = parse_rooms(FILE, Path::new("rooms.toml")).unwrap();
        let graph = apply(&two_rooms(), &rooms);
        assert_eq!(graph.rooms.len(), 2);
        assert_eq!(graph.doorways.len(), 1);
        let d = &graph.doorways[0];
        assert_eq!((d.a, d.b), (RoomId(0), RoomId(1)));
        assert!(d.center.distance(Vec2::new(3.25, 1.45)) < 0.1, "{d:?}");
        assert!((d.width_m - 0.9).abs() < 0.11);
    }
}
