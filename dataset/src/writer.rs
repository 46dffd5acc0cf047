//! Writes frames into a SUN RGB-D-layout folder. `write_frame` takes `&self` and touches
//! only that frame's files, so many threads may write frames at once.

use crate::error::{DatasetError, Result};
use crate::frame::{FrameRecord, Split, Splits, frame_stem};
use crate::label::labels_to_text;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The sub-folders the layout (plus garvey's `meta/`) consists of.
pub const LAYOUT_DIRS: [&str; 6] = [
    "calib",
    "depth",
    "image",
    "label_dimension",
    "scene",
    "meta",
];

/// How images are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageEncoding {
    /// `image/ID.jpg`, as SUN RGB-D ships; lossy.
    Jpeg {
        /// JPEG quality, 1..=100.
        quality: u8,
    },
    /// `image/ID.png`: lossless, the round trip is exact; about 10x larger.
    Png,
}

impl Default for ImageEncoding {
    fn default() -> Self {
        ImageEncoding::Jpeg { quality: 95 }
    }
}

impl ImageEncoding {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageEncoding::Jpeg { .. } => "jpg",
            ImageEncoding::Png => "png",
        }
    }
}

/// Writer settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriterOptions {
    /// How images are stored.
    pub image: ImageEncoding,
    /// Replace an existing dataset in the folder: its layout folders and split files are
    /// deleted first (nothing else in the folder is touched). Without it an existing
    /// dataset is refused, so that stale frames of an earlier export never mix in.
    pub overwrite: bool,
}

/// Writes one dataset folder.
#[derive(Debug, Clone)]
pub struct DatasetWriter {
    root: PathBuf,
    options: WriterOptions,
}

impl DatasetWriter {
    /// Creates (or, with `options.overwrite`, empties) a dataset folder.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self> {
        Self::create_with(dir, WriterOptions::default())
    }

    /// [`DatasetWriter::create`] with settings.
    pub fn create_with(dir: impl AsRef<Path>, options: WriterOptions) -> Result<Self> {
        let root = dir.as_ref().to_path_buf();
        let existing: Vec<PathBuf> = LAYOUT_DIRS
            .iter()
            .map(|d| root.join(d))
            .chain(
                Split::ALL
                    .iter()
                    .map(|s| root.join(format!("{}.txt", s.name()))),
            )
            .filter(|p| p.exists())
            .collect();
        if !existing.is_empty() {
            if !options.overwrite {
                return Err(DatasetError::Layout {
                    path: root,
                    message: format!(
                        "already holds a dataset ({}); choose another folder or overwrite it",
                        existing[0].display()
                    ),
                });
            }
            for p in existing {
                let r = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
                r.map_err(|e| DatasetError::Io { path: p, source: e })?;
            }
        }
        std::fs::create_dir_all(&root).map_err(|e| DatasetError::Io {
            path: root.clone(),
            source: e,
        })?;
        for d in ["calib", "label_dimension", "scene"] {
            mkdir(&root.join(d))?;
        }
        Ok(Self { root, options })
    }

    /// The dataset folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The writer's settings.
    pub fn options(&self) -> WriterOptions {
        self.options
    }

    /// Writes every present part of one frame.
    pub fn write_frame(&self, frame: &FrameRecord) -> Result<()> {
        let id = frame.id;
        let stem = frame_stem(id);
        let invalid = |message: String| DatasetError::InvalidRecord { id, message };
        if let Some(p) = frame.labels.iter().find_map(|l| l.problem()) {
            return Err(invalid(p));
        }
        let c = &frame.calib;
        if !(c.rtilt.is_finite() && c.k.is_finite()) || c.fx() <= 0.0 || c.fy() <= 0.0 {
            return Err(invalid(
                "calibration must be finite with positive focal lengths".into(),
            ));
        }
        if let Some(s) = &frame.scene
            && (s.is_empty() || s.contains(char::is_whitespace))
        {
            return Err(invalid(format!("scene class '{s}' must be one word")));
        }
        if let Some(d) = &frame.depth
            && d.iter()
                .any(|p| !p.position.is_finite() || !p.rgb.is_finite())
        {
            return Err(invalid(
                "depth points must be finite (drop invalid ones)".into(),
            ));
        }
        if let Some(m) = &frame.meta {
            if !m.label_visibility.is_empty() && m.label_visibility.len() != frame.labels.len() {
                return Err(invalid(format!(
                    "{} visibility values for {} labels",
                    m.label_visibility.len(),
                    frame.labels.len()
                )));
            }
            if m.building_kind
                .as_deref()
                .is_some_and(|k| k.contains(char::is_whitespace))
            {
                return Err(invalid("building kind must be one word".into()));
            }
        }

        write_text(
            &self.root.join("calib").join(format!("{stem}.txt")),
            &c.to_text(),
        )?;
        write_text(
            &self
                .root
                .join("label_dimension")
                .join(format!("{stem}.txt")),
            &labels_to_text(&frame.labels),
        )?;
        if let Some(s) = &frame.scene {
            write_text(
                &self.root.join("scene").join(format!("{stem}.txt")),
                &format!("{s}\n"),
            )?;
        }
        if let Some(d) = &frame.depth {
            let dir = self.root.join("depth");
            mkdir(&dir)?;
            write_text(
                &dir.join(format!("{stem}.txt")),
                &crate::depth::depth_to_text(d),
            )?;
        }
        if let Some(m) = &frame.meta {
            let dir = self.root.join("meta");
            mkdir(&dir)?;
            write_text(&dir.join(format!("{stem}.txt")), &m.to_text())?;
        }
        if let Some(img) = &frame.image {
            let dir = self.root.join("image");
            mkdir(&dir)?;
            let path = dir.join(format!("{stem}.{}", self.options.image.extension()));
            write_image(&path, img, self.options.image)?;
        }
        Ok(())
    }

    /// Writes `train.txt`, `val.txt` and `test.txt`, one `%06d` id per line.
    pub fn write_splits(&self, splits: &Splits) -> Result<()> {
        for s in Split::ALL {
            let mut text = String::new();
            for id in splits.get(s) {
                text.push_str(&frame_stem(*id));
                text.push('\n');
            }
            write_text(&self.root.join(format!("{}.txt", s.name())), &text)?;
        }
        Ok(())
    }

    /// Writes a free-form file at the dataset root (a README, a generation manifest).
    pub fn write_root_file(&self, name: &str, text: &str) -> Result<()> {
        write_text(&self.root.join(name), text)
    }
}

fn mkdir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| DatasetError::Io {
        path: dir.into(),
        source: e,
    })
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| DatasetError::Io {
        path: path.into(),
        source: e,
    })
}

fn write_image(path: &Path, img: &image::RgbImage, encoding: ImageEncoding) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| DatasetError::Io {
        path: path.into(),
        source: e,
    })?;
    let mut out = std::io::BufWriter::new(file);
    let encoded = match encoding {
        ImageEncoding::Jpeg { quality } => {
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100))
                .encode_image(img)
        }
        ImageEncoding::Png => img.write_to(&mut out, image::ImageFormat::Png),
    };
    encoded.map_err(|e| DatasetError::Image {
        path: path.into(),
        message: e.to_string(),
    })?;
    out.flush().map_err(|e| DatasetError::Io {
        path: path.into(),
        source: e,
    })
}
