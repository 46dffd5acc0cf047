//! Close looks for the target detector (`garvey sim export-targets`): generated buildings,
//! the chair standing 0.6-3 m from a support surface with the pan-tilt aimed at it, the
//! frame rendered at the camera's native size, and the visible pixels of every target,
//! every clutter object (the distractors: books, boxes, bottles, ... lying on surfaces)
//! and every support surface written as boxes.
//!
//! Layout of `DIR`: `frames/NNNNNN.png` (RGB8), `labels.jsonl` (one [`LookLabels`] per
//! frame, in frame order) and `dataset.json` ([`TargetExportSummary`]). Units are whole
//! buildings (apartments on even units, office floors on odd ones), split by unit seed as
//! [`crate::export::split_of_unit`] splits, so no building is in two splits. Looks at each
//! target, then looks at surfaces with no target on them (negatives).

use crate::camera::{RayScene, RenderSettings};
use crate::export::{ExportError, split_of_unit};
use crate::generate::{BuildingSpec, generate, sample_looks_at};
use crate::ground_truth::{TruthSettings, frame_truth_with};
use crate::world::SimWorld;
use garvey_core::ecs::CameraIntrinsics;
use garvey_core::frames::{CameraFrames, CameraMount};
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use glam::Vec3;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// What to export.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetExportSpec {
    /// Seed of the first unit; unit `i` has seed `first_seed + i`.
    pub first_seed: u64,
    /// Buildings to generate.
    pub units: u64,
    /// Looks at each target.
    pub looks_per_target: usize,
    /// Looks at surfaces with no target, per building.
    pub negative_looks: usize,
    /// Image size, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Distance from the camera to the looked-at spot, metres.
    pub distance_m: (f32, f32),
    /// How far the aim may miss the spot, radians (so it is not always mid-image).
    pub aim_jitter_rad: f32,
    /// Scatter look-alikes (coins, pens, dark cases, small boxes, bottle caps) on the
    /// support surfaces: what a detector that fires on every small dark thing gets wrong.
    pub lookalikes: bool,
    /// Replace an existing export.
    pub overwrite: bool,
}

impl Default for TargetExportSpec {
    fn default() -> Self {
        Self {
            first_seed: 300_000,
            units: 100,
            looks_per_target: 4,
            negative_looks: 6,
            width: 640,
            height: 480,
            distance_m: (0.6, 3.0),
            aim_jitter_rad: 0.3,
            lookalikes: true,
            overwrite: false,
        }
    }
}

/// One labelled object in a frame: its visible pixels' box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelledObject {
    /// Class name.
    pub class: String,
    /// x1 y1 x2 y2 in pixel-edge coordinates (x2 - x1 is the width).
    pub bbox: [f32; 4],
    /// Visible pixels.
    pub pixels: u32,
    /// Visible over unoccluded pixels, 0..1.
    pub visibility: f32,
    /// From the camera to the box centre, metres.
    pub distance_m: f32,
    /// Whether the object's top is below the camera (a surface above it hides its top).
    pub below_camera: bool,
}

/// One frame's labels (a line of `labels.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LookLabels {
    /// `frames/NNNNNN.png`, relative to the export.
    pub frame: String,
    /// train, val or test.
    pub split: String,
    /// The building's seed.
    pub seed: u64,
    /// apartment or office.
    pub building: String,
    /// Image size.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The search targets in view.
    pub targets: Vec<LabelledObject>,
    /// Clutter on surfaces in view: what a target detector must not fire on.
    pub distractors: Vec<LabelledObject>,
    /// Support surfaces in view (what a crop rule would cut around).
    pub surfaces: Vec<LabelledObject>,
}

/// What an export wrote (`dataset.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetExportSummary {
    /// The target classes, in taxonomy order.
    pub classes: Vec<String>,
    /// Image size.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The spec it was made with.
    pub spec: TargetExportSpec,
    /// Frames written.
    pub frames: usize,
    /// Frames per split.
    pub frames_per_split: std::collections::BTreeMap<String, usize>,
    /// Target boxes labelled.
    pub targets: usize,
    /// Unit seeds the generator refused.
    pub skipped_seeds: Vec<u64>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Writes the export into `out` (made if missing; refused if it holds an export and
/// `overwrite` is off). `progress` is called once per finished building.
pub fn export_targets(
    spec: &TargetExportSpec,
    taxonomy: &Taxonomy,
    out: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<TargetExportSummary, ExportError> {
    check_spec(spec)?;
    let started = Instant::now();
    let labels_path = out.join("labels.jsonl");
    if labels_path.exists() && !spec.overwrite {
        return Err(ExportError::Invalid(format!(
            "{} already holds an export (labels.jsonl); pass --overwrite to replace it",
            out.display()
        )));
    }
    let frames_dir = out.join("frames");
    std::fs::create_dir_all(&frames_dir).map_err(|e| io_error(&frames_dir, e))?;
    let mut labels_file = std::io::BufWriter::new(
        std::fs::File::create(&labels_path).map_err(|e| io_error(&labels_path, e))?,
    );
    let mut summary = TargetExportSummary {
        classes: taxonomy
            .objects_of_kind(ObjectKind::Target)
            .map(|c| taxonomy.object_name(c).to_string())
            .collect(),
        width: spec.width,
        height: spec.height,
        spec: spec.clone(),
        frames: 0,
        frames_per_split: Default::default(),
        targets: 0,
        skipped_seeds: Vec::new(),
        seconds: 0.0,
    };
    // Buildings in fixed batches, so the output does not depend on the thread count.
    let mut next_frame = 1usize;
    for batch_start in (0..spec.units).step_by(8) {
        let batch: Vec<(u64, Option<Vec<RenderedLook>>)> = (batch_start
            ..(batch_start + 8).min(spec.units))
            .into_par_iter()
            .map(|i| {
                let seed = spec.first_seed.wrapping_add(i);
                let looks = render_unit(spec, taxonomy, i, seed);
                progress();
                (seed, looks)
            })
            .collect();
        for (seed, looks) in batch {
            let Some(looks) = looks else {
                summary.skipped_seeds.push(seed);
                continue;
            };
            for (mut label, rgb) in looks {
                label.frame = format!("frames/{next_frame:06}.png");
                next_frame += 1;
                let path = out.join(&label.frame);
                image::save_buffer(&path, &rgb, spec.width, spec.height, image::ColorType::Rgb8)
                    .map_err(|e| {
                        ExportError::Invalid(format!("writing {}: {e}", path.display()))
                    })?;
                summary.frames += 1;
                summary.targets += label.targets.len();
                *summary
                    .frames_per_split
                    .entry(label.split.clone())
                    .or_default() += 1;
                let line = serde_json::to_string(&label).expect("labels serialise");
                writeln!(labels_file, "{line}").map_err(|e| io_error(&labels_path, e))?;
            }
        }
    }
    labels_file.flush().map_err(|e| io_error(&labels_path, e))?;
    summary.seconds = started.elapsed().as_secs_f64();
    let meta = out.join("dataset.json");
    std::fs::write(
        &meta,
        serde_json::to_string_pretty(&summary).expect("summary serialises"),
    )
    .map_err(|e| io_error(&meta, e))?;
    Ok(summary)
}

fn io_error(path: &Path, e: std::io::Error) -> ExportError {
    ExportError::Invalid(format!("{}: {e}", path.display()))
}

fn check_spec(spec: &TargetExportSpec) -> Result<(), ExportError> {
    let (lo, hi) = spec.distance_m;
    if spec.width < 32 || spec.height < 32 || spec.width > 4096 || spec.height > 4096 {
        return Err(ExportError::Invalid(format!(
            "image size {}x{}: each side must be 32..=4096 pixels",
            spec.width, spec.height
        )));
    }
    if !(lo.is_finite() && hi.is_finite() && 0.3 <= lo && lo < hi) {
        return Err(ExportError::Invalid(format!(
            "distance range {lo}..{hi} m: need 0.3 <= min < max"
        )));
    }
    if spec.units == 0 || spec.looks_per_target + spec.negative_looks == 0 {
        return Err(ExportError::Invalid(
            "nothing to export: no buildings or no looks".into(),
        ));
    }
    Ok(())
}

/// A look's labels and its RGB8 pixels.
type RenderedLook = (LookLabels, Vec<u8>);

/// Every look of one building, rendered and labelled (frame names are filled in later);
/// `None` when the generator refuses the seed.
fn render_unit(
    spec: &TargetExportSpec,
    taxonomy: &Taxonomy,
    index: u64,
    seed: u64,
) -> Option<Vec<RenderedLook>> {
    let kind = if index.is_multiple_of(2) {
        BuildingKind::Apartment
    } else {
        BuildingKind::Office
    };
    let mut world = match generate(&BuildingSpec::new(kind, seed), taxonomy) {
        Ok(w) => w,
        Err(e) => {
            tracing::warn!("unit seed {seed} skipped: {e}");
            return None;
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7A26_E7D0);
    if spec.lookalikes {
        scatter_lookalikes(&mut world, &mut rng);
    }
    let scene = RayScene::new(&world);
    let k = CameraIntrinsics::zed2_like(spec.width, spec.height);
    let settings = RenderSettings::default();
    let split = split_of_unit(seed).name().to_string();
    let building = match kind {
        BuildingKind::Apartment => "apartment",
        BuildingKind::Office => "office",
    };
    let mut out = Vec::new();
    for (spot, room, n) in look_spots(&world, taxonomy, spec, &mut rng) {
        let views = sample_looks_at(
            &world,
            room,
            spot,
            n,
            spec.distance_m,
            spec.aim_jitter_rad,
            rng.random::<u64>(),
        );
        for v in views {
            let frames = CameraFrames::new(v.pose, &CameraMount::default(), v.pan_rad, v.tilt_rad);
            let frame = scene.render(&frames, &k, &settings, rng.random::<u64>());
            // Every visible pixel is labelled: a target of 4-9 pixels left out of the
            // labels would count as a false positive wherever a detector finds it.
            let truth = frame_truth_with(
                &world,
                &frame,
                &frames,
                &k,
                &TruthSettings { min_pixels: 1 },
            );
            let camera_z = frames.map_from_optical().translation;
            let mut label = LookLabels {
                frame: String::new(),
                split: split.clone(),
                seed,
                building: building.to_string(),
                width: spec.width,
                height: spec.height,
                targets: Vec::new(),
                distractors: Vec::new(),
                surfaces: Vec::new(),
            };
            for o in &truth.objects {
                let object = &world.objects[o.id.0 as usize];
                let top = object.bbox.center.z + object.bbox.half_extents.z;
                let labelled = LabelledObject {
                    class: taxonomy.object_name(o.class).to_string(),
                    bbox: o.bbox_2d,
                    pixels: o.pixels,
                    visibility: o.visibility,
                    distance_m: (object.bbox.center - camera_z).length(),
                    below_camera: top < camera_z.z,
                };
                if taxonomy.object(o.class).kind == ObjectKind::Target {
                    label.targets.push(labelled);
                } else if object.on.is_some() {
                    label.distractors.push(labelled);
                } else if object.support_top_m.is_some() {
                    label.surfaces.push(labelled);
                }
            }
            out.push((label, frame.rgb));
        }
    }
    Some(out)
}

/// Where to look: (spot, its room, looks) for each target, then spots on surfaces with no
/// target on them.
fn look_spots(
    world: &SimWorld,
    taxonomy: &Taxonomy,
    spec: &TargetExportSpec,
    rng: &mut ChaCha8Rng,
) -> Vec<(Vec3, garvey_core::ecs::RoomId, usize)> {
    let is_target = |c| taxonomy.object(c).kind == ObjectKind::Target;
    let mut spots: Vec<_> = world
        .objects
        .iter()
        .filter(|o| is_target(o.class))
        .map(|o| (o.bbox.center, o.room, spec.looks_per_target))
        .collect();
    let holds_target = |id| {
        world
            .objects
            .iter()
            .any(|o| o.on == Some(id) && is_target(o.class))
    };
    let mut empty: Vec<_> = world
        .objects
        .iter()
        .filter(|o| o.support_top_m.is_some() && !holds_target(o.id))
        .collect();
    empty.shuffle(rng);
    for o in empty.into_iter().take(spec.negative_looks) {
        let top = o.support_top_m.unwrap_or(o.bbox.center.z);
        spots.push((o.bbox.center.truncate().extend(top), o.room, 1));
    }
    spots
}

/// Adds small look-alike parts to most support surfaces' tops. They become parts of the
/// surface itself, so they render (and count as the surface in the instance map) but
/// are no new objects: the building's objects and their boxes stay as generated.
pub fn scatter_lookalikes(world: &mut SimWorld, rng: &mut ChaCha8Rng) {
    for object in &mut world.objects {
        let Some(top) = object.support_top_m else {
            continue;
        };
        if rng.random::<f32>() > 0.7 {
            continue;
        }
        let b = object.bbox;
        for _ in 0..rng.random_range(1..5) {
            let local = glam::Vec2::new(
                (rng.random::<f32>() - 0.5) * 1.6 * b.half_extents.x,
                (rng.random::<f32>() - 0.5) * 1.6 * b.half_extents.y,
            );
            let xy = b.center.truncate() + glam::Vec2::from_angle(b.yaw).rotate(local);
            let yaw = rng.random::<f32>() * std::f32::consts::TAU;
            let (shape, height) = lookalike_shape(rng);
            let pose = garvey_core::frames::RigidTransform::from_yaw_translation(
                yaw,
                xy.extend(top + height * 0.5),
            );
            object.parts.push(crate::world::Part {
                shape,
                pose,
                material: lookalike_material(rng),
            });
        }
    }
}

fn lookalike_shape(rng: &mut ChaCha8Rng) -> (crate::world::PartShape, f32) {
    use crate::world::PartShape;
    let u = |rng: &mut ChaCha8Rng, lo: f32, hi: f32| lo + (hi - lo) * rng.random::<f32>();
    match rng.random_range(0..5) {
        // A coin or a bottle cap.
        0 => {
            let h = u(rng, 0.002, 0.012);
            (
                PartShape::Cylinder {
                    radius: u(rng, 0.01, 0.02),
                    half_height: h * 0.5,
                },
                h,
            )
        }
        // A pen.
        1 => {
            let r = u(rng, 0.004, 0.007);
            (
                PartShape::Cuboid {
                    half_extents: Vec3::new(u(rng, 0.06, 0.08), r, r),
                },
                2.0 * r,
            )
        }
        // A dark case or a card holder, about a phone's footprint.
        2 => {
            let h = u(rng, 0.01, 0.04);
            (
                PartShape::Cuboid {
                    half_extents: Vec3::new(u(rng, 0.05, 0.09), u(rng, 0.025, 0.04), h * 0.5),
                },
                h,
            )
        }
        // A small box.
        3 => {
            let h = u(rng, 0.03, 0.08);
            (
                PartShape::Cuboid {
                    half_extents: Vec3::new(u(rng, 0.03, 0.07), u(rng, 0.03, 0.06), h * 0.5),
                },
                h,
            )
        }
        // A small jar or candle.
        _ => {
            let h = u(rng, 0.04, 0.1);
            (
                PartShape::Cylinder {
                    radius: u(rng, 0.02, 0.035),
                    half_height: h * 0.5,
                },
                h,
            )
        }
    }
}

fn lookalike_material(rng: &mut ChaCha8Rng) -> crate::world::Material {
    const COLOURS: [[f32; 3]; 8] = [
        [0.05, 0.05, 0.06],
        [0.12, 0.1, 0.09],
        [0.62, 0.63, 0.66],
        [0.75, 0.6, 0.25],
        [0.8, 0.15, 0.12],
        [0.15, 0.35, 0.75],
        [0.85, 0.85, 0.82],
        [0.35, 0.2, 0.1],
    ];
    let c = COLOURS[rng.random_range(0..COLOURS.len())];
    let k = 0.85 + 0.3 * rng.random::<f32>();
    crate::world::Material {
        albedo: [c[0] * k, c[1] * k, c[2] * k].map(|x| x.min(1.0)),
        texture: crate::world::Texture::Plain,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_export_labels_targets_in_view_and_refuses_to_overwrite() {
        let taxonomy = Taxonomy::embedded();
        let dir = std::env::temp_dir().join(format!("garvey-target-export-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let spec = TargetExportSpec {
            first_seed: 300_000,
            units: 1,
            looks_per_target: 1,
            negative_looks: 1,
            ..Default::default()
        };
        let summary = export_targets(&spec, &taxonomy, &dir, &|| ()).unwrap();
        assert!(summary.frames >= 4, "{summary:?}");
        assert!(
            summary.targets >= 3,
            "most looks at a target see it: {summary:?}"
        );
        let lines = std::fs::read_to_string(dir.join("labels.jsonl")).unwrap();
        assert_eq!(lines.lines().count(), summary.frames);
        assert!(dir.join("frames/000001.png").exists());
        let err = export_targets(&spec, &taxonomy, &dir, &|| ()).unwrap_err();
        assert!(err.to_string().contains("--overwrite"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_specs_are_refused_with_the_field() {
        let taxonomy = Taxonomy::embedded();
        let dir = std::env::temp_dir().join("garvey-target-export-bad");
        let bad = TargetExportSpec {
            distance_m: (2.0, 1.0),
            ..Default::default()
        };
        let err = export_targets(&bad, &taxonomy, &dir, &|| ()).unwrap_err();
        assert!(err.to_string().contains("distance range"), "{err}");
    }
}
