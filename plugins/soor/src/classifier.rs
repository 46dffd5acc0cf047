//! Scene classifiers run through `garvey-onnx`: the SOOR GRU (3D or 2D, full or
//! co-occurrence words, `words` or `pairs` layout) and the bag-of-objects baseline.
//!
//! The sidecar says which model it is (`model.kind`) and carries the encoder's assets
//! (`[thresholds]`) and settings (`[config]`). Loading checks the sidecar against the
//! graph (garvey-onnx) and against the taxonomy: the scene class list must be the
//! taxonomy's scenes in order, and `config.object_classes` its object classes in order,
//! because both are indices in the model.
//!
//! Graph contract (DATA.md): SOOR GRU inputs `tokens` int64 `[batch, steps, width]`
//! (pairs) or `[batch, words]` (words) and `lengths` int64 `[batch]` (steps per scene,
//! the rest is padding 0); bag of objects input `counts` float32 `[batch, objects]`;
//! output `logits` float32 `[batch, scenes]`. Rust applies the softmax.

use crate::encoding::{
    DistanceThresholds, EncoderConfig, Layout, MAX_PAIRS, PairWords, Restriction, SceneObject,
    SizeThresholds, Vocabulary, encode_scene_into,
};
use crate::error::SoorError;
use garvey_core::taxonomy::Taxonomy;
use garvey_onnx::ort;
use garvey_onnx::{ModelSession, ModelSidecar, output_tensor};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Which objects a sequence model encodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxSpace {
    /// 3D boxes in the encoding frame (SOOR-3D).
    Soor3d,
    /// Image boxes (2D SOOR, Song et al. 2020).
    Soor2d,
}

/// What kind of classifier a model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// A GRU over SOOR tokens.
    Sequence {
        /// Token layout.
        layout: Layout,
        /// Words kept per pair.
        restriction: Restriction,
        /// 3D or image boxes.
        space: BoxSpace,
    },
    /// Multinomial logistic regression over class counts.
    BagOfObjects,
}

#[derive(Debug, Deserialize)]
struct SequenceConfig {
    layout: Layout,
    restriction: Restriction,
    space: BoxSpace,
    #[serde(default = "max_pairs")]
    max_pairs: usize,
    object_classes: Vec<String>,
    #[serde(default)]
    unseen_object_classes: Vec<String>,
}

#[derive(Debug, Deserialize)]
struct BagConfig {
    object_classes: Vec<String>,
    #[serde(default)]
    unseen_object_classes: Vec<String>,
}

fn max_pairs() -> usize {
    MAX_PAIRS
}

/// A loaded scene classifier.
#[derive(Debug)]
pub struct SceneClassifier {
    session: ModelSession,
    kind: ModelKind,
    encoder: EncoderConfig,
    vocab: Vocabulary,
    num_scenes: usize,
    /// Per object class: true when the training data never showed it (sidecar
    /// `config.unseen_object_classes`). Its embedding is untrained noise, so such objects
    /// are left out before encoding.
    unseen: Vec<bool>,
    /// Scratch buffers reused across calls.
    pairs: Vec<PairWords>,
}

impl SceneClassifier {
    /// The output every kind of scene model gives and the classifier reads.
    const OUTPUTS: &'static [&'static str] = &["logits"];

    /// Loads `model.onnx` with `model.toml`, refusing a sidecar that does not match the
    /// graph, the taxonomy or this code.
    pub fn load(model: &Path, taxonomy: &Taxonomy) -> Result<Self, SoorError> {
        let session = ModelSession::load(model, Self::OUTPUTS)?;
        let sidecar = &session.sidecar;
        let path = session.sidecar_path.clone();
        let bad = |message: String| SoorError::Model {
            path: path.clone(),
            message,
        };
        check_names("classes", &sidecar.classes, taxonomy.scenes(), &bad)?;
        let object_names: Vec<String> = taxonomy.objects().iter().map(|o| o.name.clone()).collect();
        let config_value = toml::Value::Table(sidecar.config.clone());
        let (kind, encoder, unseen_names) = match sidecar.model.kind.as_str() {
            "soor_gru" => {
                let c: SequenceConfig = config_value
                    .try_into()
                    .map_err(|e: toml::de::Error| bad(format!("[config]: {}", e.message())))?;
                check_names(
                    "config.object_classes",
                    &c.object_classes,
                    &object_names,
                    &bad,
                )?;
                let encoder = encoder_from_sidecar(sidecar, c.max_pairs).map_err(bad)?;
                (
                    ModelKind::Sequence {
                        layout: c.layout,
                        restriction: c.restriction,
                        space: c.space,
                    },
                    encoder,
                    c.unseen_object_classes,
                )
            }
            "bag_of_objects" => {
                let c: BagConfig = config_value
                    .try_into()
                    .map_err(|e: toml::de::Error| bad(format!("[config]: {}", e.message())))?;
                check_names(
                    "config.object_classes",
                    &c.object_classes,
                    &object_names,
                    &bad,
                )?;
                (
                    ModelKind::BagOfObjects,
                    placeholder_encoder(),
                    c.unseen_object_classes,
                )
            }
            other => {
                return Err(bad(format!(
                    "model.kind `{other}` is not a scene classifier (expected soor_gru or bag_of_objects)"
                )));
            }
        };
        let expected_inputs: &[&str] = match kind {
            ModelKind::Sequence { .. } => &["tokens", "lengths"],
            ModelKind::BagOfObjects => &["counts"],
        };
        for name in expected_inputs {
            if sidecar.input(name).is_none() {
                return Err(bad(format!("a {:?} model needs an input `{name}`", kind)));
            }
        }
        if sidecar.output("logits").is_none() {
            return Err(bad("the model needs an output `logits`".into()));
        }
        let mut unseen = vec![false; object_names.len()];
        for name in &unseen_names {
            match object_names.iter().position(|n| n == name) {
                Some(k) => unseen[k] = true,
                None => {
                    return Err(bad(format!(
                        "config.unseen_object_classes: `{name}` is not an object class of the taxonomy"
                    )));
                }
            }
        }
        Ok(Self {
            unseen,
            num_scenes: taxonomy.num_scenes(),
            vocab: Vocabulary {
                num_objects: taxonomy.num_objects() as u16,
            },
            session,
            kind,
            encoder,
            pairs: Vec::new(),
        })
    }

    /// What kind of model this is.
    pub fn kind(&self) -> ModelKind {
        self.kind
    }

    /// The encoder settings the model was trained with.
    pub fn encoder(&self) -> &EncoderConfig {
        &self.encoder
    }

    /// The model's sidecar.
    pub fn sidecar(&self) -> &ModelSidecar {
        &self.session.sidecar
    }

    /// The model file.
    pub fn model_path(&self) -> &Path {
        &self.session.model_path
    }

    /// Whether the model reads image boxes instead of 3D boxes.
    pub fn wants_image_boxes(&self) -> bool {
        matches!(
            self.kind,
            ModelKind::Sequence {
                space: BoxSpace::Soor2d,
                ..
            }
        )
    }

    /// Whether the model's training data never showed object class `class`; such
    /// objects are ignored.
    pub fn is_unseen(&self, class: u16) -> bool {
        self.unseen
            .get(usize::from(class))
            .copied()
            .unwrap_or(false)
    }

    /// Probabilities over scene classes for each scene (taxonomy order), one batched run.
    /// Objects of classes the model never saw in training are left out first; a scene
    /// with no (remaining) objects gets `None`: no sequence, no evidence.
    pub fn classify_batch(
        &mut self,
        scenes: &[&[SceneObject]],
    ) -> Result<Vec<Option<Vec<f32>>>, SoorError> {
        let filtered: Vec<Vec<SceneObject>>;
        let scenes: Vec<&[SceneObject]> = if scenes
            .iter()
            .any(|s| s.iter().any(|o| self.is_unseen(o.class)))
        {
            filtered = scenes
                .iter()
                .map(|s| {
                    s.iter()
                        .filter(|o| !self.is_unseen(o.class))
                        .copied()
                        .collect()
                })
                .collect();
            filtered.iter().map(Vec::as_slice).collect()
        } else {
            scenes.to_vec()
        };
        let scenes = scenes.as_slice();
        let live: Vec<usize> = (0..scenes.len())
            .filter(|&i| !scenes[i].is_empty())
            .collect();
        let mut out = vec![None; scenes.len()];
        if live.is_empty() {
            return Ok(out);
        }
        let logits = match self.kind {
            ModelKind::Sequence {
                layout,
                restriction,
                ..
            } => self.run_sequence(scenes, &live, layout, restriction)?,
            ModelKind::BagOfObjects => self.run_bag(scenes, &live)?,
        };
        for (k, &i) in live.iter().enumerate() {
            out[i] = Some(softmax(
                &logits[k * self.num_scenes..(k + 1) * self.num_scenes],
            ));
        }
        Ok(out)
    }

    /// Probabilities for one scene (`None` when it has no objects).
    pub fn classify(&mut self, objects: &[SceneObject]) -> Result<Option<Vec<f32>>, SoorError> {
        Ok(self.classify_batch(&[objects])?.pop().flatten())
    }

    fn run_sequence(
        &mut self,
        scenes: &[&[SceneObject]],
        live: &[usize],
        layout: Layout,
        restriction: Restriction,
    ) -> Result<Vec<f32>, SoorError> {
        let width = restriction.width();
        let mut encoded: Vec<Vec<i64>> = Vec::with_capacity(live.len());
        for &i in live {
            encode_scene_into(scenes[i], &self.encoder, &mut self.pairs);
            encoded.push(self.vocab.ids(&self.pairs, restriction));
        }
        let steps_max = encoded.iter().map(|e| e.len() / width).max().unwrap_or(0);
        let batch = live.len();
        let mut tokens = vec![Vocabulary::PAD; batch * steps_max * width];
        let mut lengths = Vec::with_capacity(batch);
        for (b, ids) in encoded.iter().enumerate() {
            let start = b * steps_max * width;
            tokens[start..start + ids.len()].copy_from_slice(ids);
            let steps = ids.len() / width;
            lengths.push(match layout {
                Layout::Pairs => steps as i64,
                Layout::Words => (steps * width) as i64,
            });
        }
        let tokens_shape: Vec<usize> = match layout {
            Layout::Pairs => vec![batch, steps_max, width],
            Layout::Words => vec![batch, steps_max * width],
        };
        let err = |e: ort::Error| self.session.inference_error(e);
        let tokens = ort::value::Tensor::from_array((tokens_shape, tokens)).map_err(err)?;
        let lengths = ort::value::Tensor::from_array(([batch], lengths)).map_err(err)?;
        let path = self.session.model_path.clone();
        let outputs = self
            .session
            .session
            .run(ort::inputs!["tokens" => tokens, "lengths" => lengths])
            .map_err(|e| inference(&path, e))?;
        let (_, logits) = output_tensor::<f32>(&outputs, "logits", &path)?;
        Ok(logits.to_vec())
    }

    fn run_bag(
        &mut self,
        scenes: &[&[SceneObject]],
        live: &[usize],
    ) -> Result<Vec<f32>, SoorError> {
        let n = self.vocab.num_objects as usize;
        let mut counts = vec![0f32; live.len() * n];
        for (b, &i) in live.iter().enumerate() {
            for o in scenes[i] {
                counts[b * n + o.class as usize] += 1.0;
            }
        }
        let path = self.session.model_path.clone();
        let counts = ort::value::Tensor::from_array(([live.len(), n], counts))
            .map_err(|e| inference(&path, e))?;
        let outputs = self
            .session
            .session
            .run(ort::inputs!["counts" => counts])
            .map_err(|e| inference(&path, e))?;
        let (_, logits) = output_tensor::<f32>(&outputs, "logits", &path)?;
        Ok(logits.to_vec())
    }
}

fn inference(path: &Path, e: impl std::fmt::Display) -> SoorError {
    SoorError::Onnx(garvey_onnx::OnnxError::Inference {
        path: PathBuf::from(path),
        message: e.to_string(),
    })
}

/// The encoder settings stored in a sidecar's `[thresholds]`: `size_m3` (3 ascending
/// volumes), `center_m`, `min_m`, `max_m`.
pub fn encoder_from_sidecar(
    sidecar: &ModelSidecar,
    max_pairs: usize,
) -> Result<EncoderConfig, String> {
    let size = sidecar
        .threshold_list("size_m3")
        .ok_or("[thresholds] needs `size_m3`, a list of 3 volumes")?;
    let size: [f64; 3] = size.try_into().map_err(|v: Vec<f64>| {
        format!("[thresholds] size_m3 has {} values, expected 3", v.len())
    })?;
    if !(size[0] <= size[1] && size[1] <= size[2]) {
        return Err(format!("[thresholds] size_m3 {size:?} is not ascending"));
    }
    let get = |k: &str| {
        sidecar
            .threshold_f64(k)
            .ok_or(format!("[thresholds] needs `{k}` (metres)"))
    };
    Ok(EncoderConfig {
        size: SizeThresholds(size),
        distance: DistanceThresholds {
            center_m: get("center_m")?,
            min_m: get("min_m")?,
            max_m: get("max_m")?,
        },
        max_pairs,
    })
}

fn placeholder_encoder() -> EncoderConfig {
    EncoderConfig {
        size: SizeThresholds([0.0; 3]),
        distance: DistanceThresholds {
            center_m: 0.0,
            min_m: 0.0,
            max_m: 0.0,
        },
        max_pairs: MAX_PAIRS,
    }
}

fn check_names(
    field: &str,
    got: &[String],
    want: &[impl AsRef<str>],
    bad: &dyn Fn(String) -> SoorError,
) -> Result<(), SoorError> {
    if got.len() != want.len() {
        return Err(bad(format!(
            "{field} has {} names, the taxonomy has {}: the model was trained for another taxonomy",
            got.len(),
            want.len()
        )));
    }
    if let Some(k) = (0..got.len()).find(|&k| got[k] != want[k].as_ref()) {
        return Err(bad(format!(
            "{field}[{k}] is `{}`, the taxonomy has `{}`: the model was trained for another taxonomy",
            got[k],
            want[k].as_ref()
        )));
    }
    Ok(())
}

/// Numerically stable softmax.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f32> = logits.iter().map(|l| (l - m).exp()).collect();
    let s: f32 = e.iter().sum();
    e.into_iter().map(|v| v / s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_sums_to_one_and_keeps_order() {
        let p = softmax(&[1.0, 3.0, 2.0]);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(p[1] > p[2] && p[2] > p[0]);
        let p = softmax(&[0.0, 1000.0]);
        assert!(p[1] > 0.999 && p.iter().all(|v| v.is_finite()));
    }
}
