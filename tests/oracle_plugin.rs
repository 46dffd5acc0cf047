//! The oracle perception plugin in a simulated room: frames from `SimPlugin`, truth from
//! core's `WorldTruth` (which the simulator fills), fused `DetectedObject` entities with
//! rooms, `ObjectsObserved` messages. Here, not in garvey-perception, because perception
//! does not depend on the simulator.

use bevy_ecs::message::Messages;
use garvey_core::App;
use garvey_core::ecs::{DetectedObject, ObjectsObserved, RoomId};
use garvey_core::mission::CameraSection;
use garvey_core::taxonomy::Taxonomy;
use garvey_perception::fusion::FusionConfig;
use garvey_perception::oracle::OracleConfig;
use garvey_perception::{PerceptionPlugin, PerceptionStats};
use garvey_sim::plugin::{SimPlugin, SimPluginConfig};
use garvey_sim::testing::furnished_room;
use garvey_sim::world::SimWorld;

fn app(oracle: OracleConfig, fusion: FusionConfig) -> (App, SimWorld) {
    let world = furnished_room();
    let mut app = App::new();
    let config = SimPluginConfig {
        camera: Some(CameraSection {
            width: 160,
            height: 120,
            rate_hz: 5.0,
            max_range_m: 10.0,
        }),
        ..SimPluginConfig::default()
    };
    app.add_plugin(SimPlugin::with_world(world.clone(), config))
        .unwrap();
    app.add_plugin(PerceptionPlugin::oracle(oracle, fusion, &Taxonomy::embedded()).unwrap())
        .unwrap();
    (app, world)
}

fn objects(app: &mut App) -> Vec<DetectedObject> {
    let mut q = app.world.query::<&DetectedObject>();
    let mut v: Vec<DetectedObject> = q.iter(&app.world).cloned().collect();
    v.sort_by_key(|o| o.id);
    v
}

#[test]
fn a_perfect_oracle_fuses_the_visible_furniture_into_objects_with_rooms() {
    let (mut app, world) = app(OracleConfig::default(), FusionConfig::default());
    let mut messages = 0;
    for _ in 0..10 {
        app.update();
        let m = app.world.resource::<Messages<ObjectsObserved>>();
        messages += m.iter_current_update_messages().count();
    }
    assert!(messages >= 4, "{messages} ObjectsObserved messages");
    let stats = app.world.resource::<PerceptionStats>().clone();
    assert!(stats.frames >= 4 && stats.failed_frames == 0, "{stats:?}");
    let objs = objects(&mut app);
    assert!(objs.len() >= 3, "{} objects", objs.len());
    for o in &objs {
        assert_eq!(o.room, Some(RoomId(0)));
        assert!(o.observations >= 2, "{o:?}");
        // Each fused object is a true object of its class, box for box.
        let best = world
            .objects
            .iter()
            .filter(|w| w.class == o.class)
            .map(|w| w.bbox.iou(&o.bbox))
            .fold(0.0f32, f32::max);
        assert!(best > 0.99, "{o:?}: best IoU {best}");
    }
    // Stationary robot, same frames: no duplicates of one object.
    let n = objs.len();
    for _ in 0..6 {
        app.update();
    }
    assert_eq!(objects(&mut app).len(), n);
}

#[test]
fn false_positives_fade_and_real_objects_stay() {
    let oracle = OracleConfig {
        seed: 5,
        false_positives_per_frame: 1.0,
        miss_rate: 0.2,
        center_noise_m: 0.03,
        ..Default::default()
    };
    let fusion = FusionConfig {
        stale_after_s: 1.0,
        confirm_observations: 3,
        ..Default::default()
    };
    let (mut app, world) = app(oracle, fusion);
    for _ in 0..40 {
        app.update();
    }
    let objs = objects(&mut app);
    assert!(!objs.is_empty());
    let spurious: Vec<_> = objs
        .iter()
        .filter(|o| {
            world
                .objects
                .iter()
                .all(|w| w.class != o.class || w.bbox.center.distance(o.bbox.center) > 0.5)
        })
        .collect();
    // False positives are one-frame objects: removed once stale (only the last second's remain).
    assert!(
        spurious.len() <= 6,
        "{} spurious of {}: {spurious:?}",
        spurious.len(),
        objs.len()
    );
    assert!(spurious.iter().all(|o| o.observations == 1), "{spurious:?}");
    let real = objs.len() - spurious.len();
    assert!(real >= 3, "{real} real objects");
}
