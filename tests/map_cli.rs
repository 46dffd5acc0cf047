//! `garvey map`: a simulated robot map written as a Nav2 map, segmented back into its
//! rooms and drawn; bad map files are refused with the file and the field.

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
