//! What garvey believes, as things a viewer draws: `visualization_msgs/MarkerArray` (for
//! RViz and the bridge) and `foxglove_msgs/msg/SceneUpdate` (Foxglove's scene, as a ROS 2
//! message so that a recording stays a ROS 2 bag throughout), built from plain values.
//!
//! Objects become boxes coloured by class with a label; each room's scene belief becomes a
//! text at the room's centroid with its top classes. Both start with a delete-all, so a
//! viewer never shows an object that was merged away.

use crate::msgs::{
    Color, ColorRGBA, CubePrimitive, Duration, Header, KeyValuePair, Marker, MarkerArray, Point,
    Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive, Time, Vector3,
};
use garvey_core::ecs::{DetectedObject, Room, SceneBelief};
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::{ObjectClassId, SceneClassId, Taxonomy};
use glam::Vec2;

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

/// A `foxglove_msgs/msg/SceneUpdate` replacing all entities: one entity per object (a
/// cube and a label) and one per room (a text).
pub fn scene_update(
    stamp: Time,
    frame_id: &str,
    objects: &[ObjectView],
    rooms: &[RoomView],
) -> SceneUpdate {
    let entity = |id: String, metadata: Vec<KeyValuePair>| SceneEntity {
        timestamp: stamp,
        frame_id: frame_id.to_string(),
        id,
        lifetime: Duration::default(),
        frame_locked: false,
        metadata,
        ..SceneEntity::default()
    };
    let mut entities = Vec::new();
    for o in objects {
        let [r, g, b] = class_color(&o.class);
        let size = o.bbox.half_extents * 2.0;
        let pose = box_pose(&o.bbox);
        let mut label = pose;
        label.position.z += o.bbox.half_extents.z as f64 + 0.15;
        let mut e = entity(
            format!("object/{}", o.id),
            vec![
                KeyValuePair {
                    key: "class".into(),
                    value: o.class.clone(),
                },
                KeyValuePair {
                    key: "confidence".into(),
                    value: format!("{:.3}", o.confidence),
                },
            ],
        );
        e.cubes.push(CubePrimitive {
            pose,
            size: Vector3 {
                x: size.x as f64,
                y: size.y as f64,
                z: size.z as f64,
            },
            color: Color::rgba(r, g, b, 0.3 + 0.5 * o.confidence.clamp(0.0, 1.0)),
        });
        e.texts.push(TextPrimitive {
            pose: label,
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Color::rgba(1.0, 1.0, 1.0, 1.0),
            text: format!("{} {:.2}", o.class, o.confidence),
        });
        entities.push(e);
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
        let metadata = room
            .top
            .iter()
            .map(|(n, p)| KeyValuePair {
                key: n.clone(),
                value: format!("{p:.3}"),
            })
            .collect();
        let mut e = entity(format!("room/{}", room.room), metadata);
        e.texts.push(TextPrimitive {
            pose,
            billboard: true,
            font_size: 18.0,
            scale_invariant: true,
            color: Color::rgba(1.0, 0.9, 0.3, 1.0),
            text: room_text(room),
        });
        entities.push(e);
    }
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: stamp,
            type_: SceneEntityDeletion::ALL,
            id: String::new(),
        }],
        entities,
    }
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
    fn scene_update_draws_boxes_labels_and_rooms_after_a_delete_all() {
        let (o, r) = views();
        let stamp = Time { sec: 1, nanosec: 2 };
        let v = scene_update(stamp, "map", &o, &r);
        assert_eq!(v.deletions.len(), 1);
        assert_eq!(v.deletions[0].type_, SceneEntityDeletion::ALL);
        assert_eq!(v.deletions[0].timestamp, stamp);
        assert_eq!(v.entities.len(), 2);
        let obj = &v.entities[0];
        assert_eq!(
            (obj.id.as_str(), obj.frame_id.as_str()),
            ("object/4", "map")
        );
        assert_eq!(obj.timestamp, stamp);
        assert!((obj.cubes[0].size.y - 0.5).abs() < 1e-6);
        assert!((obj.cubes[0].pose.orientation.yaw() - 0.3).abs() < 1e-6);
        assert_eq!(obj.texts[0].text, "chair 0.90");
        assert_eq!(obj.metadata[0].value, "chair");
        let room = &v.entities[1];
        assert_eq!(room.id, "room/2");
        assert!(room.cubes.is_empty());
        assert_eq!(
            room.texts[0].text,
            "room 2: kitchen 70%, dining_room 20% (5 frames)"
        );
        // It goes through CDR unchanged.
        let bytes = crate::cdr::encode(&v).unwrap();
        assert_eq!(crate::cdr::decode::<SceneUpdate>(&bytes).unwrap(), v);
    }

    #[test]
    fn class_colours_are_stable_and_in_range() {
        assert_eq!(class_color("mug"), class_color("mug"));
        assert!(class_color("keys").iter().all(|c| (0.0..=1.0).contains(c)));
    }
}
