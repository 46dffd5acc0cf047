//! Errors of model provisioning and loading. Every variant names the file it is about.

use std::path::PathBuf;

/// What can go wrong finding ONNX Runtime or loading a model.
#[derive(Debug, thiserror::Error)]
pub enum OnnxError {
    /// ONNX Runtime could not be found, downloaded or loaded.
    #[error("ONNX Runtime {version}: {message}")]
    Runtime {
        /// The pinned version.
        version: &'static str,
        /// What happened and what to do about it.
        message: String,
    },
    /// A library file does not have the pinned checksum.
    #[error(
        "{}: sha256 {actual} does not match the pinned {expected} (ONNX Runtime {version}); \
         delete it or point ORT_DYLIB_PATH at a genuine libonnxruntime.so.{version}",
        path.display()
    )]
    Checksum {
        /// The file.
        path: PathBuf,
        /// The pinned version.
        version: &'static str,
        /// Pinned sha256, hex.
        expected: String,
        /// Measured sha256, hex.
        actual: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A sidecar is not valid TOML or misses a field.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Sidecar {
        /// The sidecar file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The model file exists but ONNX Runtime cannot load it.
    #[error("{}: not a loadable ONNX model: {message}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// ONNX Runtime's message.
        message: String,
    },
    /// The sidecar and the graph disagree.
    #[error("{} does not match its sidecar {}: {}", model.display(), sidecar.display(), problems.join("; "))]
    Mismatch {
        /// The model file.
        model: PathBuf,
        /// The sidecar file.
        sidecar: PathBuf,
        /// Every disagreement found.
        problems: Vec<String>,
    },
    /// The graph lacks an output that the code loading it reads (checked at load, so a
    /// model without it is refused before a mission starts rather than mid-run).
    #[error(
        "{}: has no output {}, which garvey reads from this model (its outputs: {})",
        model.display(),
        quoted(missing),
        quoted(present)
    )]
    MissingOutputs {
        /// The model file.
        model: PathBuf,
        /// The outputs read but absent.
        missing: Vec<String>,
        /// The outputs the graph has.
        present: Vec<String>,
    },
    /// Running a model failed.
    #[error("{}: inference failed: {message}", path.display())]
    Inference {
        /// The model file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
}

fn quoted(names: &[String]) -> String {
    if names.is_empty() {
        return "none".into();
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl OnnxError {
    /// An I/O error about `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
