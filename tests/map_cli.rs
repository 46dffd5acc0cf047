//! `garvey map`: a simulated robot map written as a Nav2 map, segmented back into its
//! rooms and drawn; bad map files are refused with the file and the field; a map built
//! from a recorded mission's depth matches the simulator's plan.

use garvey_core::ecs::CellState;
use std::process::Command;

fn garvey(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args(args)
        .output()
        .expect("garvey runs")
}

#[test]
fn a_simulated_map_segments_into_its_rooms_and_is_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("apartment.yaml");
    let png = dir.path().join("rooms.png");
    let y = yaml.to_str().unwrap();
    let made = garvey(&["--json", "map", "from-sim", "--seed", "3", "--out", y]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let made: serde_json::Value = serde_json::from_slice(&made.stdout).unwrap();
    let true_rooms = made["true_rooms"].as_u64().unwrap();
    let out = garvey(&[
        "--json",
        "map",
        "segment",
        y,
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rooms = v["rooms"].as_array().unwrap();
    let found = rooms.len() as u64;
    assert!(
        found + 1 >= true_rooms && found <= true_rooms + 1,
        "{found} rooms found of {true_rooms}"
    );
    assert!(v["doorways"].as_array().unwrap().len() as u64 + 1 >= true_rooms - 1);
    for r in rooms {
        assert!(r["area_m2"].as_f64().unwrap() > 1.0);
        assert!(r["polygon"].as_array().unwrap().len() >= 4);
    }
    assert!(
        std::fs::metadata(&png).unwrap().len() > 1000,
        "a picture was drawn"
    );
}

#[test]
fn a_bad_map_file_names_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("bad.yaml");
    std::fs::write(
        &yaml,
        "image: none.pgm\nresolution: -0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n",
    )
    .unwrap();
    let out = garvey(&["map", "segment", yaml.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.yaml") && err.contains("resolution"),
        "{err}"
    );
}

/// Issue #24, "a map built as the robot drives": a short simulated mission recorded to a
/// bag, and `map from-bag` on it. The start is free, and what the map calls occupied is a
/// wall or furniture of the simulator's own plan (`map from-sim --perfect`, the same
/// building and seed): the camera's pan and tilt come from the bag's TF.
#[test]
fn a_map_built_from_a_recorded_mission_has_the_start_free_and_the_walls_occupied() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = std::fs::read_to_string("scenarios/apartment_keys.toml")
        .unwrap()
        // Seed 3's keys are not in view of the start: the chair drives the whole 20 s.
        .replace("seed = 1", "seed = 3")
        .replace("time_s = 600", "time_s = 20")
        .replace("find_within_s = 600", "find_within_s = 20");
    let file = dir.path().join("quick.toml");
    std::fs::write(&file, scenario).unwrap();
    let bag = dir.path().join("mission.mcap");
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let mission = garvey(&[
        "--json",
        "mission",
        &path(&file),
        "--perception",
        "oracle",
        "--camera",
        "320x240",
        "--no-plots",
        "--report",
        &path(&dir.path().join("report")),
        "--record",
        &path(&bag),
    ]);
    assert!(
        matches!(mission.status.code(), Some(0) | Some(1)),
        "{}",
        String::from_utf8_lossy(&mission.stderr)
    );
    let yaml = dir.path().join("built.yaml");
    let out = garvey(&[
        "--json",
        "map",
        "from-bag",
        &path(&bag),
        "--out",
        &path(&yaml),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["frames_used"].as_u64().unwrap() >= 20, "{v}");
    assert_eq!(v["frames_skipped"], 0, "{v}");
    assert_eq!(v["frames_without_camera_tf"], 0, "{v}");
    assert!(v["occupied_cells"].as_u64().unwrap() > 100, "{v}");
    let built = garvey_maps::nav2::load_map(&yaml).unwrap();
    let start = glam::Vec2::new(
        v["start"][0].as_f64().unwrap() as f32,
        v["start"][1].as_f64().unwrap() as f32,
    );
    let (sx, sy) = built.cell_of(start).unwrap();
    assert_eq!(built.get(sx, sy), CellState::Free, "the start at {start}");

    let truth_yaml = dir.path().join("truth.yaml");
    let made = garvey(&[
        "--json",
        "map",
        "from-sim",
        "--building",
        "apartment",
        "--seed",
        "3",
        "--perfect",
        "--out",
        &path(&truth_yaml),
    ]);
    assert!(made.status.success());
    let truth = garvey_maps::nav2::load_map(&truth_yaml).unwrap();
    let (near, occupied) = occupied_near_truth(&built, &truth, 0.1);
    let precision = near as f32 / occupied as f32;
    eprintln!("built occupied cells within 0.1 m of a true obstacle: {near} of {occupied}");
    assert!(
        precision > 0.8,
        "{near} of {occupied} occupied cells are near a true obstacle"
    );
    let route: Vec<glam::Vec2> = v["route"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| glam::Vec2::new(p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32))
        .collect();
    let (seen, near_route) = occupied_near_truth_by_route(&truth, &built, &route, 1.5, 0.1);
    eprintln!(
        "true obstacle cells within 1.5 m of the route marked occupied (within 0.1 m): {seen} of {near_route}"
    );
    assert!(
        seen as f32 > 0.6 * near_route as f32,
        "{seen} of {near_route} true obstacle cells near the route are occupied"
    );
    let (on, _) = free_inside_truth(&built, &truth, 0.0);
    let (inside, free) = free_inside_truth(&built, &truth, 0.1);
    eprintln!(
        "built free cells on a true obstacle cell: {on} of {free}; more than 0.1 m inside one: {inside}"
    );
    assert!(
        (on as f32) < 0.02 * free as f32,
        "{on} of {free} free cells are on walls or furniture"
    );
    assert!(
        (inside as f32) < 0.005 * free as f32,
        "{inside} of {free} free cells are deep inside walls or furniture"
    );

    // A bag cut in half gives the map of the frames before the cut and says so; one cut
    // before its first frame, or no bag at all, is refused naming the file.
    let bytes = std::fs::read(&bag).unwrap();
    let half = dir.path().join("half.mcap");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    let half_yaml = dir.path().join("half.yaml");
    let out = garvey(&[
        "--json",
        "map",
        "from-bag",
        &path(&half),
        "--out",
        &path(&half_yaml),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let h: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        h["stopped"]
            .as_str()
            .unwrap()
            .starts_with("truncated at byte"),
        "{h}"
    );
    let used = h["frames_used"].as_u64().unwrap();
    assert!(used > 0 && used < v["frames_used"].as_u64().unwrap(), "{h}");
    let stub = dir.path().join("stub.mcap");
    std::fs::write(&stub, &bytes[..200.min(bytes.len())]).unwrap();
    let missing = dir.path().join("missing.mcap");
    for bad in [&stub, &missing] {
        let out = garvey(&["map", "from-bag", &path(bad), "--out", &path(&half_yaml)]);
        assert_eq!(out.status.code(), Some(2), "{}", path(bad));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&path(bad)), "{err}");
    }
}

/// Of the built map's free cells, how many lie more than `depth_m` inside a true obstacle
/// (every truth cell within `depth_m` occupied), and how many there are (cells outside the
/// truth count as free there). `depth_m` is the tolerance of the other two measures: a
/// wall's edge a cell off is rasterisation, not a hole in the wall.
fn free_inside_truth(
    built: &garvey_core::ecs::OccupancyGrid,
    truth: &garvey_core::ecs::OccupancyGrid,
    depth_m: f32,
) -> (usize, usize) {
    let r = (depth_m / truth.resolution_m).round() as i64;
    let occupied = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < truth.width
            && (y as usize) < truth.height
            && truth.get(x as usize, y as usize) == CellState::Occupied
    };
    let (mut inside, mut free) = (0, 0);
    for y in 0..built.height {
        for x in 0..built.width {
            if built.get(x, y) != CellState::Free {
                continue;
            }
            free += 1;
            if let Some((tx, ty)) = truth.cell_of(built.center_of(x, y)) {
                let (tx, ty) = (tx as i64, ty as i64);
                let deep = (-r..=r).all(|dy| (-r..=r).all(|dx| occupied(tx + dx, ty + dy)));
                inside += deep as usize;
            }
        }
    }
    (inside, free)
}

/// Of the truth's occupied cells within `route_m` of the route, how many have an occupied
/// cell of the built map within `radius_m`, and how many there are.
fn occupied_near_truth_by_route(
    truth: &garvey_core::ecs::OccupancyGrid,
    built: &garvey_core::ecs::OccupancyGrid,
    route: &[glam::Vec2],
    route_m: f32,
    radius_m: f32,
) -> (usize, usize) {
    let r = (radius_m / built.resolution_m).round() as i64;
    let (mut seen, mut total) = (0, 0);
    for y in 0..truth.height {
        for x in 0..truth.width {
            let c = truth.center_of(x, y);
            if truth.get(x, y) != CellState::Occupied
                || !route.iter().any(|p| p.distance(c) <= route_m)
            {
                continue;
            }
            total += 1;
            let Some((bx, by)) = built.cell_of(c) else {
                continue;
            };
            seen += (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let (qx, qy) = (bx as i64 + dx, by as i64 + dy);
                    qx >= 0
                        && qy >= 0
                        && (qx as usize) < built.width
                        && (qy as usize) < built.height
                        && built.get(qx as usize, qy as usize) == CellState::Occupied
                })
            }) as usize;
        }
    }
    (seen, total)
}

/// Of the built map's occupied cells, how many lie within `radius_m` of an occupied cell
/// of the truth (or outside it), and how many there are.
fn occupied_near_truth(
    built: &garvey_core::ecs::OccupancyGrid,
    truth: &garvey_core::ecs::OccupancyGrid,
    radius_m: f32,
) -> (usize, usize) {
    let r = (radius_m / truth.resolution_m).round() as i64;
    let mut near = 0;
    let mut occupied = 0;
    for y in 0..built.height {
        for x in 0..built.width {
            if built.get(x, y) != CellState::Occupied {
                continue;
            }
            occupied += 1;
            let Some((tx, ty)) = truth.cell_of(built.center_of(x, y)) else {
                near += 1;
                continue;
            };
            let hit = (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let (qx, qy) = (tx as i64 + dx, ty as i64 + dy);
                    qx < 0 || qy < 0 || truth.get(qx as usize, qy as usize) == CellState::Occupied
                })
            });
            near += hit as usize;
        }
    }
    (near, occupied)
}
