//! A model loaded together with its sidecar, and the check that they agree.
//!
//! The check is a pure function over a [`GraphSignature`] (names, element types and
//! shapes of the graph's inputs and outputs, as ONNX Runtime reports them) so it can be
//! tested without a runtime. A sidecar must describe every graph input and output, with
//! the same element type and rank; a fixed size in the sidecar must be the same fixed size
//! in the graph, and a symbolic size must be dynamic there.
//!
//! Each loader also names the outputs its code reads; a graph without one of them is
//! refused at load, and a run's outputs are read with [`output_tensor`], which returns an
//! error instead of panicking as `outputs["name"]` does.

use crate::error::OnnxError;
use crate::runtime;
use crate::sidecar::{Dim, ElementType, ModelSidecar, TensorSpec};
use ort::session::{Session, SessionOutputs};
use ort::value::{PrimitiveTensorElementType, Shape, ValueType};
use std::path::{Path, PathBuf};

/// One graph input or output as the graph declares it.
#[derive(Debug, Clone, PartialEq)]
pub struct TensorSignature {
    /// Name.
    pub name: String,
    /// Element type, `Err(name)` for a type the sidecar cannot express.
    pub dtype: Result<ElementType, String>,
    /// Sizes, `-1` where dynamic. `None` for a non-tensor value.
    pub shape: Option<Vec<i64>>,
}

/// A graph's inputs and outputs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraphSignature {
    /// Inputs in graph order.
    pub inputs: Vec<TensorSignature>,
    /// Outputs in graph order.
    pub outputs: Vec<TensorSignature>,
}

impl GraphSignature {
    /// Reads the signature of a loaded session.
    pub fn of(session: &Session) -> Self {
        let conv = |o: &ort::value::Outlet| signature(o.name(), o.dtype());
        Self {
            inputs: session.inputs().iter().map(conv).collect(),
            outputs: session.outputs().iter().map(conv).collect(),
        }
    }

    /// Every disagreement between this graph and a sidecar, empty when they agree.
    pub fn mismatches(&self, sidecar: &ModelSidecar) -> Vec<String> {
        let mut problems = Vec::new();
        compare("input", &self.inputs, &sidecar.inputs, &mut problems);
        compare("output", &self.outputs, &sidecar.outputs, &mut problems);
        problems
    }

    /// The names in `reads` that the graph does not output, in the order given.
    pub fn missing_outputs(&self, reads: &[&str]) -> Vec<String> {
        reads
            .iter()
            .filter(|r| !self.outputs.iter().any(|o| o.name == **r))
            .map(|r| r.to_string())
            .collect()
    }

    /// The graph's output names, in graph order.
    pub fn output_names(&self) -> Vec<String> {
        self.outputs.iter().map(|o| o.name.clone()).collect()
    }
}

/// Output `name` of a run as a tensor of `T`. A run without that output, or with another
/// element type there, is an inference error naming `model`, not a panic.
pub fn output_tensor<'o, T: PrimitiveTensorElementType>(
    outputs: &'o SessionOutputs<'_>,
    name: &str,
    model: &Path,
) -> Result<(&'o Shape, &'o [T]), OnnxError> {
    let inference = |message: String| OnnxError::Inference {
        path: model.to_path_buf(),
        message,
    };
    let value = outputs.get(name).ok_or_else(|| {
        let present: Vec<&str> = outputs.keys().collect();
        inference(format!(
            "no output `{name}` (outputs: {})",
            present.join(", ")
        ))
    })?;
    value
        .try_extract_tensor::<T>()
        .map_err(|e| inference(format!("output `{name}`: {e}")))
}

fn signature(name: &str, dtype: &ValueType) -> TensorSignature {
    use ort::value::TensorElementType as T;
    match dtype {
        ValueType::Tensor { ty, shape, .. } => TensorSignature {
            name: name.into(),
            dtype: match ty {
                T::Float32 => Ok(ElementType::Float32),
                T::Float64 => Ok(ElementType::Float64),
                T::Float16 => Ok(ElementType::Float16),
                T::Int64 => Ok(ElementType::Int64),
                T::Int32 => Ok(ElementType::Int32),
                T::Int8 => Ok(ElementType::Int8),
                T::Uint8 => Ok(ElementType::Uint8),
                T::Bool => Ok(ElementType::Bool),
                other => Err(other.to_string()),
            },
            shape: Some(shape.to_vec()),
        },
        other => TensorSignature {
            name: name.into(),
            dtype: Err(other.to_string()),
            shape: None,
        },
    }
}

fn compare(kind: &str, graph: &[TensorSignature], declared: &[TensorSpec], out: &mut Vec<String>) {
    for g in graph {
        if !declared.iter().any(|d| d.name == g.name) {
            out.push(format!("graph {kind} `{}` is not in the sidecar", g.name));
        }
    }
    for d in declared {
        let Some(g) = graph.iter().find(|g| g.name == d.name) else {
            let names: Vec<&str> = graph.iter().map(|g| g.name.as_str()).collect();
            out.push(format!(
                "sidecar {kind} `{}` is not in the graph (graph {kind}s: {})",
                d.name,
                names.join(", ")
            ));
            continue;
        };
        match &g.dtype {
            Ok(t) if *t == d.dtype => {}
            Ok(t) => out.push(format!(
                "{kind} `{}`: sidecar says {}, graph has {t}",
                d.name, d.dtype
            )),
            Err(t) => out.push(format!(
                "{kind} `{}`: graph type {t} is not a supported tensor type",
                d.name
            )),
        }
        let Some(shape) = &g.shape else { continue };
        if shape.len() != d.shape.len() {
            out.push(format!(
                "{kind} `{}`: sidecar rank {} [{}], graph rank {} {:?}",
                d.name,
                d.shape.len(),
                join_dims(&d.shape),
                shape.len(),
                shape
            ));
            continue;
        }
        for (axis, (dd, gd)) in d.shape.iter().zip(shape).enumerate() {
            match dd {
                Dim::Fixed(n) if n != gd => out.push(format!(
                    "{kind} `{}` axis {axis}: sidecar size {n}, graph {}",
                    d.name,
                    if *gd < 0 {
                        "dynamic".to_string()
                    } else {
                        gd.to_string()
                    }
                )),
                Dim::Symbolic(s) if *gd >= 0 => out.push(format!(
                    "{kind} `{}` axis {axis}: sidecar says dynamic `{s}`, graph fixes it at {gd}",
                    d.name
                )),
                _ => {}
            }
        }
    }
}

fn join_dims(dims: &[Dim]) -> String {
    dims.iter()
        .map(Dim::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// How to build a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionOptions {
    /// Threads inside one operator. Small recurrent models run fastest on one.
    pub intra_threads: usize,
    /// Whether the operator threads busy-wait for work between runs (ONNX Runtime's
    /// default). Off: every session has its own threads, so one session's spinning
    /// threads took the cores the next one needed. On 2 cores, turning it off made a
    /// perception frame 1.7x faster (45 to 27 ms, `garvey perception eval`).
    pub spin: bool,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self {
            intra_threads: 1,
            spin: false,
        }
    }
}

/// An ONNX model and the sidecar it was checked against.
pub struct ModelSession {
    /// The ORT session; run it with [`ort::inputs!`].
    pub session: Session,
    /// The sidecar.
    pub sidecar: ModelSidecar,
    /// The model file.
    pub model_path: PathBuf,
    /// The sidecar file.
    pub sidecar_path: PathBuf,
}

impl std::fmt::Debug for ModelSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelSession")
            .field("model_path", &self.model_path)
            .field("sidecar_path", &self.sidecar_path)
            .field("model", &self.sidecar.model.name)
            .finish()
    }
}

impl ModelSession {
    /// Loads `model.onnx` and the `model.toml` beside it, with default options; `reads`
    /// names every output the caller's code reads.
    pub fn load(model: &Path, reads: &[&str]) -> Result<Self, OnnxError> {
        Self::load_with(
            model,
            &ModelSidecar::path_for(model),
            SessionOptions::default(),
            reads,
        )
    }

    /// Loads a model and an explicitly named sidecar; refuses a missing or corrupt file, a
    /// sidecar that does not describe the graph, or a graph without one of the outputs
    /// named in `reads`.
    pub fn load_with(
        model: &Path,
        sidecar_path: &Path,
        options: SessionOptions,
        reads: &[&str],
    ) -> Result<Self, OnnxError> {
        if !model.is_file() {
            return Err(OnnxError::io(
                model,
                std::io::Error::new(std::io::ErrorKind::NotFound, "model file not found"),
            ));
        }
        let sidecar = ModelSidecar::load(sidecar_path)?;
        let env = runtime::environment()?;
        let model_error = |e: &dyn std::fmt::Display| OnnxError::Model {
            path: model.to_path_buf(),
            message: e.to_string(),
        };
        let session = Session::builder(env)
            .map_err(|e| model_error(&e))?
            .with_intra_threads(options.intra_threads)
            .map_err(|e| model_error(&e))?
            .with_intra_op_spinning(options.spin)
            .map_err(|e| model_error(&e))?
            .commit_from_file(model)
            .map_err(|e| model_error(&e))?;
        let graph = GraphSignature::of(&session);
        let problems = graph.mismatches(&sidecar);
        if !problems.is_empty() {
            return Err(OnnxError::Mismatch {
                model: model.to_path_buf(),
                sidecar: sidecar_path.to_path_buf(),
                problems,
            });
        }
        let missing = graph.missing_outputs(reads);
        if !missing.is_empty() {
            return Err(OnnxError::MissingOutputs {
                model: model.to_path_buf(),
                missing,
                present: graph.output_names(),
            });
        }
        Ok(Self {
            session,
            sidecar,
            model_path: model.to_path_buf(),
            sidecar_path: sidecar_path.to_path_buf(),
        })
    }

    /// An inference error about this model.
    pub fn inference_error(&self, message: impl std::fmt::Display) -> OnnxError {
        OnnxError::Inference {
            path: self.model_path.clone(),
            message: message.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model::spec;

    fn sidecar(inputs: Vec<TensorSpec>, outputs: Vec<TensorSpec>) -> ModelSidecar {
        let mut s = ModelSidecar::parse(
            "format = 1\n[model]\nname='t'\nkind='t'\n[[inputs]]\nname='a'\ndtype='int64'\nshape=[]\n[[outputs]]\nname='b'\ndtype='int64'\nshape=[]\n[training]\ndescription='t'\n",
            Path::new("t.toml"),
        )
        .unwrap();
        s.inputs = inputs;
        s.outputs = outputs;
        s
    }

    fn graph() -> GraphSignature {
        GraphSignature {
            inputs: vec![TensorSignature {
                name: "tokens".into(),
                dtype: Ok(ElementType::Int64),
                shape: Some(vec![-1, -1, 6]),
            }],
            outputs: vec![TensorSignature {
                name: "logits".into(),
                dtype: Ok(ElementType::Float32),
                shape: Some(vec![-1, 21]),
            }],
        }
    }

    fn sym(s: &str) -> Dim {
        Dim::Symbolic(s.into())
    }

    #[test]
    fn a_matching_sidecar_passes() {
        let s = sidecar(
            vec![spec(
                "tokens",
                ElementType::Int64,
                &[sym("b"), sym("t"), Dim::Fixed(6)],
            )],
            vec![spec(
                "logits",
                ElementType::Float32,
                &[sym("b"), Dim::Fixed(21)],
            )],
        );
        assert!(graph().mismatches(&s).is_empty());
    }

    #[test]
    fn every_kind_of_mismatch_is_reported() {
        let s = sidecar(
            vec![spec(
                "tokenz",
                ElementType::Int64,
                &[sym("b"), sym("t"), Dim::Fixed(6)],
            )],
            vec![spec(
                "logits",
                ElementType::Float64,
                &[Dim::Fixed(1), Dim::Fixed(22)],
            )],
        );
        let p = graph().mismatches(&s).join("\n");
        assert!(
            p.contains("graph input `tokens` is not in the sidecar"),
            "{p}"
        );
        assert!(
            p.contains("sidecar input `tokenz` is not in the graph"),
            "{p}"
        );
        assert!(p.contains("sidecar says float64, graph has float32"), "{p}");
        assert!(p.contains("axis 0: sidecar size 1, graph dynamic"), "{p}");
        assert!(p.contains("axis 1: sidecar size 22, graph 21"), "{p}");
        let s = sidecar(
            vec![spec("tokens", ElementType::Int64, &[sym("b"), sym("t")])],
            vec![spec(
                "logits",
                ElementType::Float32,
                &[sym("b"), sym("classes")],
            )],
        );
        let p = graph().mismatches(&s).join("\n");
        assert!(p.contains("sidecar rank 2"), "{p}");
        assert!(p.contains("graph fixes it at 21"), "{p}");
    }

    #[test]
    fn outputs_read_but_absent_are_named() {
        let g = graph();
        assert!(g.missing_outputs(&["logits"]).is_empty());
        assert_eq!(
            g.missing_outputs(&["boxes", "logits", "scores"]),
            ["boxes", "scores"]
        );
        let err = OnnxError::MissingOutputs {
            model: "m/det.onnx".into(),
            missing: g.missing_outputs(&["boxes"]),
            present: g.output_names(),
        }
        .to_string();
        assert_eq!(
            err,
            "m/det.onnx: has no output `boxes`, which garvey reads from this model \
             (its outputs: `logits`)"
        );
    }
}
