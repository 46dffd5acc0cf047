//! The sidecar `model.toml` that ships beside every `model.onnx` (DATA.md, "ONNX model
//! contracts"): what goes in and out, what the outputs mean, how inputs are normalised,
//! the thresholds the model was tuned with, the data it was trained on and its measured
//! metrics.
//!
//! ```toml
//! format = 1
//! classes = ["bedroom", "kitchen"]
//!
//! [model]
//! name = "soor-gru-pairs"
//! kind = "soor_gru"
//! opset = 17
//!
//! [[inputs]]
//! name = "tokens"
//! dtype = "int64"
//! shape = ["batch", "steps", 6]   # integers are fixed sizes, strings are symbolic
//!
//! [[outputs]]
//! name = "logits"
//! dtype = "float32"
//! shape = ["batch", 2]
//!
//! [thresholds]                    # free-form numbers the model was tuned with
//! size_m3 = [0.05, 0.3, 1.0]
//!
//! [config]                        # free-form, model-specific settings
//! layout = "pairs"
//!
//! [training]
//! description = "25,000 simulated scenes, 70/15/15 split by building"
//! command = "python training/soor/train.py --sim-scenes 25000"
//!
//! [metrics]                       # free-form measured figures
//! top1 = 0.81
//! ```

use crate::error::OnnxError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// The sidecar format version this crate reads.
pub const SIDECAR_FORMAT: u32 = 1;

/// One dimension of a tensor shape.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Dim {
    /// A fixed size the graph must declare too.
    Fixed(i64),
    /// A named dynamic size (`"batch"`); the graph must leave it dynamic.
    Symbolic(String),
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Fixed(n) => write!(f, "{n}"),
            Self::Symbolic(s) => write!(f, "{s}"),
        }
    }
}

/// Tensor element types, spelt as in numpy / ONNX.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElementType {
    /// 32-bit float.
    Float32,
    /// 64-bit float.
    Float64,
    /// 16-bit float.
    Float16,
    /// Signed 64-bit integer.
    Int64,
    /// Signed 32-bit integer.
    Int32,
    /// Signed 8-bit integer.
    Int8,
    /// Unsigned 8-bit integer.
    Uint8,
    /// Boolean.
    Bool,
}

impl fmt::Display for ElementType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::Float32 => "float32",
            Self::Float64 => "float64",
            Self::Float16 => "float16",
            Self::Int64 => "int64",
            Self::Int32 => "int32",
            Self::Int8 => "int8",
            Self::Uint8 => "uint8",
            Self::Bool => "bool",
        };
        f.write_str(s)
    }
}

/// One input or output of the graph as the sidecar declares it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensorSpec {
    /// Tensor name in the graph.
    pub name: String,
    /// Element type.
    pub dtype: ElementType,
    /// Shape: fixed sizes and symbolic names.
    pub shape: Vec<Dim>,
    /// What it holds, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// Who the model is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInfo {
    /// Short name, e.g. `soor-gru-pairs`.
    pub name: String,
    /// Which code knows how to use it, e.g. `soor_gru`, `faster_rcnn`.
    pub kind: String,
    /// ONNX opset it was exported with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opset: Option<u32>,
    /// One sentence for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// Input normalisation: `(x * scale - mean) / std`, per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Multiplier applied first (e.g. 1/255).
    #[serde(default = "one")]
    pub scale: f32,
    /// Per-channel mean, after scaling.
    #[serde(default)]
    pub mean: Vec<f32>,
    /// Per-channel standard deviation, after scaling.
    #[serde(default)]
    pub std: Vec<f32>,
}

fn one() -> f32 {
    1.0
}

/// Where the model came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// The training data, in a sentence or two.
    pub description: String,
    /// The command that reproduces the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<String>,
    /// Further facts (sample counts, seeds, dates), free-form.
    #[serde(flatten)]
    pub details: BTreeMap<String, toml::Value>,
}

/// A parsed sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSidecar {
    /// Format version, [`SIDECAR_FORMAT`].
    pub format: u32,
    /// Output classes in index order (empty for models without classes).
    #[serde(default)]
    pub classes: Vec<String>,
    /// Identity.
    pub model: ModelInfo,
    /// Graph inputs, all of them.
    pub inputs: Vec<TensorSpec>,
    /// Graph outputs, all of them.
    pub outputs: Vec<TensorSpec>,
    /// Input normalisation, for models that take images or points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalisation: Option<Normalisation>,
    /// Thresholds the model was trained or tuned with.
    #[serde(default)]
    pub thresholds: toml::Table,
    /// Model-specific settings.
    #[serde(default)]
    pub config: toml::Table,
    /// Training data and reproduction.
    pub training: TrainingInfo,
    /// Measured metrics.
    #[serde(default)]
    pub metrics: toml::Table,
}

impl ModelSidecar {
    /// The sidecar path for a model: `model.onnx` -> `model.toml`.
    pub fn path_for(model: &Path) -> PathBuf {
        model.with_extension("toml")
    }

    /// Reads and parses a sidecar file.
    pub fn load(path: &Path) -> Result<Self, OnnxError> {
        let text = std::fs::read_to_string(path).map_err(|e| OnnxError::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parses sidecar text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, OnnxError> {
        let sidecar: Self = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            OnnxError::Sidecar {
                path: path.to_path_buf(),
                line,
                column,
                message: e.message().trim().to_string(),
            }
        })?;
        let invalid = |message: String| OnnxError::Sidecar {
            path: path.to_path_buf(),
            line: 1,
            column: 1,
            message,
        };
        if sidecar.format != SIDECAR_FORMAT {
            return Err(invalid(format!(
                "sidecar format {} is not supported (this garvey reads format {SIDECAR_FORMAT})",
                sidecar.format
            )));
        }
        for (kind, list) in [("input", &sidecar.inputs), ("output", &sidecar.outputs)] {
            let mut seen = std::collections::HashSet::new();
            for t in list {
                if !seen.insert(&t.name) {
                    return Err(invalid(format!("{kind} `{}` is listed twice", t.name)));
                }
                if let Some(Dim::Fixed(n)) = t
                    .shape
                    .iter()
                    .find(|d| matches!(d, Dim::Fixed(n) if *n < 0))
                {
                    return Err(invalid(format!(
                        "{kind} `{}` has negative size {n}",
                        t.name
                    )));
                }
            }
        }
        Ok(sidecar)
    }

    /// Serialises to TOML (for training scripts written in Rust and for tests).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("sidecar types serialise")
    }

    /// A float threshold, e.g. `thresholds.d_center_m`.
    pub fn threshold_f64(&self, key: &str) -> Option<f64> {
        as_f64(self.thresholds.get(key)?)
    }

    /// A list of float thresholds, e.g. `thresholds.size_m3`.
    pub fn threshold_list(&self, key: &str) -> Option<Vec<f64>> {
        self.thresholds
            .get(key)?
            .as_array()?
            .iter()
            .map(as_f64)
            .collect()
    }

    /// The input spec of this name.
    pub fn input(&self, name: &str) -> Option<&TensorSpec> {
        self.inputs.iter().find(|t| t.name == name)
    }

    /// The output spec of this name.
    pub fn output(&self, name: &str) -> Option<&TensorSpec> {
        self.outputs.iter().find(|t| t.name == name)
    }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const EXAMPLE: &str = r#"
format = 1
classes = ["bedroom", "kitchen"]

[model]
name = "tiny"
kind = "test"
opset = 17

[[inputs]]
name = "x"
dtype = "float32"
shape = ["batch", 3]

[[outputs]]
name = "y"
dtype = "float32"
shape = ["batch", 3]

[thresholds]
size_m3 = [0.05, 0.3, 1]
d_center_m = 1.5

[config]
layout = "pairs"

[training]
description = "nothing, it is a test"
scenes = 12

[metrics]
top1 = 0.5
"#;

    #[test]
    fn parses_every_section() {
        let s = ModelSidecar::parse(EXAMPLE, Path::new("m.toml")).unwrap();
        assert_eq!(s.classes, ["bedroom", "kitchen"]);
        assert_eq!(
            s.inputs[0].shape,
            [Dim::Symbolic("batch".into()), Dim::Fixed(3)]
        );
        assert_eq!(s.threshold_list("size_m3").unwrap(), [0.05, 0.3, 1.0]);
        assert_eq!(s.threshold_f64("d_center_m"), Some(1.5));
        assert_eq!(s.training.details["scenes"].as_integer(), Some(12));
        assert_eq!(s.config["layout"].as_str(), Some("pairs"));
        let again = ModelSidecar::parse(&s.to_toml(), Path::new("m.toml")).unwrap();
        assert_eq!(again, s);
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let bad = EXAMPLE.replace(
            "dtype = \"float32\"\nshape = [\"batch\", 3]\n\n[[outputs]]",
            "dtype = \"float31\"\nshape = [\"batch\", 3]\n\n[[outputs]]",
        );
        let err = ModelSidecar::parse(&bad, Path::new("dir/m.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("dir/m.toml:12:"), "{err}");
        assert!(err.contains("float31"), "{err}");
        let typo = EXAMPLE.replace("opset = 17", "opsett = 17");
        let err = ModelSidecar::parse(&typo, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("opsett"), "{err}");
        let missing = EXAMPLE.replace(
            "[training]\ndescription = \"nothing, it is a test\"\n",
            "[training]\n",
        );
        let err = ModelSidecar::parse(&missing, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("description"), "{err}");
    }

    #[test]
    fn refuses_other_formats_and_duplicates() {
        let v2 = EXAMPLE.replace("format = 1", "format = 2");
        assert!(
            ModelSidecar::parse(&v2, Path::new("m.toml"))
                .unwrap_err()
                .to_string()
                .contains("format 2")
        );
        let dup = EXAMPLE.replace(
            "[[outputs]]",
            "[[inputs]]\nname = \"x\"\ndtype = \"int64\"\nshape = []\n\n[[outputs]]",
        );
        assert!(
            ModelSidecar::parse(&dup, Path::new("m.toml"))
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
    }
}
