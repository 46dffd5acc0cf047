//! The one map drawer (garvey-mission's `map_drawing`) on generated buildings: the
//! simulator's world, through core's ground truth, drawn as `garvey sim map` draws it.
//! Here, not in garvey-mission, because the mission crate does not depend on the
//! simulator. `GARVEY_MAP_OUT=DIR` keeps the pictures.

use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::Taxonomy;
use garvey_mission::map_drawing::draw_map;
use garvey_sim::generate::{BuildingSpec, generate};

#[test]
fn draws_a_png_of_a_building() {
    let t = Taxonomy::embedded();
    let dir = tempfile::tempdir().unwrap();
    for (kind, name) in [
        (BuildingKind::Apartment, "apartment.png"),
        (BuildingKind::Office, "office.png"),
    ] {
        let w = generate(&BuildingSpec::new(kind, 1), &t).unwrap();
        let path = std::env::var_os("GARVEY_MAP_OUT")
            .map(|d| std::path::PathBuf::from(d).join(name))
            .unwrap_or_else(|| dir.path().join(name));
        draw_map(&w.truth(), &t, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(bytes.len() > 20_000, "{} bytes", bytes.len());
    }
}
