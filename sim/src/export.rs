//! SUN RGB-D export (`garvey sim export`): generated buildings, robot viewpoints in their
//! rooms, rendered frames and their ground truth, written in the layout of
//! `garvey-dataset` (`calib/`, `depth/`, `image/`, `label_dimension/`, `scene/`, `meta/`,
//! `train.txt`/`val.txt`/`test.txt`, plus `dataset.toml` and `README.txt`).
//!
//! The work comes in *units*: one building (apartment or office floor) or, for balanced
//! scene-classifier data, one single furnished room. Unit `i` has seed `seed + i`, so a
//! user can look at any unit with `garvey sim render --seed`. Every room of a unit gives
//! up to `views_per_room` viewpoints; frame ids count up from 1 in unit order.
//!
//! Splits go by unit, never by frame: `mix64(unit_seed ^ SPLIT_SALT) % 10` puts 0–7 in
//! train, 8 in val and 9 in test, so no building appears in two splits (and a seed lands in
//! the same split in every export).
//!
//! Conventions of the written files (see `shared/DATA.md`): `K` and the 2D boxes use SUN
//! RGB-D's 1-based pixel coordinates, i.e. the pixel in array column `c` has its centre at
//! `u = c + 1`; a 2D box `xmin ymin w h` covers array columns `xmin - 1 .. xmin - 1 + w`.
//! Depth points are pixels back-projected exactly as the toolbox does it, so projecting a
//! point with `K` and `Rtilt` lands on the pixel it came from.
//!
//! Determinism: units are generated and frames rendered in parallel, but every random
//! number comes from the unit seed and the frame's index, and batch sizes do not depend on
//! the thread count, so an export is byte-identical for a seed whatever `--jobs` is.

use crate::camera::{RayScene, RenderSettings, RenderedFrame};
use crate::generate::{
    BuildingSpec, GenerateError, Viewpoint, generate, sample_viewpoints, try_generate_room,
};
use crate::ground_truth::{FrameTruth, TruthSettings, frame_truth_with};
use crate::world::SimWorld;
use garvey_core::ecs::{CameraIntrinsics, RoomId};
use garvey_core::frames::{CameraFrames, CameraMount};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{SceneClassId, Taxonomy};
use garvey_dataset::{
    Calib, DatasetError, DatasetWriter, DepthPoint, FrameMeta, FrameRecord, ImageEncoding,
    ObjectLabel, RgbImage, Split, Splits, WriterOptions,
};
use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Mixed into a unit seed to pick its split.
pub const SPLIT_SALT: u64 = 0x5EED_5971_7000_0001;

/// Which units an export is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExportUnits {
    /// Apartments only.
    Apartment,
    /// Office floors only.
    Office,
    /// Apartments and offices alternating (even units apartments, odd units offices):
    /// covers every scene class that buildings have.
    Mixed,
    /// Single furnished rooms, scene classes in turn (unit `i` is scene `i % classes`):
    /// balanced per class and cheap, for the scene classifier.
    Rooms,
}

impl ExportUnits {
    /// The name used on the command line and in `dataset.toml`.
    pub fn name(self) -> &'static str {
        match self {
            ExportUnits::Apartment => "apartment",
            ExportUnits::Office => "office",
            ExportUnits::Mixed => "mixed",
            ExportUnits::Rooms => "rooms",
        }
    }
}

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSpec {
    /// Number of frames to write.
    pub frames: usize,
    /// Seed of the first unit; unit `i` has seed `seed + i`.
    pub seed: u64,
    /// What units are made of.
    pub units: ExportUnits,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Valid depth points kept per frame, chosen at random; 0 keeps all.
    pub depth_points: usize,
    /// Write calib, labels, scene and meta only (no images, no depth); visibility then
    /// comes from a low-resolution instance mask, `label_mask_downscale` times smaller.
    pub labels_only: bool,
    /// Viewpoints sampled per room.
    pub views_per_room: usize,
    /// Resolution divisor of the labels-only instance mask (1 = full resolution).
    pub label_mask_downscale: u32,
    /// How images are stored.
    pub image: ImageEncoding,
    /// Sensor noise and lighting.
    pub render: RenderSettings,
    /// Objects with fewer mask pixels (at full resolution) are not labelled.
    pub min_pixels: u32,
    /// Replace an existing dataset in the output folder.
    pub overwrite: bool,
}

impl Default for ExportSpec {
    fn default() -> Self {
        Self {
            frames: 100,
            seed: 0,
            units: ExportUnits::Mixed,
            width: 640,
            height: 480,
            depth_points: 20_000,
            labels_only: false,
            views_per_room: 2,
            label_mask_downscale: 4,
            image: ImageEncoding::default(),
            render: RenderSettings::default(),
            min_pixels: TruthSettings::default().min_pixels,
            overwrite: false,
        }
    }
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Writing the dataset failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// The spec is unusable.
    #[error("export: {0}")]
    Invalid(String),
    /// Units kept failing to generate (1000 in a row gave no frame).
    #[error("1000 units in a row gave no frame; the first failure, unit seed {seed}: {source}")]
    Generate {
        /// The unit seed.
        seed: u64,
        /// What the generator said.
        #[source]
        source: GenerateError,
    },
}

/// What an export wrote; also written as `dataset.toml`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportSummary {
    /// Always `sunrgbd`.
    pub format: String,
    /// The garvey version that wrote it.
    pub garvey_version: String,
    /// Seed of the first unit.
    pub seed: u64,
    /// What units were made of.
    pub units: ExportUnits,
    /// Units generated (their seeds are `seed .. seed + units_generated`).
    pub units_generated: u64,
    /// Units whose generation failed and which were skipped, by seed.
    pub units_skipped: Vec<u64>,
    /// Frames written.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Whether images and depth were left out.
    pub labels_only: bool,
    /// Depth points kept per frame (0 = all valid points).
    pub depth_points: usize,
    /// Viewpoints sampled per room.
    pub views_per_room: usize,
    /// `jpg` or `png` (empty for labels-only).
    pub image_format: String,
    /// How splits were chosen.
    pub split_rule: String,
    /// Frames per split.
    pub split_frames: BTreeMap<String, usize>,
    /// Units per split.
    pub split_units: BTreeMap<String, usize>,
    /// Frames per scene class.
    pub scene_frames: BTreeMap<String, usize>,
    /// Labelled objects in all frames.
    pub labels: usize,
    /// Frames in which no object is visible (written with an empty label file).
    pub empty_frames: usize,
    /// Wall-clock time of the export, seconds.
    pub seconds: f64,
}

impl ExportSummary {
    /// Frames per second of wall-clock time.
    pub fn frames_per_s(&self) -> f64 {
        self.frames as f64 / self.seconds.max(1e-9)
    }
}

/// The split a unit goes to.
pub fn split_of_unit(unit_seed: u64) -> Split {
    match mix64(unit_seed ^ SPLIT_SALT) % 10 {
        0..=7 => Split::Train,
        8 => Split::Val,
        _ => Split::Test,
    }
}

/// One generated unit, ready to render.
struct Unit {
    seed: u64,
    kind: &'static str,
    world: SimWorld,
    scene: RayScene,
    views: Vec<(RoomId, Viewpoint)>,
}

/// One frame to produce.
struct Job {
    id: u32,
    unit: Arc<Unit>,
    view: usize,
}

/// What one written frame contributed to the summary.
struct FrameStats {
    split: Split,
    scene: String,
    labels: usize,
}

/// Exports `spec.frames` frames into `out`; `progress` is called once per written frame.
pub fn export_sunrgbd(
    spec: &ExportSpec,
    taxonomy: &Taxonomy,
    out: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<ExportSummary, ExportError> {
    check_spec(spec)?;
    let start = Instant::now();
    let writer = DatasetWriter::create_with(
        out,
        WriterOptions {
            image: spec.image,
            overwrite: spec.overwrite,
        },
    )?;
    let per_unit_guess = spec.views_per_room
        * if spec.units == ExportUnits::Rooms {
            1
        } else {
            6
        };
    let cap = if spec.units == ExportUnits::Rooms {
        256
    } else {
        16
    };
    let mut next_unit = 0u64;
    let mut next_id = 1u32;
    let mut skipped = Vec::new();
    let mut first_failure = None;
    let mut barren_units = 0u64;
    let mut splits = Splits::default();
    let mut units_per_split: BTreeMap<String, usize> = BTreeMap::new();
    let mut stats: Vec<FrameStats> = Vec::with_capacity(spec.frames);
    while stats.len() < spec.frames {
        let remaining = spec.frames - stats.len();
        // Independent of the thread count, so the unit sequence (and the output) is too.
        let batch = remaining.div_ceil(per_unit_guess.max(1)).clamp(1, cap) as u64;
        let built: Vec<(u64, Result<Unit, GenerateError>)> = (next_unit..next_unit + batch)
            .into_par_iter()
            .map(|i| {
                let seed = spec.seed.wrapping_add(i);
                (seed, build_unit(spec, taxonomy, i, seed))
            })
            .collect();
        next_unit += batch;
        let mut jobs = Vec::new();
        for (seed, unit) in built {
            match unit {
                Err(e) => {
                    tracing::warn!("unit seed {seed} skipped: {e}");
                    skipped.push(seed);
                    first_failure.get_or_insert((seed, e));
                }
                Ok(unit) => {
                    let unit = Arc::new(unit);
                    let take = unit.views.len().min(spec.frames - stats.len() - jobs.len());
                    if take > 0 {
                        *units_per_split
                            .entry(split_of_unit(unit.seed).name().to_string())
                            .or_default() += 1;
                    }
                    for view in 0..take {
                        jobs.push(Job {
                            id: next_id,
                            unit: unit.clone(),
                            view,
                        });
                        next_id += 1;
                    }
                }
            }
            if stats.len() + jobs.len() >= spec.frames {
                break;
            }
        }
        if jobs.is_empty() {
            barren_units += batch;
            if barren_units >= 1000 {
                return Err(match first_failure.take() {
                    Some((seed, source)) => ExportError::Generate { seed, source },
                    None => {
                        ExportError::Invalid("1000 units in a row gave no camera viewpoint".into())
                    }
                });
            }
        } else {
            barren_units = 0;
        }
        let written: Vec<Result<FrameStats, ExportError>> = jobs
            .par_iter()
            .map(|job| {
                let r = write_job(spec, taxonomy, &writer, job);
                progress();
                r
            })
            .collect();
        for (job, r) in jobs.iter().zip(written) {
            let s = r?;
            splits.get_mut(s.split).push(job.id);
            stats.push(s);
        }
    }
    writer.write_splits(&splits)?;
    let mut split_frames = BTreeMap::new();
    for s in Split::ALL {
        split_frames.insert(s.name().to_string(), splits.get(s).len());
    }
    let mut scene_frames: BTreeMap<String, usize> = BTreeMap::new();
    for s in &stats {
        *scene_frames.entry(s.scene.clone()).or_default() += 1;
    }
    let summary = ExportSummary {
        format: "sunrgbd".into(),
        garvey_version: env!("CARGO_PKG_VERSION").into(),
        seed: spec.seed,
        units: spec.units,
        units_generated: next_unit,
        units_skipped: skipped,
        frames: stats.len(),
        width: spec.width,
        height: spec.height,
        labels_only: spec.labels_only,
        depth_points: spec.depth_points,
        views_per_room: spec.views_per_room,
        image_format: if spec.labels_only {
            String::new()
        } else {
            spec.image.extension().into()
        },
        split_rule: format!(
            "by unit: mix64(unit_seed ^ {SPLIT_SALT:#x}) % 10 -> 0-7 train, 8 val, 9 test"
        ),
        split_frames,
        split_units: units_per_split,
        scene_frames,
        labels: stats.iter().map(|s| s.labels).sum(),
        empty_frames: stats.iter().filter(|s| s.labels == 0).count(),
        seconds: start.elapsed().as_secs_f64(),
    };
    let toml = toml::to_string(&summary)
        .map_err(|e| ExportError::Invalid(format!("dataset.toml: {e}")))?;
    writer.write_root_file(
        "dataset.toml",
        &format!(
            "# Written by `garvey sim export`; describes how this dataset was generated.\n{toml}"
        ),
    )?;
    writer.write_root_file("README.txt", &readme(&summary))?;
    Ok(summary)
}

fn check_spec(spec: &ExportSpec) -> Result<(), ExportError> {
    if spec.frames == 0 {
        return Err(ExportError::Invalid("--frames must be at least 1".into()));
    }
    if spec.frames > u32::MAX as usize - 1 {
        return Err(ExportError::Invalid(
            "--frames is too large for 32-bit frame ids".into(),
        ));
    }
    if spec.width < 8 || spec.height < 8 || spec.width > 8192 || spec.height > 8192 {
        return Err(ExportError::Invalid(format!(
            "image size {}x{} must be between 8x8 and 8192x8192",
            spec.width, spec.height
        )));
    }
    if spec.seed > i64::MAX as u64 / 2 {
        return Err(ExportError::Invalid(format!(
            "--seed {} is too large (at most {})",
            spec.seed,
            i64::MAX / 2
        )));
    }
    if spec.views_per_room == 0 {
        return Err(ExportError::Invalid(
            "views per room must be at least 1".into(),
        ));
    }
    if spec.label_mask_downscale == 0 {
        return Err(ExportError::Invalid(
            "label mask downscale must be at least 1".into(),
        ));
    }
    Ok(())
}

fn build_unit(
    spec: &ExportSpec,
    taxonomy: &Taxonomy,
    index: u64,
    seed: u64,
) -> Result<Unit, GenerateError> {
    let (kind, world) = match spec.units {
        ExportUnits::Rooms => {
            let scene = SceneClassId((index % taxonomy.num_scenes() as u64) as u16);
            ("room", room_unit(scene, seed, taxonomy)?)
        }
        units => {
            let kind = match units {
                ExportUnits::Apartment => BuildingKind::Apartment,
                ExportUnits::Office => BuildingKind::Office,
                _ if index.is_multiple_of(2) => BuildingKind::Apartment,
                _ => BuildingKind::Office,
            };
            let name = if kind == BuildingKind::Apartment {
                "apartment"
            } else {
                "office"
            };
            (name, generate(&BuildingSpec::new(kind, seed), taxonomy)?)
        }
    };
    let views = world
        .rooms
        .iter()
        .flat_map(|r| {
            sample_viewpoints(&world, r.id, spec.views_per_room, seed)
                .into_iter()
                .map(move |v| (r.id, v))
        })
        .collect();
    Ok(Unit {
        seed,
        kind,
        scene: RayScene::new(&world),
        world,
        views,
    })
}

/// Tries to lay out a single room this many times (sub-seeds) before skipping the unit.
const ROOM_ATTEMPTS: u64 = 16;

/// A single furnished room; unlike `generate_room` this never panics: after
/// [`ROOM_ATTEMPTS`] failed sub-seeds the unit is skipped (and reported) by the caller.
fn room_unit(
    scene: SceneClassId,
    seed: u64,
    taxonomy: &Taxonomy,
) -> Result<SimWorld, GenerateError> {
    let mut last = None;
    for k in 0..ROOM_ATTEMPTS {
        match try_generate_room(
            scene,
            seed.wrapping_add(k.wrapping_mul(0x5851_F42D_4C95_7F2D)),
            None,
            taxonomy,
        ) {
            Ok(w) => return Ok(w),
            Err(e) => last = Some(e),
        }
    }
    Err(last.expect("at least one attempt"))
}

/// Renders (or, labels-only, masks) one frame, converts its truth and writes it.
fn write_job(
    spec: &ExportSpec,
    taxonomy: &Taxonomy,
    writer: &DatasetWriter,
    job: &Job,
) -> Result<FrameStats, ExportError> {
    let unit = &job.unit;
    let (room, vp) = unit.views[job.view];
    let frames = CameraFrames::new(vp.pose, &CameraMount::default(), vp.pan_rad, vp.tilt_rad);
    let k = CameraIntrinsics::zed2_like(spec.width, spec.height);
    let frame_seed = mix64(unit.seed ^ mix64(job.view as u64 + 1));
    let calib = Calib::from_pinhole(frames.rtilt(), k.fx, k.fy, k.cx + 1.0, k.cy + 1.0);

    let (truth, scale, rendered) = if spec.labels_only {
        let f = mask_downscale(spec);
        let ks = CameraIntrinsics::zed2_like(spec.width / f, spec.height / f);
        let mask = RenderedFrame {
            width: ks.width,
            height: ks.height,
            rgb: Vec::new(),
            depth_m: Vec::new(),
            instance: unit.scene.instance_mask(&frames, &ks),
            class: Vec::new(),
        };
        let settings = TruthSettings {
            min_pixels: spec.min_pixels.div_ceil(f * f).max(1),
        };
        (
            frame_truth_with(&unit.world, &mask, &frames, &ks, &settings),
            f as f32,
            None,
        )
    } else {
        let r = unit.scene.render(&frames, &k, &spec.render, frame_seed);
        let settings = TruthSettings {
            min_pixels: spec.min_pixels,
        };
        (
            frame_truth_with(&unit.world, &r, &frames, &k, &settings),
            1.0,
            Some(r),
        )
    };
    let labels = labels_of(&truth, taxonomy, scale);
    let scene_room = truth.room.unwrap_or(room);
    let scene_id = unit
        .world
        .rooms
        .iter()
        .find(|r| r.id == scene_room)
        .map(|r| r.scene)
        .ok_or_else(|| {
            ExportError::Invalid(format!("unit seed {}: no room {}", unit.seed, scene_room.0))
        })?;
    let scene = taxonomy.scene_name(scene_id).to_string();
    let (image, depth) = match rendered {
        None => (None, None),
        Some(r) => {
            let depth = depth_points(&r, &calib, spec.depth_points, frame_seed);
            let image = RgbImage::from_raw(r.width, r.height, r.rgb).ok_or_else(|| {
                ExportError::Invalid("renderer returned a short RGB buffer".into())
            })?;
            (Some(image), Some(depth))
        }
    };
    let record = FrameRecord {
        id: job.id,
        calib,
        scene: Some(scene.clone()),
        depth,
        image,
        meta: Some(FrameMeta {
            building_seed: Some(unit.seed),
            building_kind: Some(unit.kind.to_string()),
            room: Some(u32::from(scene_room.0)),
            robot_pose: Some([vp.pose.x, vp.pose.y, vp.pose.yaw]),
            pan_tilt_rad: Some([vp.pan_rad, vp.tilt_rad]),
            label_visibility: truth.objects.iter().map(|o| o.visibility).collect(),
        }),
        labels,
    };
    writer.write_frame(&record)?;
    Ok(FrameStats {
        split: split_of_unit(unit.seed),
        scene,
        labels: record.labels.len(),
    })
}

/// The largest of the requested downscale, 2 and 1 that divides both image sides.
fn mask_downscale(spec: &ExportSpec) -> u32 {
    [spec.label_mask_downscale, 2, 1]
        .into_iter()
        .find(|f| {
            *f >= 1
                && spec.width.is_multiple_of(*f)
                && spec.height.is_multiple_of(*f)
                && spec.width / f >= 8
                && spec.height / f >= 8
        })
        .unwrap_or(1)
}

/// Labels in the layout's conventions from truth computed at `1 / scale` resolution.
pub fn labels_of(truth: &FrameTruth, taxonomy: &Taxonomy, scale: f32) -> Vec<ObjectLabel> {
    truth
        .objects
        .iter()
        .map(|o| {
            // Truth boxes are pixel edges (x1 y1 x2 y2, 0-based); the layout's are 1-based
            // xmin ymin plus width and height.
            let [x1, y1, x2, y2] = o.bbox_2d.map(|v| v * scale);
            ObjectLabel::from_oriented_box(
                taxonomy.object_name(o.class),
                [x1 + 1.0, y1 + 1.0, x2 - x1, y2 - y1],
                &o.box_upright_depth,
            )
        })
        .collect()
}

/// Valid depth pixels back-projected to upright depth coordinates with their colour; a
/// random subset of `keep` points (in pixel order) when `keep` is not 0.
pub fn depth_points(r: &RenderedFrame, calib: &Calib, keep: usize, seed: u64) -> Vec<DepthPoint> {
    let w = r.width as usize;
    let valid: Vec<usize> = (0..r.depth_m.len())
        .filter(|&i| r.depth_m[i].is_finite() && r.depth_m[i] > 0.0)
        .collect();
    let chosen: Vec<usize> = if keep == 0 || valid.len() <= keep {
        valid
    } else {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xDE97_4000_0000_0000);
        let mut idx: Vec<usize> = rand::seq::index::sample(&mut rng, valid.len(), keep).into_vec();
        idx.sort_unstable();
        idx.into_iter().map(|i| valid[i]).collect()
    };
    chosen
        .into_iter()
        .map(|i| {
            let (col, row) = (i % w, i / w);
            let px = &r.rgb[i * 3..i * 3 + 3];
            DepthPoint {
                position: calib.back_project(col as f32 + 1.0, row as f32 + 1.0, r.depth_m[i]),
                rgb: Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0,
            }
        })
        .collect()
}

fn readme(s: &ExportSummary) -> String {
    let scenes: Vec<String> = s
        .scene_frames
        .iter()
        .map(|(k, v)| format!("  {k}: {v}"))
        .collect();
    format!(
        "Simulated SUN RGB-D-layout dataset written by `garvey sim export` (garvey {version}).\n\
         \n\
         Units: {units} (unit i has seed {seed} + i; {n_units} generated, {n_skipped} skipped)\n\
         Frames: {frames} ({w}x{h}{content}), {labels} labelled objects, {empty} frames without objects\n\
         Splits (by unit, never sharing a building): train {train}, val {val}, test {test} frames\n\
         \n\
         Layout (one frame id = %06d, counting from 000001):\n\
         - calib/ID.txt: Rtilt, then K, each 9 numbers column-major. K uses 1-based pixels.\n\
         - label_dimension/ID.txt: classname xmin ymin w2d h2d cx cy cz c1 c2 c3 ox oy;\n\
           2D box 1-based (array columns xmin-1 .. xmin-1+w2d), centre in upright depth\n\
           (x right, y forward, z up), c1 c2 c3 = half width, half length, half height,\n\
           length along (ox, oy), heading = -atan2(oy, ox).\n\
         - depth/ID.txt: x y z r g b, upright depth, rgb 0..1 (absent with --labels-only).\n\
         - image/ID.{ext}: RGB8 (absent with --labels-only).\n\
         - scene/ID.txt: the scene class of the room the camera is in.\n\
         - meta/ID.txt: garvey's extras: building seed and kind, room, robot pose, pan/tilt,\n\
           and the visible fraction of each label (same order as the label file).\n\
         - train.txt, val.txt, test.txt: frame ids.\n\
         - dataset.toml: these figures in machine-readable form.\n\
         \n\
         Frames per scene class:\n{scenes}\n",
        version = s.garvey_version,
        units = s.units.name(),
        seed = s.seed,
        n_units = s.units_generated,
        n_skipped = s.units_skipped.len(),
        frames = s.frames,
        w = s.width,
        h = s.height,
        content = if s.labels_only {
            ", labels only".to_string()
        } else if s.depth_points == 0 {
            ", all valid depth points".to_string()
        } else {
            format!(", up to {} depth points per frame", s.depth_points)
        },
        labels = s.labels,
        empty = s.empty_frames,
        train = s.split_frames.get("train").copied().unwrap_or(0),
        val = s.split_frames.get("val").copied().unwrap_or(0),
        test = s.split_frames.get("test").copied().unwrap_or(0),
        ext = if s.image_format.is_empty() {
            "jpg"
        } else {
            &s.image_format
        },
        scenes = scenes.join("\n"),
    )
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::frames::Pose2;
    use garvey_dataset::DatasetReader;
    use std::collections::{BTreeSet, HashMap};

    fn small(units: ExportUnits, frames: usize, labels_only: bool) -> ExportSpec {
        ExportSpec {
            frames,
            seed: 40,
            units,
            width: 96,
            height: 72,
            depth_points: 300,
            labels_only,
            image: ImageEncoding::Png,
            ..ExportSpec::default()
        }
    }

    fn run(spec: &ExportSpec, dir: &Path, threads: usize) -> ExportSummary {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| export_sunrgbd(spec, &Taxonomy::embedded(), dir, &|| {}).unwrap())
    }

    /// Every file below `dir` with its bytes; `dataset.toml` without its timing line.
    fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                    continue;
                }
                let mut bytes = std::fs::read(&p).unwrap();
                if p.ends_with("dataset.toml") || p.ends_with("README.txt") {
                    let text = String::from_utf8(bytes).unwrap();
                    bytes = text
                        .lines()
                        .filter(|l| !l.starts_with("seconds"))
                        .collect::<Vec<_>>()
                        .join("\n")
                        .into_bytes();
                }
                out.insert(p.strip_prefix(dir).unwrap().display().to_string(), bytes);
            }
        }
        out
    }

    #[test]
    fn export_is_identical_for_any_thread_count() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let spec = small(ExportUnits::Rooms, 5, false);
        let sa = run(&spec, a.path(), 1);
        let sb = run(&spec, b.path(), 2);
        assert_eq!(sa.frames, 5);
        assert_eq!(sa.labels, sb.labels);
        let (ta, tb) = (tree(a.path()), tree(b.path()));
        assert!(
            ta.contains_key("image/000001.png") && ta.contains_key("depth/000005.txt"),
            "{:?}",
            ta.keys()
        );
        assert_eq!(ta, tb);
    }

    #[test]
    fn written_frames_agree_with_the_world() {
        let dir = tempfile::tempdir().unwrap();
        let spec = small(ExportUnits::Rooms, 6, false);
        let taxonomy = Taxonomy::embedded();
        let summary = run(&spec, dir.path(), 2);
        let r = DatasetReader::open(dir.path()).unwrap();
        let mut worlds: HashMap<u64, SimWorld> = HashMap::new();
        let mut labelled = 0;
        for id in r.all_ids().unwrap() {
            let f = r.read_frame(id).unwrap();
            let meta = f.meta.as_ref().unwrap();
            let seed = meta.building_seed.unwrap();
            // Rooms mode: unit i = seed 40 + i is scene class i.
            let scene = SceneClassId(((seed - 40) % taxonomy.num_scenes() as u64) as u16);
            let world = worlds
                .entry(seed)
                .or_insert_with(|| room_unit(scene, seed, &taxonomy).unwrap());
            assert_eq!(f.scene.as_deref(), Some(taxonomy.scene_name(scene)));
            let [x, y, yaw] = meta.robot_pose.unwrap();
            let [pan, tilt] = meta.pan_tilt_rad.unwrap();
            let frames =
                CameraFrames::new(Pose2::new(x, y, yaw), &CameraMount::default(), pan, tilt);
            let up = frames.map_from_upright_depth();
            // Each label's 3D box, taken back to the map, is one of the world's objects.
            for l in &f.labels {
                let b = l.to_oriented_box().transformed(&up);
                let o = world
                    .objects
                    .iter()
                    .find(|o| o.bbox.center.distance(b.center) < 1e-3)
                    .unwrap_or_else(|| panic!("frame {id}: no object at {}", b.center));
                assert_eq!(taxonomy.object_name(o.class), l.classname);
                assert!(
                    (o.bbox.iou(&b) - 1.0).abs() < 1e-3,
                    "{:?} vs {:?}",
                    o.bbox,
                    b
                );
                assert!(
                    l.bbox_2d[0] >= 1.0 && l.bbox_2d[0] + l.bbox_2d[2] <= spec.width as f32 + 1.0
                );
                labelled += 1;
            }
            assert_eq!(meta.label_visibility.len(), f.labels.len());
            // Depth points project back onto the (1-based) pixel centres they came from.
            let depth = f.depth.as_ref().unwrap();
            assert!(depth.len() <= 300 && !depth.is_empty());
            for p in depth.iter().step_by(17) {
                let (uv, d) = f.calib.project_upright_depth(p.position);
                assert!(d > 0.0);
                assert!(
                    (uv.x - uv.x.round()).abs() < 2e-2 && (uv.y - uv.y.round()).abs() < 2e-2,
                    "{uv}"
                );
                let (w, h) = (spec.width as f32, spec.height as f32);
                assert!(
                    uv.x > 0.98 && uv.x < w + 0.02 && uv.y > 0.98 && uv.y < h + 0.02,
                    "{uv}"
                );
                // ... and are where the world is: the point is in the map where the camera saw it.
                assert!(up.transform_point(p.position).z > -0.05);
            }
            assert_eq!(f.image.as_ref().unwrap().dimensions(), (96, 72));
        }
        assert!(labelled > 5, "{labelled}");
        assert_eq!(summary.labels, labelled);
    }

    #[test]
    fn labels_only_writes_no_images_and_matches_full_labels() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let mut full = small(ExportUnits::Rooms, 4, false);
        full.width = 160;
        full.height = 120;
        let mut lo = full.clone();
        lo.labels_only = true;
        run(&full, a.path(), 2);
        run(&lo, b.path(), 2);
        assert!(!b.path().join("image").exists() && !b.path().join("depth").exists());
        let (ra, rb) = (
            DatasetReader::open(a.path()).unwrap(),
            DatasetReader::open(b.path()).unwrap(),
        );
        assert_eq!(ra.all_ids().unwrap(), rb.all_ids().unwrap());
        let (mut same, mut total) = (0, 0);
        for id in ra.all_ids().unwrap() {
            assert_eq!(ra.read_calib(id).unwrap(), rb.read_calib(id).unwrap());
            assert_eq!(ra.read_scene(id).unwrap(), rb.read_scene(id).unwrap());
            let names = |r: &DatasetReader| -> BTreeSet<String> {
                r.read_labels(id)
                    .unwrap()
                    .iter()
                    .map(|l| format!("{}@{}", l.classname, l.centroid))
                    .collect()
            };
            let (na, nb) = (names(&ra), names(&rb));
            same += na.intersection(&nb).count();
            total += na.union(&nb).count();
        }
        // The low-resolution mask misses or adds only the smallest objects.
        assert!(
            total > 0 && same as f32 >= 0.7 * total as f32,
            "{same}/{total}"
        );
    }

    #[test]
    fn buildings_never_share_a_split() {
        let dir = tempfile::tempdir().unwrap();
        let mut spec = small(ExportUnits::Mixed, 40, true);
        spec.views_per_room = 1;
        let s = run(&spec, dir.path(), 2);
        assert_eq!(s.frames, 40);
        let r = DatasetReader::open(dir.path()).unwrap();
        let mut split_of_seed: HashMap<u64, Split> = HashMap::new();
        let mut n = 0;
        for split in Split::ALL {
            for id in r.ids(split).unwrap() {
                let seed = r.read_meta(id).unwrap().unwrap().building_seed.unwrap();
                assert_eq!(
                    *split_of_seed.entry(seed).or_insert(split),
                    split,
                    "seed {seed}"
                );
                assert_eq!(split_of_unit(seed), split);
                n += 1;
            }
        }
        assert_eq!(n, 40);
        assert!(
            split_of_seed.len() >= 4,
            "several buildings: {}",
            split_of_seed.len()
        );
        let toml = std::fs::read_to_string(dir.path().join("dataset.toml")).unwrap();
        assert!(
            toml.contains("frames = 40") && toml.contains("units = \"mixed\""),
            "{toml}"
        );
        // Splits overall are roughly 80/10/10 by unit.
        let train = (0..1000u64)
            .filter(|s| split_of_unit(*s) == Split::Train)
            .count();
        assert!((740..860).contains(&train), "{train}");
    }

    #[test]
    fn bad_specs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let t = Taxonomy::embedded();
        let e = export_sunrgbd(
            &ExportSpec {
                frames: 0,
                ..ExportSpec::default()
            },
            &t,
            dir.path(),
            &|| {},
        )
        .unwrap_err();
        assert!(e.to_string().contains("--frames"), "{e}");
        let e = export_sunrgbd(
            &ExportSpec {
                width: 2,
                ..ExportSpec::default()
            },
            &t,
            dir.path(),
            &|| {},
        )
        .unwrap_err();
        assert!(e.to_string().contains("image size"), "{e}");
    }
}
