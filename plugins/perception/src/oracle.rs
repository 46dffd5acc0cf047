//! The oracle detector: detections made from the simulator's ground truth, with the
//! failure modes of a real detector dialled in — misses, false positives, label confusion
//! and box noise. Deterministic for a seed and a frame time, so scenario runs repeat.

use crate::detector::{Detection3d, Detector, FrameDetections, FrameInput};
use crate::error::PerceptionError;
use crate::proposals::Proposal2d;
use garvey_core::ecs::VisibleObject;
use garvey_core::frames::CameraFrames;
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::{ObjectClassId, ObjectKind, Taxonomy};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How imperfect the oracle is. The defaults are a perfect detector of objects with at
/// least 10 visible pixels and a tenth of their area visible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OracleConfig {
    /// Seed of the noise; mixed with the frame time.
    pub seed: u64,
    /// Probability that a visible object is not detected, 0..1.
    pub miss_rate: f32,
    /// Mean number of false positives per frame (Poisson).
    pub false_positives_per_frame: f32,
    /// Probability that a detection gets another class of the same kind, 0..1.
    pub label_confusion: f32,
    /// Standard deviation of the box centre error, metres per axis.
    pub center_noise_m: f32,
    /// Standard deviation of the relative size error (0.1 = 10 %).
    pub size_noise: f32,
    /// Standard deviation of the yaw error, radians.
    pub yaw_noise_rad: f32,
    /// Standard deviation of the 2D box corner error, pixels.
    pub box_2d_noise_px: f32,
    /// Objects with fewer visible pixels are not detected. 10 is the cut-off of the
    /// simulator's labels (`TruthSettings`), so the oracle sees what the SOOR models were
    /// trained on; at 320 × 240 a bunch of keys in a key dish shows 10-20 pixels from a
    /// metre away, and a key dish 20-40.
    pub min_pixels: u32,
    /// Objects with less of their area visible are not detected, 0..1.
    pub min_visibility: f32,
    /// Objects farther than this from the camera are not detected, metres.
    pub max_range_m: f32,
    /// Score of a true detection.
    pub score: f32,
    /// Score of a false positive.
    pub false_positive_score: f32,
    /// Detect small search targets (keys, phone, ...) too.
    pub detect_targets: bool,
}

impl Default for OracleConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            miss_rate: 0.0,
            false_positives_per_frame: 0.0,
            label_confusion: 0.0,
            center_noise_m: 0.0,
            size_noise: 0.0,
            yaw_noise_rad: 0.0,
            box_2d_noise_px: 0.0,
            min_pixels: 10,
            min_visibility: 0.1,
            max_range_m: 8.0,
            score: 0.9,
            false_positive_score: 0.5,
            detect_targets: true,
        }
    }
}

impl OracleConfig {
    /// Checks ranges; the error names the field.
    pub fn validate(&self, origin: &str) -> Result<(), PerceptionError> {
        let unit = [
            ("miss_rate", self.miss_rate),
            ("label_confusion", self.label_confusion),
            ("min_visibility", self.min_visibility),
            ("score", self.score),
            ("false_positive_score", self.false_positive_score),
        ];
        for (name, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return Err(PerceptionError::Config {
                    origin: format!("{origin} oracle.{name}"),
                    message: format!("{v} is outside 0..1"),
                });
            }
        }
        let positive = [
            ("false_positives_per_frame", self.false_positives_per_frame),
            ("center_noise_m", self.center_noise_m),
            ("size_noise", self.size_noise),
            ("yaw_noise_rad", self.yaw_noise_rad),
            ("box_2d_noise_px", self.box_2d_noise_px),
            ("max_range_m", self.max_range_m),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PerceptionError::Config {
                    origin: format!("{origin} oracle.{name}"),
                    message: format!("{v} must be a finite number >= 0"),
                });
            }
        }
        Ok(())
    }
}

/// The oracle detector.
#[derive(Debug, Clone)]
pub struct OracleDetector {
    config: OracleConfig,
    /// Classes by kind, for label confusion and false positives (targets excluded).
    by_kind: Vec<(ObjectKind, Vec<ObjectClassId>)>,
    /// Classes false positives are drawn from.
    fp_classes: Vec<ObjectClassId>,
    kinds: Vec<ObjectKind>,
}

fn gaussian(rng: &mut ChaCha8Rng) -> f32 {
    // Box–Muller; u1 in (0, 1] so the log is finite.
    let u1: f32 = 1.0 - rng.random::<f32>();
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

fn poisson(rng: &mut ChaCha8Rng, mean: f32) -> u32 {
    // Knuth's method; means here are a few per frame.
    let l = (-mean.min(30.0)).exp();
    let (mut k, mut p) = (0u32, 1.0f32);
    loop {
        p *= rng.random::<f32>();
        if p <= l {
            return k;
        }
        k += 1;
    }
}

impl OracleDetector {
    /// An oracle over a taxonomy.
    pub fn new(config: OracleConfig, taxonomy: &Taxonomy) -> Result<Self, PerceptionError> {
        config.validate("perception")?;
        let kinds: Vec<ObjectKind> = taxonomy.objects().iter().map(|o| o.kind).collect();
        let mut by_kind: Vec<(ObjectKind, Vec<ObjectClassId>)> = Vec::new();
        for (i, k) in kinds.iter().enumerate() {
            match by_kind.iter_mut().find(|(kk, _)| kk == k) {
                Some((_, v)) => v.push(ObjectClassId(i as u16)),
                None => by_kind.push((*k, vec![ObjectClassId(i as u16)])),
            }
        }
        let fp_classes = kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| **k != ObjectKind::Target)
            .map(|(i, _)| ObjectClassId(i as u16))
            .collect();
        Ok(Self {
            config,
            by_kind,
            fp_classes,
            kinds,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &OracleConfig {
        &self.config
    }

    fn rng_for(&self, stamp_s: f64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(
            self.config.seed ^ stamp_s.to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15),
        )
    }

    fn confuse(&self, class: ObjectClassId, rng: &mut ChaCha8Rng) -> ObjectClassId {
        let Some(kind) = self.kinds.get(class.0 as usize) else {
            return class;
        };
        let same: &[ObjectClassId] = self
            .by_kind
            .iter()
            .find(|(k, _)| k == kind)
            .map(|(_, v)| v.as_slice())
            .unwrap_or(&[]);
        if same.len() < 2 {
            return class;
        }
        loop {
            let c = same[rng.random_range(0..same.len())];
            if c != class {
                return c;
            }
        }
    }

    fn noisy_box(&self, b: &OrientedBox, rng: &mut ChaCha8Rng) -> OrientedBox {
        let c = &self.config;
        let mut out = *b;
        out.center += Vec3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * c.center_noise_m;
        let scale =
            Vec3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * c.size_noise + Vec3::ONE;
        out.half_extents = (b.half_extents * scale.max(Vec3::splat(0.2))).max(Vec3::splat(0.01));
        out.yaw += gaussian(rng) * c.yaw_noise_rad;
        out
    }

    /// Detections for one frame from its truth objects and camera frames.
    pub fn detect_truth(
        &self,
        stamp_s: f64,
        truth: &[VisibleObject],
        frames: &CameraFrames,
        image_size: (u32, u32),
    ) -> FrameDetections {
        let c = &self.config;
        let mut rng = self.rng_for(stamp_s);
        let mut out = FrameDetections::default();
        let upright_from_map = frames.map_from_upright_depth().inverse();
        let camera = frames.map_from_camera_link.translation;
        for t in truth {
            // Draw every random number for every object, so one object's fate does not
            // shift the noise of the next when a setting changes.
            let miss: f32 = rng.random();
            let confuse: f32 = rng.random();
            let noisy = self.noisy_box(&t.box_map, &mut rng);
            let d2: [f32; 4] = std::array::from_fn(|_| gaussian(&mut rng) * c.box_2d_noise_px);
            let kind = self.kinds.get(t.class.0 as usize).copied();
            let visible = t.pixels >= c.min_pixels
                && t.visibility >= c.min_visibility
                && t.box_map.center.distance(camera) <= c.max_range_m
                && (c.detect_targets || kind != Some(ObjectKind::Target));
            if !visible || miss < c.miss_rate {
                continue;
            }
            let class = if confuse < c.label_confusion {
                self.confuse(t.class, &mut rng)
            } else {
                t.class
            };
            let (w, h) = (image_size.0 as f32, image_size.1 as f32);
            let b = t.bbox_2d;
            let bbox_2d = [
                (b[0] + d2[0]).clamp(0.0, w),
                (b[1] + d2[1]).clamp(0.0, h),
                (b[2] + d2[2]).clamp(0.0, w),
                (b[3] + d2[3]).clamp(0.0, h),
            ];
            out.proposals.push(Proposal2d {
                bbox: bbox_2d,
                class,
                score: c.score,
            });
            out.detections.push(Detection3d {
                class,
                score: c.score,
                bbox_2d: Some(bbox_2d),
                box_upright_depth: noisy.transformed(&upright_from_map),
                box_map: noisy,
            });
        }
        let fps = if c.false_positives_per_frame > 0.0 && !self.fp_classes.is_empty() {
            poisson(&mut rng, c.false_positives_per_frame)
        } else {
            0
        };
        let map_from_upright = frames.map_from_upright_depth();
        for _ in 0..fps {
            let class = self.fp_classes[rng.random_range(0..self.fp_classes.len())];
            // Somewhere in front of the camera, within the horizontal field of view.
            let range = rng.random_range(1.0..c.max_range_m.max(1.5));
            let bearing = rng.random_range(-0.8f32..0.8);
            let size = Vec3::new(
                rng.random_range(0.3..1.5),
                rng.random_range(0.3..1.5),
                rng.random_range(0.3..1.2),
            );
            let centre_upright = Vec3::new(range * bearing.sin(), range * bearing.cos(), 0.0);
            let mut centre = map_from_upright.transform_point(centre_upright);
            centre.z = size.z * 0.5;
            let bm = OrientedBox::new(centre, size, rng.random_range(-3.1..3.1));
            out.detections.push(Detection3d {
                class,
                score: c.false_positive_score,
                bbox_2d: None,
                box_upright_depth: bm.transformed(&upright_from_map),
                box_map: bm,
            });
        }
        out
    }
}

impl Detector for OracleDetector {
    fn name(&self) -> &str {
        "oracle"
    }

    fn target_origin(&self) -> garvey_core::ecs::TargetOrigin {
        garvey_core::ecs::TargetOrigin {
            description: "simulator truth (perception = \"oracle\")".into(),
            simulator_truth: true,
            measured_recall: Default::default(),
        }
    }

    fn detect(&mut self, input: &FrameInput<'_>) -> Result<FrameDetections, PerceptionError> {
        let truth = input.truth.ok_or_else(|| PerceptionError::Config {
            origin: "perception = \"oracle\"".into(),
            message: "the oracle detector needs simulator ground truth (WorldTruth); use \
                      perception = \"onnx\" on a real robot"
                .into(),
        })?;
        let k = &input.frame.intrinsics;
        Ok(self.detect_truth(
            input.frame.stamp_s,
            truth,
            &input.frame.frames,
            (k.width, k.height),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::frames::{CameraMount, Pose2};

    fn truth(n: usize) -> Vec<VisibleObject> {
        (0..n)
            .map(|i| {
                let b = OrientedBox::new(
                    Vec3::new(2.0 + 0.4 * i as f32, 0.3 * i as f32, 0.4),
                    Vec3::new(1.0, 0.6, 0.8),
                    0.1,
                );
                VisibleObject {
                    id: garvey_core::ecs::TruthObjectId(i as u32),
                    class: ObjectClassId(1 + (i % 8) as u16),
                    pixels: 500,
                    visibility: 0.8,
                    bbox_2d: [10.0, 10.0, 50.0, 60.0],
                    box_map: b,
                    box_upright_depth: b,
                    corners_optical: [Vec3::ZERO; 8],
                }
            })
            .collect()
    }

    fn frames() -> CameraFrames {
        CameraFrames::new(Pose2::default(), &CameraMount::default(), 0.0, 0.0)
    }

    #[test]
    fn defaults_are_a_perfect_detector() {
        let o = OracleDetector::new(OracleConfig::default(), &Taxonomy::embedded()).unwrap();
        let t = truth(5);
        let d = o.detect_truth(1.0, &t, &frames(), (320, 240));
        assert_eq!(d.detections.len(), 5);
        for (det, t) in d.detections.iter().zip(&t) {
            assert_eq!(det.class, t.class);
            assert_eq!(det.box_map, t.box_map);
            assert_eq!(det.bbox_2d, Some(t.bbox_2d));
        }
    }

    #[test]
    fn invisible_and_far_objects_are_not_detected() {
        let o = OracleDetector::new(OracleConfig::default(), &Taxonomy::embedded()).unwrap();
        let mut t = truth(3);
        t[0].pixels = 5;
        t[1].visibility = 0.01;
        t[2].box_map.center = Vec3::new(30.0, 0.0, 0.0);
        assert!(
            o.detect_truth(0.0, &t, &frames(), (320, 240))
                .detections
                .is_empty()
        );
    }

    #[test]
    fn noise_settings_have_the_configured_rates_and_repeat_per_seed() {
        let cfg = OracleConfig {
            seed: 3,
            miss_rate: 0.3,
            false_positives_per_frame: 0.5,
            label_confusion: 0.2,
            center_noise_m: 0.1,
            ..Default::default()
        };
        let tax = Taxonomy::embedded();
        let o = OracleDetector::new(cfg.clone(), &tax).unwrap();
        let t = truth(10);
        let (mut hits, mut fps, mut confused, mut err) = (0, 0, 0, 0.0f32);
        for f in 0..400 {
            let d = o.detect_truth(f as f64 * 0.2, &t, &frames(), (320, 240));
            for det in &d.detections {
                if det.bbox_2d.is_none() {
                    fps += 1;
                    continue;
                }
                hits += 1;
                // match by the nearest truth centre
                let m = t
                    .iter()
                    .min_by(|a, b| {
                        a.box_map
                            .center
                            .distance(det.box_map.center)
                            .total_cmp(&b.box_map.center.distance(det.box_map.center))
                    })
                    .unwrap();
                if m.class != det.class {
                    confused += 1;
                    assert_eq!(tax.object(m.class).kind, tax.object(det.class).kind);
                }
                err += (det.box_map.center.x - m.box_map.center.x).powi(2);
            }
        }
        let recall = hits as f32 / 4000.0;
        assert!((recall - 0.7).abs() < 0.03, "recall {recall}");
        assert!((fps as f32 / 400.0 - 0.5).abs() < 0.1, "fps {fps}");
        assert!(
            (confused as f32 / hits as f32 - 0.2).abs() < 0.03,
            "confused {confused}"
        );
        let sd = (err / hits as f32).sqrt();
        assert!((sd - 0.1).abs() < 0.01, "sd {sd}");
        // Same seed and time -> same detections; another seed -> different ones.
        let again = OracleDetector::new(cfg.clone(), &tax).unwrap();
        assert_eq!(
            o.detect_truth(2.0, &t, &frames(), (320, 240)),
            again.detect_truth(2.0, &t, &frames(), (320, 240))
        );
        let other = OracleDetector::new(OracleConfig { seed: 4, ..cfg }, &tax).unwrap();
        assert_ne!(
            o.detect_truth(2.0, &t, &frames(), (320, 240)),
            other.detect_truth(2.0, &t, &frames(), (320, 240))
        );
    }

    #[test]
    fn bad_settings_name_the_field_and_missing_truth_is_explained() {
        let err = OracleDetector::new(
            OracleConfig {
                miss_rate: 1.5,
                ..Default::default()
            },
            &Taxonomy::embedded(),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("miss_rate"), "{err}");
        let parsed: Result<OracleConfig, _> = toml::from_str("miss_rte = 0.1");
        assert!(parsed.unwrap_err().to_string().contains("miss_rte"));
        let mut o = OracleDetector::new(OracleConfig::default(), &Taxonomy::embedded()).unwrap();
        let frame = garvey_core::ecs::RgbdFrame {
            stamp_s: 0.0,
            intrinsics: garvey_core::ecs::CameraIntrinsics::zed2_like(4, 4),
            frames: frames(),
            rgb: vec![0; 48],
            depth_m: vec![1.0; 16],
        };
        let err = o
            .detect(&FrameInput {
                frame: &frame,
                truth: None,
            })
            .unwrap_err()
            .to_string();
        assert!(err.contains("WorldTruth"), "{err}");
    }
}
