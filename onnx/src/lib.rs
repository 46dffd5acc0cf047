//! garvey-onnx: everything a garvey crate needs to run an ONNX model: the runtime, its
//! one environment, model sidecars and checked sessions. Depends on garvey-core only (and
//! ort); the perception and scene plugins build on it.
//!
//! - [`runtime`]: provisions the ONNX Runtime shared library (pinned to one release,
//!   sha256-verified, cached per user, overridable with `ORT_DYLIB_PATH`) and holds the one
//!   ORT environment a process may have.
//! - [`sidecar`]: the `model.toml` that ships beside every `model.onnx`: tensor names and
//!   shapes, class list, normalisation, thresholds, training data and metrics.
//! - [`session`]: [`ModelSession`], a model loaded together with its sidecar, refused when
//!   the two disagree or the graph lacks an output its caller reads; [`output_tensor`]
//!   reads a run's output by name without panicking.
//! - [`test_model`]: builds tiny ONNX graphs in memory, for tests of this and other crates.

pub mod error;
pub mod runtime;
pub mod session;
pub mod sidecar;
pub mod test_model;

pub use error::OnnxError;
pub use runtime::{ORT_VERSION, environment, provision_dylib};
pub use session::{GraphSignature, ModelSession, TensorSignature, output_tensor};
pub use sidecar::{Dim, ElementType, ModelSidecar, TensorSpec};

/// Re-export of the `ort` crate so users run sessions with the same version.
pub use ort;
