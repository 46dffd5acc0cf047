//! The ROS map_server map format (a YAML file beside a PGM or PNG image), read the way
//! nav2_map_server's `loadMapYaml` / `loadMapFromFile` read it, and written the way its
//! map_saver writes a trinary map; and nav_msgs/OccupancyGrid data.
//!
//! Loading goes through nav_msgs occupancy values (-1 unknown, 0..=100), exactly as
//! map_server computes them for each mode, then one rule, [`cell_state`], turns a value into
//! a [`CellState`]: the thresholds map_saver uses (<= 25 free, >= 65 occupied, else unknown).

use crate::MapError;
use garvey_core::ecs::{CellState, OccupancyGrid};
use glam::Vec2;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// nav_msgs/OccupancyGrid values at or below this are free (map_saver's default 0.25).
pub const FREE_MAX: i8 = 25;
/// nav_msgs/OccupancyGrid values at or above this are occupied (map_saver's default 0.65).
pub const OCCUPIED_MIN: i8 = 65;
/// Trinary pixel values map_saver writes.
const PIXEL_OCCUPIED: u8 = 0;
const PIXEL_FREE: u8 = 254;
const PIXEL_UNKNOWN: u8 = 205;

/// How pixel shades become occupancy (the YAML's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapMode {
    /// Above `occupied_thresh` occupied, below `free_thresh` free, between unknown.
    Trinary,
    /// As trinary, but between the thresholds a linear 0..100 occupancy, and any pixel not
    /// fully opaque unknown.
    Scale,
    /// The pixel value (channel mean, 0..255) is the occupancy; above 100 unknown.
    Raw,
}

/// A map's YAML, checked, with the image path resolved against the YAML's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMetadata {
    /// The image file.
    pub image: PathBuf,
    /// Cell edge, metres.
    pub resolution_m: f64,
    /// Map coordinates of the lower-left pixel's corner.
    pub origin: Vec2,
    /// Dark pixels free and light ones occupied, instead of the other way round.
    pub negate: bool,
    /// Occupancy (0..1) above which a pixel is occupied.
    pub occupied_thresh: f64,
    /// Occupancy (0..1) below which a pixel is free.
    pub free_thresh: f64,
    /// How shades become occupancy.
    pub mode: MapMode,
}

/// The YAML as written; `negate` may be 0/1 or a boolean, as map_server accepts.
#[derive(Deserialize)]
struct RawYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    negate: Flag,
    occupied_thresh: f64,
    free_thresh: f64,
    mode: Option<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Flag {
    Int(i64),
    Bool(bool),
}

/// Reads a map: its YAML, then its image.
pub fn load_map(path: &Path) -> Result<OccupancyGrid, MapError> {
    let meta = read_metadata(path)?;
    let (width, height, values) = read_image(&meta, path)?;
    Ok(from_ros_grid(
        width,
        height,
        meta.resolution_m as f32,
        meta.origin,
        &values,
    ))
}

/// Reads and checks a map's YAML.
pub fn read_metadata(path: &Path) -> Result<MapMetadata, MapError> {
    let text = std::fs::read_to_string(path).map_err(|source| MapError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_metadata(&text, path)
}

/// Parses and checks a map's YAML text; `path` names it in errors and anchors `image`.
pub fn parse_metadata(text: &str, path: &Path) -> Result<MapMetadata, MapError> {
    let raw: RawYaml = serde_yaml_ng::from_str(text).map_err(|e| {
        let at = e.location();
        MapError::Syntax {
            path: path.to_path_buf(),
            line: at.as_ref().map(|l| l.line()),
            column: at.as_ref().map(|l| l.column()),
            message: e.to_string(),
        }
    })?;
    let field = |field, message: String| MapError::Field {
        path: path.to_path_buf(),
        field,
        message,
    };
    if raw.image.is_empty() {
        return Err(field("image", "is empty".into()));
    }
    if !(raw.resolution.is_finite() && raw.resolution > 0.0) {
        return Err(field(
            "resolution",
            format!("{} is not a positive number of metres", raw.resolution),
        ));
    }
    let origin = check_origin(&raw.origin).map_err(|m| field("origin", m))?;
    check_thresholds(raw.free_thresh, raw.occupied_thresh).map_err(|(f, m)| field(f, m))?;
    let mode = match raw.mode.as_deref() {
        None | Some("trinary") => MapMode::Trinary,
        Some("scale") => MapMode::Scale,
        Some("raw") => MapMode::Raw,
        Some(other) => {
            return Err(field(
                "mode",
                format!("unknown mode {other:?}: expected trinary, scale or raw"),
            ));
        }
    };
    let folder = path.parent().unwrap_or(Path::new(""));
    Ok(MapMetadata {
        image: folder.join(&raw.image),
        resolution_m: raw.resolution,
        origin,
        negate: match raw.negate {
            Flag::Int(n) => n != 0,
            Flag::Bool(b) => b,
        },
        occupied_thresh: raw.occupied_thresh,
        free_thresh: raw.free_thresh,
        mode,
    })
}

/// `[x, y, yaw]` with yaw 0: an [`OccupancyGrid`] has no rotation.
fn check_origin(origin: &[f64]) -> Result<Vec2, String> {
    let [x, y, yaw] = origin else {
        return Err(format!(
            "has {} values, expected 3: [x, y, yaw]",
            origin.len()
        ));
    };
    if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
        return Err(format!("{origin:?} is not finite"));
    }
    if yaw.abs() > 1e-9 {
        return Err(format!(
            "yaw {yaw} rad is not 0: rotated maps are not supported (rotate the image instead)"
        ));
    }
    Ok(Vec2::new(*x as f32, *y as f32))
}

/// Both thresholds in [0, 1] and free below occupied.
fn check_thresholds(free: f64, occupied: f64) -> Result<(), (&'static str, String)> {
    let unit = |v: f64| (0.0..=1.0).contains(&v);
    if !unit(free) {
        return Err(("free_thresh", format!("{free} is outside [0, 1]")));
    }
    if !unit(occupied) {
        return Err(("occupied_thresh", format!("{occupied} is outside [0, 1]")));
    }
    if free >= occupied {
        return Err((
            "free_thresh",
            format!("{free} is not below occupied_thresh {occupied}"),
        ));
    }
    Ok(())
}

/// Decodes the image into nav_msgs values, row 0 at the bottom (the image's last row).
fn read_image(meta: &MapMetadata, yaml: &Path) -> Result<(usize, usize, Vec<i8>), MapError> {
    if !meta.image.is_file() {
        return Err(MapError::MissingImage {
            yaml: yaml.to_path_buf(),
            image: meta.image.clone(),
        });
    }
    let image_error = |message: String| MapError::Image {
        path: meta.image.clone(),
        message,
    };
    let img = image::ImageReader::open(&meta.image)
        .map_err(|source| MapError::Io {
            path: meta.image.clone(),
            source,
        })?
        .with_guessed_format()
        .map_err(|e| image_error(e.to_string()))?
        .decode()
        .map_err(|e| image_error(format!("cannot decode: {e}")))?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    if width == 0 || height == 0 {
        return Err(image_error(format!(
            "image has zero size ({width} x {height})"
        )));
    }
    let has_alpha = img.color().has_alpha();
    let rgba = img.to_rgba8();
    let mut values = vec![-1i8; width * height];
    for (x, y, pixel) in rgba.enumerate_pixels() {
        let row = height - 1 - y as usize;
        values[row * width + x as usize] = pixel_value(pixel.0, has_alpha, meta);
    }
    Ok((width, height, values))
}

/// One pixel's nav_msgs occupancy under the map's mode, as map_server computes it: the
/// shade is the mean of R, G, B (and, in trinary mode only, alpha, when the image has it).
pub fn pixel_value(rgba: [u8; 4], has_alpha: bool, meta: &MapMetadata) -> i8 {
    let mut sum = f64::from(rgba[0]) + f64::from(rgba[1]) + f64::from(rgba[2]);
    let mut channels = 3.0;
    if meta.mode == MapMode::Trinary && has_alpha {
        sum += f64::from(rgba[3]);
        channels = 4.0;
    }
    let shade = sum / channels / 255.0;
    let occ = if meta.negate { shade } else { 1.0 - shade };
    let (free, occupied) = (meta.free_thresh, meta.occupied_thresh);
    match meta.mode {
        MapMode::Trinary if occ > occupied => 100,
        MapMode::Trinary if occ < free => 0,
        MapMode::Trinary => -1,
        MapMode::Scale if has_alpha && rgba[3] != 255 => -1,
        MapMode::Scale if occ > occupied => 100,
        MapMode::Scale if occ < free => 0,
        MapMode::Scale => ((occ - free) / (occupied - free) * 100.0).round_ties_even() as i8,
        MapMode::Raw => {
            let value = (shade * 255.0).round();
            if (0.0..=100.0).contains(&value) {
                value as i8
            } else {
                -1
            }
        }
    }
}

/// A nav_msgs occupancy value as a cell: negative (or above 100) unknown, up to
/// [`FREE_MAX`] free, from [`OCCUPIED_MIN`] occupied, between unknown.
pub fn cell_state(value: i8) -> CellState {
    match value {
        v if !(0..=100).contains(&v) => CellState::Unknown,
        v if v <= FREE_MAX => CellState::Free,
        v if v >= OCCUPIED_MIN => CellState::Occupied,
        _ => CellState::Unknown,
    }
}

/// A grid from nav_msgs/OccupancyGrid data: row-major from the origin, each value turned
/// by [`cell_state`]. Cells `data` is too short for are unknown; extra values are ignored.
pub fn from_ros_grid(
    width: usize,
    height: usize,
    resolution_m: f32,
    origin: Vec2,
    data: &[i8],
) -> OccupancyGrid {
    let mut grid = OccupancyGrid::filled(origin, resolution_m, width, height, CellState::Unknown);
    for (cell, &value) in grid.cells.iter_mut().zip(data) {
        *cell = cell_state(value);
    }
    grid
}

/// Writes `grid` as a trinary map: `yaml_path` and a binary PGM beside it with the same
/// stem (occupied 0, free 254, unknown 205, as map_saver writes).
pub fn save_map(grid: &OccupancyGrid, yaml_path: &Path) -> Result<(), MapError> {
    let image_path = yaml_path.with_extension("pgm");
    let image_name = image_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let write = |path: &Path, bytes: &[u8]| {
        std::fs::write(path, bytes).map_err(|source| MapError::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    write(&image_path, &pgm_bytes(grid))?;
    write(yaml_path, map_yaml(grid, &image_name).as_bytes())
}

/// The YAML map_saver would write for a trinary map. free_thresh is ROS 1's 0.196, not
/// Nav2's 0.25: unknown's 205 is occupancy 0.196, which 0.25 would read back as free.
fn map_yaml(grid: &OccupancyGrid, image_name: &str) -> String {
    format!(
        "image: {image_name}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        grid.resolution_m, grid.origin.x, grid.origin.y
    )
}

/// A binary (P5) PGM of the grid, top row first.
fn pgm_bytes(grid: &OccupancyGrid) -> Vec<u8> {
    let mut bytes = format!("P5\n{} {}\n255\n", grid.width, grid.height).into_bytes();
    for row in (0..grid.height).rev() {
        bytes.extend((0..grid.width).map(|x| match grid.get(x, row) {
            CellState::Free => PIXEL_FREE,
            CellState::Occupied => PIXEL_OCCUPIED,
            CellState::Unknown => PIXEL_UNKNOWN,
        }));
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    const YAML: &str = "image: map.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";

    fn meta(mode: MapMode, negate: bool) -> MapMetadata {
        MapMetadata {
            image: "m.png".into(),
            resolution_m: 0.05,
            origin: Vec2::ZERO,
            negate,
            occupied_thresh: 0.65,
            free_thresh: 0.25,
            mode,
        }
    }

    #[test]
    fn metadata_defaults_to_trinary_and_resolves_the_image() {
        let m = parse_metadata(YAML, Path::new("maps/home/map.yaml")).unwrap();
        assert_eq!(m.mode, MapMode::Trinary);
        assert_eq!(m.image, PathBuf::from("maps/home/map.pgm"));
        assert_eq!(m.origin, Vec2::new(-1.0, 2.0));
        assert!(!m.negate);
        let m = parse_metadata(
            &YAML.replace("negate: 0", "negate: true"),
            Path::new("m.yaml"),
        )
        .unwrap();
        assert!(m.negate);
    }

    #[test]
    fn metadata_errors_name_file_and_field() {
        let cases = [
            ("mode: fancy\n", "field `mode`"),
            ("resolution: 0.05", "resolution: -0.05"),
            ("free_thresh: 0.25", "free_thresh: 0.7"),
            ("occupied_thresh: 0.65", "occupied_thresh: 1.5"),
            ("0.0]", "0.3]"),
        ];
        let expect = [
            "field `mode`",
            "field `resolution`",
            "field `free_thresh`",
            "field `occupied_thresh`",
            "yaw 0.3",
        ];
        for ((from, to), want) in cases.iter().zip(expect) {
            let text = if from.starts_with("mode") {
                format!("{YAML}{from}")
            } else {
                YAML.replace(from, to)
            };
            let err = parse_metadata(&text, Path::new("m.yaml"))
                .unwrap_err()
                .to_string();
            assert!(err.starts_with("m.yaml") && err.contains(want), "{err}");
        }
    }

    #[test]
    fn malformed_yaml_has_a_line() {
        let err = parse_metadata("image: a.pgm\nresolution: [\n", Path::new("m.yaml")).unwrap_err();
        let MapError::Syntax { line, .. } = &err else {
            panic!("{err}")
        };
        assert!(line.is_some(), "{err}");
        let err =
            parse_metadata(&YAML.replace("negate: 0\n", ""), Path::new("m.yaml")).unwrap_err();
        assert!(err.to_string().contains("negate"), "{err}");
    }

    #[test]
    fn pixel_values_follow_map_server() {
        let t = meta(MapMode::Trinary, false);
        assert_eq!(pixel_value([0, 0, 0, 255], false, &t), 100);
        assert_eq!(pixel_value([254, 254, 254, 255], false, &t), 0);
        // map_saver's unknown grey reads as free under Nav2's 0.25, unknown under ROS 1's 0.196.
        assert_eq!(pixel_value([205, 205, 205, 255], false, &t), 0);
        let ros1 = MapMetadata {
            free_thresh: 0.196,
            ..t.clone()
        };
        assert_eq!(pixel_value([205, 205, 205, 255], false, &ros1), -1);
        // RGB: the mean of the channels.
        assert_eq!(pixel_value([255, 255, 0, 255], false, &t), -1);
        // Trinary averages alpha in: light grey is free when opaque, unknown when transparent.
        assert_eq!(pixel_value([200, 200, 200, 255], false, &t), 0);
        assert_eq!(pixel_value([200, 200, 200, 0], true, &t), -1);
        assert_eq!(
            pixel_value([0, 0, 0, 255], false, &meta(MapMode::Trinary, true)),
            0
        );
        let s = meta(MapMode::Scale, false);
        assert_eq!(pixel_value([255, 255, 255, 254], true, &s), -1);
        // occ = 0.45: halfway between 0.25 and 0.65.
        let grey = (0.55f64 * 255.0).round() as u8;
        assert_eq!(pixel_value([grey; 4], false, &s), 50);
        let r = meta(MapMode::Raw, false);
        assert_eq!(pixel_value([40, 40, 40, 255], false, &r), 40);
        assert_eq!(pixel_value([101, 101, 101, 255], false, &r), -1);
    }

    #[test]
    fn ros_values_become_cells() {
        assert_eq!(cell_state(-1), CellState::Unknown);
        assert_eq!(cell_state(25), CellState::Free);
        assert_eq!(cell_state(26), CellState::Unknown);
        assert_eq!(cell_state(65), CellState::Occupied);
        let g = from_ros_grid(2, 2, 0.1, Vec2::new(1.0, 1.0), &[0, 100, -1]);
        assert_eq!(
            g.cells,
            vec![
                CellState::Free,
                CellState::Occupied,
                CellState::Unknown,
                CellState::Unknown
            ]
        );
    }

    fn sample_grid() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(Vec2::new(-1.5, 0.25), 0.05, 7, 4, CellState::Free);
        g.set(0, 0, CellState::Occupied);
        g.set(6, 3, CellState::Unknown);
        g.set(3, 1, CellState::Occupied);
        g
    }

    #[test]
    fn save_then_load_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let yaml = dir.path().join("flat.yaml");
        let grid = sample_grid();
        save_map(&grid, &yaml).unwrap();
        assert_eq!(load_map(&yaml).unwrap(), grid);
        let bytes = std::fs::read(dir.path().join("flat.pgm")).unwrap();
        // Image row 0 is the map's top: cell (6, 3) is the first row's last pixel.
        let header = "P5\n7 4\n255\n".len();
        assert_eq!(bytes[header + 6], 205);
        assert_eq!(bytes[header + 3 * 7], 0);
    }

    #[test]
    fn loads_ascii_pgm_and_png() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.pgm"), "P2\n2 2\n255\n0 254\n150 254\n").unwrap();
        std::fs::write(dir.path().join("a.yaml"), YAML.replace("map.pgm", "a.pgm")).unwrap();
        let g = load_map(&dir.path().join("a.yaml")).unwrap();
        use CellState::*;
        assert_eq!(g.cells, vec![Unknown, Free, Occupied, Free]);
        let png = image::RgbImage::from_fn(2, 1, |x, _| {
            image::Rgb(if x == 0 { [0, 0, 0] } else { [250, 255, 252] })
        });
        png.save(dir.path().join("b.png")).unwrap();
        std::fs::write(dir.path().join("b.yaml"), YAML.replace("map.pgm", "b.png")).unwrap();
        assert_eq!(
            load_map(&dir.path().join("b.yaml")).unwrap().cells,
            vec![Occupied, Free]
        );
    }

    #[test]
    fn missing_and_empty_images_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let yaml = dir.path().join("m.yaml");
        std::fs::write(&yaml, YAML).unwrap();
        let err = load_map(&yaml).unwrap_err().to_string();
        assert!(
            err.contains("m.yaml: field `image`") && err.contains("map.pgm"),
            "{err}"
        );
        std::fs::write(dir.path().join("map.pgm"), "P2\n0 0\n255\n").unwrap();
        let err = load_map(&yaml).unwrap_err().to_string();
        assert!(err.contains("map.pgm"), "{err}");
    }
}
