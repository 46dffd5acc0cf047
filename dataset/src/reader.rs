//! Reads a SUN RGB-D-layout folder: what garvey's exporter writes, and what the public
//! toolbox exports from the real dataset.
//!
//! Accepted variants, so a user can point garvey at the real SUN RGB-D:
//! - labels in `label_dimension/` or, failing that, `label/`;
//! - images as `image/ID.jpg` or `image/ID.png`;
//! - splits in `train.txt`/`val.txt`/`test.txt` or the toolbox's `train_data_idx.txt`/
//!   `val_data_idx.txt`, ids zero-padded or not;
//! - scene labels in `scene/ID.txt` (one class name) or a root `scenes.txt` of
//!   `ID classname` lines.
//!
//! The `_lenient` reads are for evaluation and classification: a label line or depth row
//! that does not parse, or a class the taxonomy lacks after aliasing, is left out and
//! counted in a [`SkipReport`] (a missing file is still an error).

use crate::calib::Calib;
use crate::classes::{ClassMapper, ClassifiedLabels};
use crate::depth::{DepthPoint, parse_depth, parse_depth_lenient};
use crate::error::{DatasetError, Result};
use crate::frame::{FrameMeta, FrameRecord, Split, frame_stem};
use crate::label::{NumberedLabel, ObjectLabel, parse_labels_lenient, parse_labels_numbered};
use crate::skips::SkipReport;
use crate::text::token_lines;
use garvey_core::taxonomy::ObjectClassId;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Reads one dataset folder. Cheap to open; files are read on demand.
#[derive(Debug)]
pub struct DatasetReader {
    root: PathBuf,
    label_dir: PathBuf,
    /// `scenes.txt`, loaded on first use when a frame has no `scene/ID.txt`.
    scenes_file: OnceLock<Result<HashMap<u32, String>, String>>,
}

impl DatasetReader {
    /// Opens a dataset folder; it must hold `calib/` or a label folder.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self> {
        let root = dir.as_ref().to_path_buf();
        if !root.is_dir() {
            return Err(DatasetError::Layout {
                path: root,
                message: "not a folder".into(),
            });
        }
        let label_dir = if root.join("label_dimension").is_dir() {
            root.join("label_dimension")
        } else {
            root.join("label")
        };
        if !label_dir.is_dir() && !root.join("calib").is_dir() {
            return Err(DatasetError::Layout {
                path: root,
                message:
                    "not a SUN RGB-D-layout dataset: no calib/, label_dimension/ or label/ folder"
                        .into(),
            });
        }
        Ok(Self {
            root,
            label_dir,
            scenes_file: OnceLock::new(),
        })
    }

    /// The dataset folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The ids a split lists, in file order.
    pub fn ids(&self, split: Split) -> Result<Vec<u32>> {
        let ours = self.root.join(format!("{}.txt", split.name()));
        let toolbox = self.root.join(format!("{}_data_idx.txt", split.name()));
        let path = if ours.exists() || !toolbox.exists() {
            ours
        } else {
            toolbox
        };
        let text = read_text(&path, "split id list")?;
        token_lines(&text)
            .map(|(line, t)| {
                if t.len() != 1 {
                    return Err(DatasetError::parse(
                        &path,
                        line,
                        None,
                        format!("expected one frame id, found {} tokens", t.len()),
                    ));
                }
                t[0].parse::<u32>().map_err(|_| {
                    DatasetError::parse(
                        &path,
                        line,
                        Some(1),
                        format!("'{}' is not a frame id", t[0]),
                    )
                })
            })
            .collect()
    }

    /// Every frame id that has a label file (or, without labels, a calib file), sorted.
    pub fn all_ids(&self) -> Result<Vec<u32>> {
        let dir = if self.label_dir.is_dir() {
            self.label_dir.clone()
        } else {
            self.root.join("calib")
        };
        let entries =
            std::fs::read_dir(&dir).map_err(|e| DatasetError::io(&dir, "label folder", e))?;
        let mut ids = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|e| DatasetError::Io {
                path: dir.clone(),
                source: e,
            })?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if let Some(id) = name
                .strip_suffix(".txt")
                .and_then(|s| s.parse::<u32>().ok())
            {
                ids.push(id);
            }
        }
        ids.sort_unstable();
        Ok(ids)
    }

    /// The calibration of a frame.
    pub fn read_calib(&self, id: u32) -> Result<Calib> {
        let path = self
            .root
            .join("calib")
            .join(format!("{}.txt", frame_stem(id)));
        Calib::parse(&read_text(&path, "calibration")?, &path)
    }

    /// The path of a frame's label file.
    pub fn label_path(&self, id: u32) -> PathBuf {
        self.label_dir.join(format!("{}.txt", frame_stem(id)))
    }

    /// The labels of a frame, in file order.
    pub fn read_labels(&self, id: u32) -> Result<Vec<ObjectLabel>> {
        Ok(self
            .read_labels_numbered(id)?
            .into_iter()
            .map(|n| n.label)
            .collect())
    }

    /// The labels of a frame with their line numbers.
    pub fn read_labels_numbered(&self, id: u32) -> Result<Vec<NumberedLabel>> {
        let path = self.label_path(id);
        parse_labels_numbered(&read_text(&path, "3D box labels")?, &path)
    }

    /// The labels of a frame mapped to taxonomy classes (unknown names per `mapper`).
    pub fn read_classified_labels(
        &self,
        id: u32,
        mapper: &ClassMapper<'_>,
    ) -> Result<ClassifiedLabels> {
        mapper.classify(&self.label_path(id), self.read_labels_numbered(id)?)
    }

    /// The labels of a frame that parse, with their line numbers; the other lines are
    /// counted in `skips`.
    pub fn read_labels_lenient(
        &self,
        id: u32,
        skips: &mut SkipReport,
    ) -> Result<Vec<NumberedLabel>> {
        let path = self.label_path(id);
        let text = read_text(&path, "3D box labels")?;
        Ok(parse_labels_lenient(&text, &path, skips))
    }

    /// The labels of a frame that parse and whose class `mapper` knows (after its
    /// aliases); the others are counted in `skips`.
    pub fn read_classified_labels_lenient(
        &self,
        id: u32,
        mapper: &ClassMapper<'_>,
        skips: &mut SkipReport,
    ) -> Result<Vec<(ObjectClassId, ObjectLabel)>> {
        let labels = self.read_labels_lenient(id, skips)?;
        Ok(mapper.classify_lenient(&self.label_path(id), labels, skips))
    }

    /// Whether a frame has a depth point file.
    pub fn has_depth(&self, id: u32) -> bool {
        self.depth_path(id).is_file()
    }

    fn depth_path(&self, id: u32) -> PathBuf {
        self.root
            .join("depth")
            .join(format!("{}.txt", frame_stem(id)))
    }

    /// The depth points of a frame.
    pub fn read_depth(&self, id: u32) -> Result<Vec<DepthPoint>> {
        let path = self.depth_path(id);
        parse_depth(&read_text(&path, "depth points")?, &path)
    }

    /// The depth points of a frame that parse; other rows (NaN points) are counted in
    /// `skips`.
    pub fn read_depth_lenient(&self, id: u32, skips: &mut SkipReport) -> Result<Vec<DepthPoint>> {
        let path = self.depth_path(id);
        Ok(parse_depth_lenient(
            &read_text(&path, "depth points")?,
            &path,
            skips,
        ))
    }

    /// The image file of a frame, `.jpg` preferred over `.png`, if either exists.
    pub fn image_path(&self, id: u32) -> Option<PathBuf> {
        let stem = frame_stem(id);
        ["jpg", "png"]
            .iter()
            .map(|ext| self.root.join("image").join(format!("{stem}.{ext}")))
            .find(|p| p.is_file())
    }

    /// The RGB image of a frame (decoded to RGB8).
    pub fn read_image(&self, id: u32) -> Result<image::RgbImage> {
        let path = self.image_path(id).ok_or_else(|| DatasetError::Missing {
            path: self
                .root
                .join("image")
                .join(format!("{}.jpg", frame_stem(id))),
            what: "image (.jpg or .png)",
        })?;
        let img = image::ImageReader::open(&path)
            .map_err(|e| DatasetError::io(&path, "image", e))?
            .with_guessed_format()
            .map_err(|e| DatasetError::io(&path, "image", e))?
            .decode()
            .map_err(|e| DatasetError::Image {
                path: path.clone(),
                message: e.to_string(),
            })?;
        Ok(img.into_rgb8())
    }

    /// The scene class name of a frame: `scene/ID.txt`, else its line in `scenes.txt`.
    pub fn read_scene(&self, id: u32) -> Result<String> {
        let path = self
            .root
            .join("scene")
            .join(format!("{}.txt", frame_stem(id)));
        if path.is_file() {
            let text = read_text(&path, "scene label")?;
            let lines: Vec<_> = token_lines(&text).collect();
            return match lines.as_slice() {
                [] => Err(DatasetError::parse(
                    &path,
                    1,
                    None,
                    "empty scene label file",
                )),
                [(_, t)] if t.len() == 1 => Ok(t[0].to_string()),
                [(line, t)] => Err(DatasetError::parse(
                    &path,
                    *line,
                    None,
                    format!("expected one scene class name, found {} tokens", t.len()),
                )),
                [_, (line, _), ..] => Err(DatasetError::parse(
                    &path,
                    *line,
                    None,
                    "expected a single line with the scene class name",
                )),
            };
        }
        let all_path = self.root.join("scenes.txt");
        if !all_path.is_file() {
            return Err(DatasetError::Missing {
                path,
                what: "scene label (or scenes.txt)",
            });
        }
        let all = self
            .scenes_file
            .get_or_init(|| parse_scenes_file(&all_path).map_err(|e| e.to_string()));
        match all {
            Ok(map) => map.get(&id).cloned().ok_or_else(|| DatasetError::Layout {
                path: all_path,
                message: format!("no scene label for frame {}", frame_stem(id)),
            }),
            Err(message) => Err(DatasetError::Layout {
                path: all_path,
                message: message.clone(),
            }),
        }
    }

    /// garvey's extra facts about a frame (`meta/ID.txt`), `None` if the dataset has none.
    pub fn read_meta(&self, id: u32) -> Result<Option<FrameMeta>> {
        let path = self
            .root
            .join("meta")
            .join(format!("{}.txt", frame_stem(id)));
        if !path.is_file() {
            return Ok(None);
        }
        FrameMeta::parse(&read_text(&path, "frame meta")?, &path).map(Some)
    }

    /// Every part of a frame that is present: calib and labels are required, the rest
    /// is `None` where its file is missing.
    pub fn read_frame(&self, id: u32) -> Result<FrameRecord> {
        let scene_present = self
            .root
            .join("scene")
            .join(format!("{}.txt", frame_stem(id)))
            .is_file()
            || self.root.join("scenes.txt").is_file();
        Ok(FrameRecord {
            id,
            calib: self.read_calib(id)?,
            labels: self.read_labels(id)?,
            scene: if scene_present {
                Some(self.read_scene(id)?)
            } else {
                None
            },
            depth: if self.has_depth(id) {
                Some(self.read_depth(id)?)
            } else {
                None
            },
            image: if self.image_path(id).is_some() {
                Some(self.read_image(id)?)
            } else {
                None
            },
            meta: self.read_meta(id)?,
        })
    }
}

fn parse_scenes_file(path: &Path) -> Result<HashMap<u32, String>> {
    let text = read_text(path, "scene labels")?;
    token_lines(&text)
        .map(|(line, t)| {
            if t.len() != 2 {
                return Err(DatasetError::parse(
                    path,
                    line,
                    None,
                    format!("expected 'ID classname', found {} tokens", t.len()),
                ));
            }
            let id = t[0].parse::<u32>().map_err(|_| {
                DatasetError::parse(path, line, Some(1), format!("'{}' is not a frame id", t[0]))
            })?;
            Ok((id, t[1].to_string()))
        })
        .collect()
}

fn read_text(path: &Path, what: &'static str) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| DatasetError::io(path, what, e))
}
