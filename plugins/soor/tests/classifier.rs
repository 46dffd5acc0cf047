//! The classifier through ONNX Runtime (tiny untrained fixture with the real contract)
//! and the plugin in an `App`.

use garvey_core::ecs::{
    CellState, Detection, FloorMap, ObjectsObserved, OccupancyGrid, Room, RoomGraph, RoomId,
    RoomRegion, SceneBelief, SceneObserved,
};
use garvey_core::geometry::OrientedBox;
use garvey_core::prelude::*;
use garvey_core::taxonomy::{ObjectClassId, Taxonomy};
use garvey_soor::classifier::SceneClassifier;
use garvey_soor::encoding::SceneObject;
use garvey_soor::{SoorConfig, SoorPlugin};
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tiny_soor.onnx")
}

fn scene(n: usize, shift: f64) -> Vec<SceneObject> {
    (0..n)
        .map(|k| {
            let x = k as f64 * 0.7 + shift;
            SceneObject {
                class: (k * 5 % 60) as u16,
                min: [x, 1.0, -1.0],
                max: [x + 0.5, 1.6, -0.2 + 0.1 * k as f64],
            }
        })
        .collect()
}

#[test]
fn batched_and_single_runs_agree_and_sum_to_one() {
    let t = Taxonomy::embedded();
    let mut c = SceneClassifier::load(&fixture(), &t).unwrap();
    let scenes = [scene(1, 0.0), scene(5, 0.3), vec![], scene(16, -1.0)];
    let refs: Vec<&[SceneObject]> = scenes.iter().map(Vec::as_slice).collect();
    let batch = c.classify_batch(&refs).unwrap();
    assert!(batch[2].is_none(), "no objects, no distribution");
    for (s, b) in scenes.iter().zip(&batch) {
        let Some(b) = b else { continue };
        assert_eq!(b.len(), t.num_scenes());
        assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        let single = c.classify(s).unwrap().unwrap();
        for (x, y) in b.iter().zip(&single) {
            assert!(
                (x - y).abs() < 1e-5,
                "padding changed the result: {x} vs {y}"
            );
        }
    }
}

#[test]
fn a_sidecar_that_does_not_fit_the_taxonomy_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.onnx");
    std::fs::copy(fixture(), &model).unwrap();
    let sidecar = std::fs::read_to_string(fixture().with_extension("toml")).unwrap();
    let t = Taxonomy::embedded();

    std::fs::write(
        dir.path().join("m.toml"),
        sidecar.replacen("\"bedroom\"", "\"bedroom2\"", 1),
    )
    .unwrap();
    let e = SceneClassifier::load(&model, &t).unwrap_err().to_string();
    assert!(
        e.contains("m.toml") && e.contains("classes[0]") && e.contains("bedroom2"),
        "{e}"
    );

    std::fs::write(
        dir.path().join("m.toml"),
        sidecar.replace("\"mug\"]", "\"mug\", \"spoon\"]"),
    )
    .unwrap();
    let e = SceneClassifier::load(&model, &t).unwrap_err().to_string();
    assert!(
        e.contains("object_classes") && e.contains("another taxonomy"),
        "{e}"
    );

    std::fs::write(
        dir.path().join("m.toml"),
        sidecar.replace("min_m = 0.5\n", ""),
    )
    .unwrap();
    let e = SceneClassifier::load(&model, &t).unwrap_err().to_string();
    assert!(e.contains("min_m"), "{e}");

    std::fs::write(
        dir.path().join("m.toml"),
        sidecar.replace("shape = [\"batch\", 21]", "shape = [\"batch\", 22]"),
    )
    .unwrap();
    let e = SceneClassifier::load(&model, &t).unwrap_err().to_string();
    assert!(
        e.contains("does not match its sidecar") && e.contains("axis 1"),
        "{e}"
    );
}

#[test]
fn the_plugin_classifies_rooms_and_fuses_beliefs() {
    let t = Taxonomy::embedded();
    let mut app = App::new();
    let square = |x0: f32| {
        vec![
            Vec2::new(x0, 0.0),
            Vec2::new(x0 + 5.0, 0.0),
            Vec2::new(x0 + 5.0, 4.0),
            Vec2::new(x0, 4.0),
        ]
    };
    app.insert_resource(FloorMap {
        grid: OccupancyGrid::filled(Vec2::ZERO, 0.1, 100, 40, CellState::Free),
        rooms: RoomGraph {
            rooms: vec![
                RoomRegion {
                    id: RoomId(0),
                    polygon: square(0.0),
                },
                RoomRegion {
                    id: RoomId(1),
                    polygon: square(5.0),
                },
            ],
            doorways: vec![],
            floor_only: false,
        },
    });
    let config = SoorConfig {
        model: fixture(),
        ..Default::default()
    };
    app.add_plugin(SoorPlugin::new(config, &t).unwrap())
        .unwrap();
    app.update(); // spawns the rooms
    let det = |class: &str, x: f32, y: f32| Detection {
        class: ObjectClassId(t.object_id(class).unwrap().0),
        score: 0.9,
        bbox_map: OrientedBox::new(Vec3::new(x, y, 0.4), Vec3::new(0.8, 0.6, 0.8), 0.3),
        bbox_2d: None,
    };
    app.world.write_message(ObjectsObserved {
        stamp_s: 1.0,
        detections: vec![
            det("bed", 1.0, 1.0),
            det("night_stand", 2.0, 1.0),
            det("toilet", 7.0, 2.0),
            det("lamp", 20.0, 20.0),
        ],
    });
    app.update();
    let mut q = app.world.query::<(&Room, &SceneBelief)>();
    let beliefs: Vec<(RoomId, SceneBelief)> =
        q.iter(&app.world).map(|(r, b)| (r.id, b.clone())).collect();
    assert_eq!(beliefs.len(), 2);
    for (id, b) in &beliefs {
        assert_eq!(b.frames, 1, "room {id:?}");
        assert!((b.probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    }
    let msgs: Vec<SceneObserved> = app
        .world
        .resource_mut::<bevy_ecs::message::Messages<SceneObserved>>()
        .drain()
        .collect();
    assert_eq!(
        msgs.len(),
        2,
        "one per room with objects; the lamp outside every room is ignored"
    );
    assert_eq!(msgs.iter().map(|m| m.objects).sum::<usize>(), 3);
    // A frame without objects changes nothing.
    app.world.write_message(ObjectsObserved {
        stamp_s: 2.0,
        detections: vec![],
    });
    app.update();
    let mut q = app.world.query::<&SceneBelief>();
    assert!(q.iter(&app.world).all(|b| b.frames == 1));
}

#[test]
fn object_memory_beliefs_classify_everything_seen_in_the_room() {
    use garvey_core::ecs::{DetectedObject, ObjectId};
    use garvey_soor::plugin::{room_frame, scene_object};
    let t = Taxonomy::embedded();
    let polygon = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(5.0, 0.0),
        Vec2::new(5.0, 4.0),
        Vec2::new(0.0, 4.0),
    ];
    let mut app = App::new();
    app.insert_resource(FloorMap {
        grid: OccupancyGrid::filled(Vec2::ZERO, 0.1, 50, 40, CellState::Free),
        rooms: RoomGraph {
            rooms: vec![RoomRegion {
                id: RoomId(0),
                polygon: polygon.clone(),
            }],
            doorways: vec![],
            floor_only: false,
        },
    });
    let config = SoorConfig {
        model: fixture(),
        ..Default::default()
    };
    app.add_plugin(SoorPlugin::new(config, &t).unwrap())
        .unwrap();
    app.update();
    let bx = |x: f32, y: f32| OrientedBox::new(Vec3::new(x, y, 0.4), Vec3::new(0.8, 0.6, 0.8), 0.3);
    let class = |name: &str| ObjectClassId(t.object_id(name).unwrap().0);
    // What perception remembers of the room: three objects seen from earlier viewpoints
    // (one too unsure to count).
    let remembered = [
        ("bed", 1.0, 1.0, 0.9),
        ("night_stand", 2.0, 1.0, 0.8),
        ("dresser", 4.0, 3.0, 0.7),
        ("lamp", 3.0, 3.0, 0.1),
    ];
    for (k, (name, x, y, confidence)) in remembered.iter().enumerate() {
        app.world.spawn(DetectedObject {
            id: ObjectId(k as u32),
            class: class(name),
            bbox: bx(*x, *y),
            confidence: *confidence,
            observations: 3,
            last_seen_s: 0.5,
            room: Some(RoomId(0)),
        });
    }
    // This frame sees only the bed.
    app.world.write_message(ObjectsObserved {
        stamp_s: 1.0,
        detections: vec![Detection {
            class: class("bed"),
            score: 0.9,
            bbox_map: bx(1.0, 1.0),
            bbox_2d: None,
        }],
    });
    app.update();
    let mut q = app.world.query::<&SceneBelief>();
    let belief = q.single(&app.world).unwrap().clone();
    // The belief is the classification of the three confident remembered objects, in
    // the room frame (no camera frame yet).
    let encoding_from_map = room_frame(&polygon).inverse();
    let union: Vec<SceneObject> = remembered[..3]
        .iter()
        .map(|(name, x, y, _)| scene_object(class(name).0, &bx(*x, *y), &encoding_from_map))
        .collect();
    let mut c = SceneClassifier::load(&fixture(), &t).unwrap();
    let want = c.classify(&union).unwrap().unwrap();
    assert_eq!((belief.frames, belief.evidence), (1, 3.0));
    for (a, b) in belief.probabilities.iter().zip(&want) {
        assert!(
            (a - b).abs() < 1e-6,
            "{:?} vs {want:?}",
            belief.probabilities
        );
    }
    // Seeing the room again with the same memory gives the same belief (no sharpening
    // from re-counting the same objects).
    app.world.write_message(ObjectsObserved {
        stamp_s: 2.0,
        detections: vec![Detection {
            class: class("bed"),
            score: 0.9,
            bbox_map: bx(1.0, 1.0),
            bbox_2d: None,
        }],
    });
    app.update();
    let again = q.single(&app.world).unwrap().clone();
    assert_eq!(again.frames, 2);
    assert_eq!(again.probabilities, belief.probabilities);
}
