//! What garvey believes, as things a viewer draws: `visualization_msgs/MarkerArray` (for
//! RViz and the bridge) and `foxglove.SceneUpdate` (for Foxglove), built from plain values.
//!
//! Objects become boxes coloured by class with a label; each room's scene belief becomes a
//! text at the room's centroid with its top classes. Both start with a delete-all, so a
//! viewer never shows an object that was merged away.

use crate::msgs::{
    ColorRGBA, Duration, Header, Marker, MarkerArray, Point, Pose, Quaternion, Time, Vector3,
};
use garvey_core::ecs::{DetectedObject, Room, SceneBelief};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::{ObjectClassId, SceneClassId, Taxonomy};
use glam::Vec2;
use serde_json::{Value, json};

/// The JSON schema of `foxglove.SceneUpdate` (from `@foxglove/schemas` 2.1.0, MIT).
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("../schemas/foxglove.SceneUpdate.json");
/// Its schema name.
pub const SCENE_UPDATE_NAME: &str = "foxglove.SceneUpdate";

/// An object to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectView {
    /// Stable id.
    pub id: u32,
    /// Class name.
    pub class: String,
    /// Box in the map frame.
    pub bbox: OrientedBox,
    /// Confidence 0..1.
    pub confidence: f32,
}

/// A room's belief to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomView {
    /// Room index.
    pub room: u16,
    /// Where to put the label (room centroid), map frame.
    pub anchor: Vec2,
    /// Best classes with probabilities, best first.
    pub top: Vec<(String, f32)>,
    /// Frames fused.
    pub frames: u32,
}

/// A colour per class name, stable across runs (hash of the name onto a hue wheel).
pub fn class_color(name: &str) -> [f32; 3] {
    let h = name
        .bytes()
        .fold(2166136261u32, |h, b| (h ^ b as u32).wrapping_mul(16777619));
    let hue = (h % 360) as f32 / 60.0;
    let x = 1.0 - (hue % 2.0 - 1.0).abs();
    let (r, g, b) = match hue as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    // Pastel: mix with white so labels stay readable.
    [0.3 + 0.7 * r, 0.3 + 0.7 * g, 0.3 + 0.7 * b]
}

fn room_text(r: &RoomView) -> String {
    let top: Vec<String> = r
        .top
        .iter()
        .map(|(n, p)| format!("{n} {:.0}%", p * 100.0))
        .collect();
    format!("room {}: {} ({} frames)", r.room, top.join(", "), r.frames)
}

fn box_pose(b: &OrientedBox) -> Pose {
    Pose {
        position: Point {
            x: b.center.x as f64,
            y: b.center.y as f64,
            z: b.center.z as f64,
        },
        orientation: Quaternion::from_yaw(b.yaw as f64),
    }
}

/// Markers for objects (namespace `objects`: cubes, `labels`: texts) and room beliefs
/// (namespace `rooms`), in `frame_id`.
pub fn marker_array(
    stamp: Time,
    frame_id: &str,
    objects: &[ObjectView],
    rooms: &[RoomView],
) -> MarkerArray {
    let header = Header {
        stamp,
        frame_id: frame_id.to_string(),
    };
    let mut markers = vec![Marker {
        header: header.clone(),
        action: Marker::DELETEALL,
        ..Marker::default()
    }];
    for o in objects {
        let [r, g, b] = class_color(&o.class);
        let size = o.bbox.half_extents * 2.0;
        let pose = box_pose(&o.bbox);
        markers.push(Marker {
            header: header.clone(),
            ns: "objects".into(),
            id: o.id as i32,
            type_: Marker::CUBE,
            action: Marker::ADD,
            pose,
            scale: Vector3 {
                x: size.x as f64,
                y: size.y as f64,
                z: size.z as f64,
            },
            color: ColorRGBA {
                r,
                g,
                b,
                a: 0.3 + 0.5 * o.confidence.clamp(0.0, 1.0),
            },
            lifetime: Duration::default(),
            ..Marker::default()
        });
        let mut label_pose = pose;
        label_pose.position.z += o.bbox.half_extents.z as f64 + 0.15;
        markers.push(Marker {
            header: header.clone(),
            ns: "labels".into(),
            id: o.id as i32,
            type_: Marker::TEXT_VIEW_FACING,
            action: Marker::ADD,
            pose: label_pose,
            scale: Vector3 {
                z: 0.15,
                ..Vector3::default()
            },
            color: ColorRGBA {
                r: 1.0,
                g: 1.0,
                b: 1.0,
                a: 1.0,
            },
            text: format!("{} {:.2}", o.class, o.confidence),
            ..Marker::default()
        });
    }
    for room in rooms {
        markers.push(Marker {
            header: header.clone(),
            ns: "rooms".into(),
            id: room.room as i32,
            type_: Marker::TEXT_VIEW_FACING,
            action: Marker::ADD,
            pose: Pose {
                position: Point {
                    x: room.anchor.x as f64,
                    y: room.anchor.y as f64,
                    z: 2.2,
                },
                orientation: Quaternion::default(),
            },
            scale: Vector3 {
                z: 0.3,
                ..Vector3::default()
            },
            color: ColorRGBA {
                r: 1.0,
                g: 0.9,
                b: 0.3,
                a: 1.0,
            },
            text: room_text(room),
            ..Marker::default()
        });
    }
    MarkerArray { markers }
}

fn json_time(t: Time) -> Value {
    json!({ "sec": t.sec.max(0), "nsec": t.nanosec })
}

fn json_pose(p: &Pose) -> Value {
    json!({
        "position": { "x": p.position.x, "y": p.position.y, "z": p.position.z },
        "orientation": { "x": p.orientation.x, "y": p.orientation.y, "z": p.orientation.z, "w": p.orientation.w },
    })
}

/// A `foxglove.SceneUpdate` (JSON) replacing all entities: one entity per object (a cube
/// and a label) and one per room (a text).
pub fn scene_update(
    stamp: Time,
    frame_id: &str,
    objects: &[ObjectView],
    rooms: &[RoomView],
) -> Value {
    let mut entities = Vec::new();
    for o in objects {
        let [r, g, b] = class_color(&o.class);
        let size = o.bbox.half_extents * 2.0;
        let pose = box_pose(&o.bbox);
        let mut label = pose;
        label.position.z += o.bbox.half_extents.z as f64 + 0.15;
        entities.push(json!({
            "timestamp": json_time(stamp),
            "frame_id": frame_id,
            "id": format!("object/{}", o.id),
            "lifetime": { "sec": 0, "nsec": 0 },
            "frame_locked": false,
            "metadata": [
                { "key": "class", "value": o.class },
                { "key": "confidence", "value": format!("{:.3}", o.confidence) },
            ],
            "cubes": [{
                "pose": json_pose(&pose),
                "size": { "x": size.x, "y": size.y, "z": size.z },
                "color": { "r": r, "g": g, "b": b, "a": 0.3 + 0.5 * o.confidence.clamp(0.0, 1.0) },
            }],
            "arrows": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [], "models": [],
            "texts": [{
                "pose": json_pose(&label),
                "billboard": true,
                "font_size": 14.0,
                "scale_invariant": true,
                "color": { "r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0 },
                "text": format!("{} {:.2}", o.class, o.confidence),
            }],
        }));
    }
    for room in rooms {
        let pose = Pose {
            position: Point {
                x: room.anchor.x as f64,
                y: room.anchor.y as f64,
                z: 2.2,
            },
            orientation: Quaternion::default(),
        };
        entities.push(json!({
            "timestamp": json_time(stamp),
            "frame_id": frame_id,
            "id": format!("room/{}", room.room),
            "lifetime": { "sec": 0, "nsec": 0 },
            "frame_locked": false,
            "metadata": room.top.iter().map(|(n, p)| json!({ "key": n, "value": format!("{p:.3}") })).collect::<Vec<_>>(),
            "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [], "models": [],
            "texts": [{
                "pose": json_pose(&pose),
                "billboard": true,
                "font_size": 18.0,
                "scale_invariant": true,
                "color": { "r": 1.0, "g": 0.9, "b": 0.3, "a": 1.0 },
                "text": room_text(room),
            }],
        }));
    }
    json!({
        "deletions": [{ "timestamp": json_time(stamp), "type": 1, "id": "" }],
        "entities": entities,
    })
}

/// Object and room views of the world, for markers (shared with the ROS bridge).
pub fn world_views(
    taxonomy: &Taxonomy,
    objects: impl Iterator<Item = DetectedObject>,
    rooms: impl Iterator<Item = (Room, SceneBelief)>,
) -> (Vec<ObjectView>, Vec<RoomView>) {
    let object_name = |c: ObjectClassId| {
        if (c.0 as usize) < taxonomy.num_objects() {
            taxonomy.object_name(c).to_string()
        } else {
            format!("class_{}", c.0)
        }
    };
    let scene_name = |c: SceneClassId| {
        if (c.0 as usize) < taxonomy.num_scenes() {
            taxonomy.scene_name(c).to_string()
        } else {
            format!("scene_{}", c.0)
        }
    };
    let mut objects: Vec<ObjectView> = objects
        .map(|o| ObjectView {
            id: o.id.0,
            class: object_name(o.class),
            bbox: o.bbox,
            confidence: o.confidence,
        })
        .collect();
    objects.sort_by_key(|o| o.id);
    let mut rooms: Vec<RoomView> = rooms
        .map(|(room, belief)| {
            let n = room.polygon.len().max(1) as f32;
            let anchor = room.polygon.iter().copied().sum::<glam::Vec2>() / n;
            RoomView {
                room: room.id.0,
                anchor,
                top: belief
                    .top_k(3)
                    .into_iter()
                    .map(|(c, p)| (scene_name(c), p))
                    .collect(),
                frames: belief.frames,
            }
        })
        .collect();
    rooms.sort_by_key(|r| r.room);
    (objects, rooms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn views() -> (Vec<ObjectView>, Vec<RoomView>) {
        (
            vec![ObjectView {
                id: 4,
                class: "chair".into(),
                bbox: OrientedBox::new(Vec3::new(1.0, 2.0, 0.4), Vec3::new(0.6, 0.5, 0.8), 0.3),
                confidence: 0.9,
            }],
            vec![RoomView {
                room: 2,
                anchor: Vec2::new(3.0, 1.0),
                top: vec![("kitchen".into(), 0.7), ("dining_room".into(), 0.2)],
                frames: 5,
            }],
        )
    }

    #[test]
    fn markers_delete_all_then_draw_boxes_labels_and_rooms() {
        let (o, r) = views();
        let m = marker_array(Time::default(), "map", &o, &r);
        assert_eq!(m.markers[0].action, Marker::DELETEALL);
        let cube = &m.markers[1];
        assert_eq!(
            (cube.type_, cube.id, cube.ns.as_str()),
            (Marker::CUBE, 4, "objects")
        );
        assert!(
            (cube.scale.x - 0.6).abs() < 1e-6 && (cube.pose.orientation.yaw() - 0.3).abs() < 1e-6
        );
        assert_eq!(m.markers[2].text, "chair 0.90");
        assert_eq!(
            m.markers[3].text,
            "room 2: kitchen 70%, dining_room 20% (5 frames)"
        );
        // It encodes.
        assert!(crate::cdr::encode(&m).is_ok());
    }

    #[test]
    fn scene_update_has_the_fields_foxglove_reads() {
        let (o, r) = views();
        let v = scene_update(Time { sec: 1, nanosec: 2 }, "map", &o, &r);
        assert_eq!(v["entities"].as_array().unwrap().len(), 2);
        assert_eq!(v["entities"][0]["cubes"][0]["size"]["y"], 0.5);
        assert_eq!(v["entities"][1]["id"], "room/2");
        assert_eq!(v["deletions"][0]["type"], 1);
        let schema: Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
        assert_eq!(schema["title"], SCENE_UPDATE_NAME);
        // Every key we write is one the schema declares, and every required key is there.
        let items = &schema["properties"]["entities"]["items"];
        for e in v["entities"].as_array().unwrap() {
            for k in e.as_object().unwrap().keys() {
                assert!(
                    items["properties"].get(k).is_some(),
                    "{k} not in the schema"
                );
            }
            for k in items["required"].as_array().unwrap() {
                assert!(e.get(k.as_str().unwrap()).is_some(), "required {k} missing");
            }
        }
        let text_items = &items["properties"]["texts"]["items"];
        for k in text_items["required"].as_array().unwrap() {
            assert!(
                v["entities"][1]["texts"][0]
                    .get(k.as_str().unwrap())
                    .is_some(),
                "text needs {k}"
            );
        }
    }

    #[test]
    fn class_colours_are_stable_and_in_range() {
        assert_eq!(class_color("mug"), class_color("mug"));
        assert!(class_color("keys").iter().all(|c| (0.0..=1.0).contains(c)));
    }
}
