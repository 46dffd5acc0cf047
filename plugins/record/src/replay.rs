//! Reading a ROS 2 bag (MCAP, as `ros2 bag record -s mcap` or our recorder writes it)
//! into garvey frames: RGB and depth decoded and paired by stamp, intrinsics from
//! camera_info, the pose from odometry or TF.
//!
//! This is the part of `garvey replay` that knows about the bag; feeding the frames
//! through an App is the CLI's job. Damage in the file ends the read with a report of
//! where and why; bad messages are counted per topic and kind, like the live bridge.

use crate::error::RecordError;
use crate::reader::{ReadReport, read_messages};
use garvey_core::frames::{CameraFrames, CameraMount, Pose2, RigidTransform, wrap_angle};
use garvey_ros_msgs::cdr;
use garvey_ros_msgs::image::{decode_depth, decode_rgb, intrinsics};
use garvey_ros_msgs::msgs::{CameraInfo, Image, Odometry, TFMessage};
use garvey_ros_msgs::pairing::{FramePairer, PairedFrame, PairingStats};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Which topics of a bag carry what. Defaults: both ZED2 name generations, `/odom`, `/tf`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct BagTopics {
    /// RGB image topics.
    pub rgb: Vec<String>,
    /// Depth image topics.
    pub depth: Vec<String>,
    /// camera_info topics.
    pub camera_info: Vec<String>,
    /// Odometry topics.
    pub odom: Vec<String>,
    /// TF topics.
    pub tf: Vec<String>,
    /// TF parent of the pose.
    pub tf_parent: String,
    /// TF child of the pose.
    pub tf_child: String,
    /// TF child of `tf_child` that is the camera (x forward, y left, z up), for tools that
    /// need the pan-tilt pose of each frame ([`read_poses`]).
    pub tf_camera: String,
}

impl Default for BagTopics {
    fn default() -> Self {
        let z = "/zed/zed_node";
        Self {
            rgb: vec![
                format!("{z}/rgb/color/rect/image"),
                format!("{z}/rgb/image_rect_color"),
            ],
            depth: vec![format!("{z}/depth/depth_registered")],
            camera_info: vec![
                format!("{z}/rgb/color/rect/camera_info"),
                format!("{z}/rgb/camera_info"),
            ],
            odom: vec!["/odom".into(), format!("{z}/odom")],
            tf: vec!["/tf".into()],
            tf_parent: "map".into(),
            tf_child: "base_link".into(),
            tf_camera: "camera_link".into(),
        }
    }
}

impl BagTopics {
    /// Keeps only the topics named in `only` (the CLI's `--topics`); errors name a topic
    /// that is in no role.
    pub fn restrict(&mut self, only: &[String]) -> Result<(), String> {
        let all: Vec<&String> = self
            .rgb
            .iter()
            .chain(&self.depth)
            .chain(&self.camera_info)
            .chain(&self.odom)
            .chain(&self.tf)
            .collect();
        for t in only {
            if !all.contains(&t) {
                return Err(format!(
                    "topic `{t}` is none of the RGB, depth, camera_info, odometry or TF topics ({})",
                    all.iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        for list in [
            &mut self.rgb,
            &mut self.depth,
            &mut self.camera_info,
            &mut self.odom,
            &mut self.tf,
        ] {
            list.retain(|t| only.contains(t));
        }
        Ok(())
    }
}

/// A frame from a bag.
#[derive(Debug, Clone)]
pub struct BagFrame {
    /// RGB-D and intrinsics; `stamp_s` is the header stamp.
    pub frame: PairedFrame,
    /// The newest pose at or before the frame, if the bag has one.
    pub pose: Option<Pose2>,
    /// Log time of the message that completed the pair, nanoseconds.
    pub log_time_ns: u64,
}

/// What reading a bag found.
#[derive(Debug, Clone, Serialize)]
pub struct BagSummary {
    /// How the file read ended.
    pub read: ReadReport,
    /// Messages per topic (all topics, used or not).
    pub topics: BTreeMap<String, u64>,
    /// Bad messages by `topic kind`.
    pub bad_input: BTreeMap<String, u64>,
    /// Pairing counters.
    pub pairing: PairingStats,
}

/// Reads a bag, calling `on_frame` for every paired frame in order until it returns false.
pub fn read_bag(
    path: &Path,
    topics: &BagTopics,
    pair_tolerance_s: f64,
    mut on_frame: impl FnMut(BagFrame) -> bool,
) -> Result<BagSummary, RecordError> {
    let mut pairer = FramePairer::new(pair_tolerance_s, 8);
    let mut per_topic: BTreeMap<String, u64> = BTreeMap::new();
    let mut bad: BTreeMap<String, u64> = BTreeMap::new();
    let mut pose: Option<Pose2> = None;
    let mut count_bad = |topic: &str, kind: &str| {
        *bad.entry(format!("{topic} {kind}")).or_default() += 1;
    };
    let has = |list: &[String], t: &str| list.iter().any(|x| x == t);
    let read = read_messages(path, |m| {
        let topic = m.channel.topic.as_str();
        *per_topic.entry(topic.to_string()).or_default() += 1;
        if m.channel.message_encoding != "cdr" {
            return true;
        }
        let paired = if has(&topics.rgb, topic) {
            match cdr::decode::<Image>(m.data) {
                Ok(img) => match decode_rgb(&img) {
                    Ok(rgb) => pairer.push_rgb(rgb),
                    Err(e) => {
                        count_bad(topic, e.kind());
                        None
                    }
                },
                Err(_) => {
                    count_bad(topic, "cdr");
                    None
                }
            }
        } else if has(&topics.depth, topic) {
            match cdr::decode::<Image>(m.data) {
                Ok(img) => match decode_depth(&img) {
                    Ok(d) => pairer.push_depth(d),
                    Err(e) => {
                        count_bad(topic, e.kind());
                        None
                    }
                },
                Err(_) => {
                    count_bad(topic, "cdr");
                    None
                }
            }
        } else if has(&topics.camera_info, topic) {
            match cdr::decode::<CameraInfo>(m.data).map(|i| intrinsics(&i)) {
                Ok(Ok(k)) => pairer.set_intrinsics(k),
                Ok(Err(e)) => count_bad(topic, e.kind()),
                Err(_) => count_bad(topic, "cdr"),
            }
            None
        } else if has(&topics.odom, topic) {
            match cdr::decode::<Odometry>(m.data) {
                Ok(o) => {
                    let p = &o.pose.pose;
                    let p2 = Pose2::new(
                        p.position.x as f32,
                        p.position.y as f32,
                        p.orientation.yaw() as f32,
                    );
                    if p2.is_finite() {
                        pose = Some(p2);
                    } else {
                        count_bad(topic, "pose");
                    }
                }
                Err(_) => count_bad(topic, "cdr"),
            }
            None
        } else if has(&topics.tf, topic) {
            match cdr::decode::<TFMessage>(m.data) {
                Ok(tf) => {
                    for t in &tf.transforms {
                        if t.header.frame_id.trim_start_matches('/') == topics.tf_parent
                            && t.child_frame_id.trim_start_matches('/') == topics.tf_child
                        {
                            let tr = &t.transform;
                            let p2 = Pose2::new(
                                tr.translation.x as f32,
                                tr.translation.y as f32,
                                tr.rotation.yaw() as f32,
                            );
                            if p2.is_finite() {
                                pose = Some(p2);
                            }
                        }
                    }
                }
                Err(_) => count_bad(topic, "cdr"),
            }
            None
        } else {
            None
        };
        match paired {
            Some(Ok(frame)) => on_frame(BagFrame {
                frame,
                pose,
                log_time_ns: m.log_time_ns,
            }),
            Some(Err(e)) => {
                count_bad(topic, e.kind());
                true
            }
            None => true,
        }
    })?;
    Ok(BagSummary {
        read,
        topics: per_topic,
        bad_input: bad,
        pairing: pairer.stats,
    })
}

/// A bag's poses by header stamp, for tools that need the pose at each frame's exposure
/// rather than the newest one read before it: a recorder writes a frame's TF after its
/// images, so [`BagFrame::pose`] is the previous tick's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseTrack {
    /// `tf_parent -> tf_child` from TF, (stamp s, pose), in stamp order.
    pub tf: Vec<(f64, Pose2)>,
    /// Odometry poses, in stamp order.
    pub odom: Vec<(f64, Pose2)>,
    /// `tf_child -> tf_camera` from TF, in stamp order.
    pub camera: Vec<(f64, RigidTransform)>,
}

impl PoseTrack {
    /// The base pose at `stamp_s`, linearly interpolated between the samples around it,
    /// from TF when the bag has any and odometry otherwise (they may be in different
    /// frames, so they are never mixed). None when no sample is within `max_gap_s`.
    pub fn base_at(&self, stamp_s: f64, max_gap_s: f64) -> Option<Pose2> {
        let track = if self.tf.is_empty() {
            &self.odom
        } else {
            &self.tf
        };
        let (before, after) = around(track, stamp_s);
        match (before, after) {
            (Some((ta, a)), Some((tb, b))) if tb - ta <= 2.0 * max_gap_s && tb > ta => {
                let w = ((stamp_s - ta) / (tb - ta)) as f32;
                Some(Pose2::new(
                    a.x + (b.x - a.x) * w,
                    a.y + (b.y - a.y) * w,
                    wrap_angle(a.yaw + wrap_angle(b.yaw - a.yaw) * w),
                ))
            }
            _ => nearest(before, after, stamp_s, max_gap_s),
        }
    }

    /// The camera's pose on the base at `stamp_s`: the nearest sample within `max_gap_s`.
    pub fn camera_at(&self, stamp_s: f64, max_gap_s: f64) -> Option<RigidTransform> {
        let (before, after) = around(&self.camera, stamp_s);
        nearest(before, after, stamp_s, max_gap_s)
    }

    /// The camera's frames at `stamp_s`: the base from [`base_at`](Self::base_at), the
    /// camera on it from TF ([`camera_at`](Self::camera_at), pan and tilt included), and
    /// without camera TF (a third-party bag) `mount` at pan 0, tilt 0. The flag says the
    /// mount was assumed. None without a base pose within `max_gap_s`.
    pub fn frames_at(
        &self,
        stamp_s: f64,
        max_gap_s: f64,
        mount: &CameraMount,
    ) -> Option<(CameraFrames, bool)> {
        let base = self.base_at(stamp_s, max_gap_s)?;
        let map_from_base = base.to_transform();
        Some(match self.camera_at(stamp_s, max_gap_s) {
            Some(base_from_camera) => (
                CameraFrames::from_camera_link(map_from_base, map_from_base * base_from_camera),
                false,
            ),
            None => (CameraFrames::new(base, mount, 0.0, 0.0), true),
        })
    }
}

/// A stamped sample of a track: (stamp, value).
type Sample<T> = (f64, T);

/// The last sample at or before `t` and the first after it.
fn around<T: Copy>(track: &[Sample<T>], t: f64) -> (Option<Sample<T>>, Option<Sample<T>>) {
    let i = track.partition_point(|(s, _)| *s <= t);
    (i.checked_sub(1).map(|j| track[j]), track.get(i).copied())
}

/// Whichever of two samples is nearer to `t`, if within `max_gap_s`.
fn nearest<T: Copy>(
    before: Option<(f64, T)>,
    after: Option<(f64, T)>,
    t: f64,
    max_gap_s: f64,
) -> Option<T> {
    [before, after]
        .into_iter()
        .flatten()
        .map(|(s, v)| ((s - t).abs(), v))
        .filter(|(gap, _)| *gap <= max_gap_s)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, v)| v)
}

/// Reads only the poses of a bag (TF and odometry, by header stamp); damage ends the read
/// as in [`read_bag`], whose report is returned with the track.
pub fn read_poses(path: &Path, topics: &BagTopics) -> Result<(PoseTrack, ReadReport), RecordError> {
    let mut track = PoseTrack::default();
    let has = |list: &[String], t: &str| list.iter().any(|x| x == t);
    let frame = |f: &str| f.trim_start_matches('/').to_string();
    // Some writers leave header stamps at zero; their log time is the next best thing.
    let stamp_of = |t: &garvey_ros_msgs::msgs::Time, log_time_ns: u64| match t.as_nanos() {
        0 => log_time_ns as f64 * 1e-9,
        _ => t.as_secs_f64(),
    };
    let read = read_messages(path, |m| {
        let topic = m.channel.topic.as_str();
        if m.channel.message_encoding != "cdr" {
            return true;
        }
        if has(&topics.odom, topic) {
            if let Ok(o) = cdr::decode::<Odometry>(m.data) {
                let p = &o.pose.pose;
                let p2 = Pose2::new(
                    p.position.x as f32,
                    p.position.y as f32,
                    p.orientation.yaw() as f32,
                );
                if p2.is_finite() {
                    track
                        .odom
                        .push((stamp_of(&o.header.stamp, m.log_time_ns), p2));
                }
            }
        } else if has(&topics.tf, topic)
            && let Ok(tf) = cdr::decode::<TFMessage>(m.data)
        {
            for t in &tf.transforms {
                let (parent, child) = (frame(&t.header.frame_id), frame(&t.child_frame_id));
                let stamp = stamp_of(&t.header.stamp, m.log_time_ns);
                let tr = &t.transform;
                if parent == topics.tf_parent && child == topics.tf_child {
                    let p2 = Pose2::new(
                        tr.translation.x as f32,
                        tr.translation.y as f32,
                        tr.rotation.yaw() as f32,
                    );
                    if p2.is_finite() {
                        track.tf.push((stamp, p2));
                    }
                } else if parent == topics.tf_child && child == topics.tf_camera {
                    let r = RigidTransform::new(
                        tr.rotation.to_glam(),
                        glam::Vec3::new(
                            tr.translation.x as f32,
                            tr.translation.y as f32,
                            tr.translation.z as f32,
                        ),
                    );
                    if r.translation.is_finite() && r.rotation.is_finite() {
                        track.camera.push((stamp, r));
                    }
                }
            }
        }
        true
    })?;
    for list in [&mut track.tf, &mut track.odom] {
        list.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    track.camera.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((track, read))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::writer::{McapRecorder, RecorderOptions};
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_ros_msgs::image::{camera_info, depth_image};
    use garvey_ros_msgs::msgs::{Header, Time};

    /// A small ZED2-like bag: bgra8 RGB, 16UC1 depth, camera_info, odometry; frame 3
    /// has a wrong encoding.
    fn write_bag(path: &Path, frames: u32) {
        let mut rec = McapRecorder::create(path, &RecorderOptions::default()).unwrap();
        let k = CameraIntrinsics::zed2_like(4, 2);
        let t = BagTopics::default();
        for i in 0..frames {
            let stamp = Time::from_secs_f64(100.0 + i as f64 / 15.0);
            let ns = stamp.as_nanos();
            let h = Header {
                stamp,
                frame_id: "zed_left_camera_optical_frame".into(),
            };
            let mut odom = Odometry::default();
            odom.pose.pose.position.x = i as f64 * 0.1;
            rec.write_ros("/odom", ns, &odom).unwrap();
            rec.write_ros(&t.camera_info[0], ns, &camera_info(h.clone(), &k))
                .unwrap();
            let rgb = Image {
                header: h.clone(),
                height: 2,
                width: 4,
                encoding: if i == 3 {
                    "yuv422".into()
                } else {
                    "bgra8".into()
                },
                is_bigendian: 0,
                step: 16,
                data: vec![i as u8; 32],
            };
            rec.write_ros(&t.rgb[0], ns, &rgb).unwrap();
            let mut depth = depth_image(h, 4, 2, &[1.5; 8]);
            depth.encoding = "16UC1".into();
            depth.step = 8;
            depth.data = [1500u16; 8].iter().flat_map(|v| v.to_le_bytes()).collect();
            rec.write_ros(&t.depth[0], ns, &depth).unwrap();
        }
        rec.finish().unwrap();
    }

    #[test]
    fn reads_pairs_and_counts_bad_frames() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("zed.mcap");
        write_bag(&p, 10);
        let mut frames = Vec::new();
        let s = read_bag(&p, &BagTopics::default(), 0.01, |f| {
            frames.push(f);
            true
        })
        .unwrap();
        assert_eq!(frames.len(), 9);
        assert_eq!(
            s.bad_input
                .get("/zed/zed_node/rgb/color/rect/image encoding"),
            Some(&1)
        );
        let f = &frames[0].frame;
        assert!((f.depth_m[0] - 1.5).abs() < 1e-6);
        assert_eq!(f.intrinsics.width, 4);
        assert!((frames[8].pose.unwrap().x - 0.9).abs() < 1e-5);
        assert_eq!(s.pairing.paired, 9);
    }

    #[test]
    fn poses_are_looked_up_by_stamp_and_interpolated() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("zed.mcap");
        write_bag(&p, 10);
        let (track, read) = read_poses(&p, &BagTopics::default()).unwrap();
        assert_eq!(read.end, crate::reader::ReadEnd::Complete);
        assert_eq!(track.odom.len(), 10);
        assert!(track.tf.is_empty() && track.camera.is_empty());
        // Odometry x is 0.1 a frame at 15 frames a second.
        let halfway = track.base_at(100.0 + 2.5 / 15.0, 0.1).unwrap();
        assert!((halfway.x - 0.25).abs() < 1e-4, "{halfway:?}");
        assert!(track.base_at(99.0, 0.1).is_none());
        assert!((track.base_at(99.95, 0.1).unwrap().x).abs() < 1e-6);
        // Without camera TF the mount is assumed, and said to be.
        let mount = CameraMount::default();
        let (frames, assumed) = track.frames_at(100.0, 0.1, &mount).unwrap();
        assert!(assumed);
        assert_eq!(
            frames,
            CameraFrames::new(Pose2::default(), &mount, 0.0, 0.0)
        );
    }

    #[test]
    fn a_frame_takes_its_camera_from_tf_with_the_pan_and_tilt() {
        let mount = CameraMount::default();
        let base = Pose2::new(1.0, 2.0, 0.5);
        // The pan-tilt turned: camera_link on the base is the mount at pan 0.4, tilt -0.3.
        let base_from_camera = mount.base_from_camera_link(0.4, -0.3);
        let track = PoseTrack {
            tf: vec![(10.0, base), (10.2, base)],
            odom: Vec::new(),
            camera: vec![(10.0, base_from_camera), (10.2, RigidTransform::IDENTITY)],
        };
        let (frames, assumed) = track.frames_at(10.05, 0.1, &mount).unwrap();
        assert!(!assumed);
        let expected = CameraFrames::new(base, &mount, 0.4, -0.3);
        let d = frames.map_from_camera_link.translation - expected.map_from_camera_link.translation;
        assert!(d.length() < 1e-5, "{frames:?} against {expected:?}");
        assert!(
            frames
                .map_from_camera_link
                .rotation
                .abs_diff_eq(expected.map_from_camera_link.rotation, 1e-5)
        );
        assert!(track.frames_at(50.0, 0.1, &mount).is_none());
    }

    #[test]
    fn restricting_topics_names_unknown_ones() {
        let mut t = BagTopics::default();
        assert!(t.restrict(&["/nope".into()]).unwrap_err().contains("/nope"));
        t.restrict(&[
            "/odom".into(),
            "/zed/zed_node/depth/depth_registered".into(),
        ])
        .unwrap();
        assert!(t.rgb.is_empty() && t.odom == ["/odom"]);
    }
}
