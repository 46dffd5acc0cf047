//! One frame of the layout as typed values ([`FrameRecord`]), garvey's extra per-frame
//! file `meta/ID.txt` ([`FrameMeta`]), splits and frame ids.

use crate::calib::Calib;
use crate::depth::DepthPoint;
use crate::error::{DatasetError, Result};
use crate::label::ObjectLabel;
use crate::text::{push_floats, token_lines};
use std::fmt::Write;
use std::path::Path;

/// Formats a frame id as the layout's file stem: `%06d`.
pub fn frame_stem(id: u32) -> String {
    format!("{id:06}")
}

/// Everything the layout stores about one frame. `None` parts are not written.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRecord {
    /// Frame id; files are named `%06d`.
    pub id: u32,
    /// `calib/ID.txt`.
    pub calib: Calib,
    /// `label_dimension/ID.txt`, in file order.
    pub labels: Vec<ObjectLabel>,
    /// `scene/ID.txt`: the scene class of the room the camera is in.
    pub scene: Option<String>,
    /// `depth/ID.txt`.
    pub depth: Option<Vec<DepthPoint>>,
    /// `image/ID.jpg` or `image/ID.png`, RGB8.
    pub image: Option<image::RgbImage>,
    /// `meta/ID.txt`: garvey's extra facts about the frame (not part of SUN RGB-D).
    pub meta: Option<FrameMeta>,
}

/// The three splits of the layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Split {
    /// `train.txt`.
    Train,
    /// `val.txt`.
    Val,
    /// `test.txt`.
    Test,
}

impl Split {
    /// All splits, in the order train, val, test.
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    /// The split's name: `train`, `val` or `test`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

/// Frame ids per split, as `train.txt`, `val.txt` and `test.txt` list them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Splits {
    /// Training frames.
    pub train: Vec<u32>,
    /// Validation frames.
    pub val: Vec<u32>,
    /// Test frames.
    pub test: Vec<u32>,
}

impl Splits {
    /// The ids of one split.
    pub fn get(&self, split: Split) -> &[u32] {
        match split {
            Split::Train => &self.train,
            Split::Val => &self.val,
            Split::Test => &self.test,
        }
    }

    /// The ids of one split, to add to.
    pub fn get_mut(&mut self, split: Split) -> &mut Vec<u32> {
        match split {
            Split::Train => &mut self.train,
            Split::Val => &mut self.val,
            Split::Test => &mut self.test,
        }
    }
}

/// garvey's extra per-frame facts, `meta/ID.txt`: one `key values...` line each.
///
/// ```text
/// building_seed 17
/// building_kind apartment
/// room 3
/// robot_pose 1.5 2.25 0.7854
/// pan_tilt_rad 0.1 -0.2
/// label_visibility 0.93 0.5 1
/// ```
/// `label_visibility` has one fraction per line of the label file, in the same order: the
/// share of the object's projected pixels that the camera actually sees.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameMeta {
    /// Seed of the generated building the frame was taken in.
    pub building_seed: Option<u64>,
    /// `apartment`, `office` or `rooms` (a single generated room).
    pub building_kind: Option<String>,
    /// Index of the room the camera is in.
    pub room: Option<u32>,
    /// Robot pose in the building's map: x, y (metres), yaw (radians).
    pub robot_pose: Option<[f32; 3]>,
    /// Pan and tilt of the camera, radians.
    pub pan_tilt_rad: Option<[f32; 2]>,
    /// Visible fraction of each labelled object, in label order.
    pub label_visibility: Vec<f32>,
}

impl FrameMeta {
    const KEYS: [&'static str; 6] = [
        "building_seed",
        "building_kind",
        "room",
        "robot_pose",
        "pan_tilt_rad",
        "label_visibility",
    ];

    /// The text of a meta file (bit-exact on reading back).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if let Some(v) = self.building_seed {
            let _ = writeln!(s, "building_seed {v}");
        }
        if let Some(v) = &self.building_kind {
            let _ = writeln!(s, "building_kind {v}");
        }
        if let Some(v) = self.room {
            let _ = writeln!(s, "room {v}");
        }
        if let Some(v) = self.robot_pose {
            s.push_str("robot_pose ");
            push_floats(&mut s, &v);
            s.push('\n');
        }
        if let Some(v) = self.pan_tilt_rad {
            s.push_str("pan_tilt_rad ");
            push_floats(&mut s, &v);
            s.push('\n');
        }
        s.push_str("label_visibility");
        if !self.label_visibility.is_empty() {
            s.push(' ');
            push_floats(&mut s, &self.label_visibility);
        }
        s.push('\n');
        s
    }

    /// Parses a meta file; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let mut m = FrameMeta::default();
        for (line, t) in token_lines(text) {
            let want = |n: usize| -> Result<()> {
                if t.len() != n + 1 {
                    Err(DatasetError::parse(
                        path,
                        line,
                        None,
                        format!("'{}' takes {n} value(s), found {}", t[0], t.len() - 1),
                    ))
                } else {
                    Ok(())
                }
            };
            let int = |i: usize| -> Result<u64> {
                t[i].parse().map_err(|_| {
                    DatasetError::parse(
                        path,
                        line,
                        Some(i + 1),
                        format!("'{}' is not a whole number", t[i]),
                    )
                })
            };
            match t[0] {
                "building_seed" => {
                    want(1)?;
                    m.building_seed = Some(int(1)?);
                }
                "building_kind" => {
                    want(1)?;
                    m.building_kind = Some(t[1].to_string());
                }
                "room" => {
                    want(1)?;
                    m.room = Some(u32::try_from(int(1)?).map_err(|_| {
                        DatasetError::parse(path, line, Some(2), "room index too large")
                    })?);
                }
                "robot_pose" => {
                    want(3)?;
                    m.robot_pose = Some(crate::text::finite_f32s::<3>(path, line, &t, 1)?);
                }
                "pan_tilt_rad" => {
                    want(2)?;
                    m.pan_tilt_rad = Some(crate::text::finite_f32s::<2>(path, line, &t, 1)?);
                }
                "label_visibility" => {
                    m.label_visibility = (1..t.len())
                        .map(|i| crate::text::finite_f32(path, line, &t, i))
                        .collect::<Result<_>>()?;
                }
                other => {
                    return Err(DatasetError::parse(
                        path,
                        line,
                        Some(1),
                        format!(
                            "unknown key '{other}'; known keys: {}",
                            Self::KEYS.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meta_round_trips_and_rejects_unknown_keys() {
        let m = FrameMeta {
            building_seed: Some(u64::MAX),
            building_kind: Some("office".into()),
            room: Some(7),
            robot_pose: Some([1.25, -3.0, 0.712_345_6]),
            pan_tilt_rad: Some([0.1, -0.2]),
            label_visibility: vec![1.0, 0.333_333_34, 0.0],
        };
        assert_eq!(FrameMeta::parse(&m.to_text(), Path::new("x")).unwrap(), m);
        let empty = FrameMeta::default();
        assert_eq!(
            FrameMeta::parse(&empty.to_text(), Path::new("x")).unwrap(),
            empty
        );
        let e = FrameMeta::parse("room 1\nheight 2\n", Path::new("meta/000001.txt"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("meta/000001.txt:2: token 1:") && e.contains("height"),
            "{e}"
        );
        let e = FrameMeta::parse("room x\n", Path::new("m"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("m:1: token 2"), "{e}");
    }

    #[test]
    fn stems_are_six_digits() {
        assert_eq!(frame_stem(1), "000001");
        assert_eq!(frame_stem(10335), "010335");
        assert_eq!(frame_stem(1_234_567), "1234567");
    }
}
