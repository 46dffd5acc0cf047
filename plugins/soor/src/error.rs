//! Errors of the SOOR crate. Every variant says which file, line or field it is about.

use std::path::PathBuf;

/// What can go wrong reading scenes, loading models or classifying.
#[derive(Debug, thiserror::Error)]
pub enum SoorError {
    /// A dataset file could not be read or parsed (file:line in the message).
    #[error(transparent)]
    Dataset(#[from] garvey_dataset::DatasetError),
    /// ONNX Runtime or a model/sidecar problem.
    #[error(transparent)]
    Onnx(#[from] garvey_onnx::OnnxError),
    /// A model's sidecar does not fit this taxonomy or this code.
    #[error("{}: {message}", path.display())]
    Model {
        /// The sidecar or model file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A scene or box that cannot be encoded.
    #[error("{origin}: {message}")]
    Invalid {
        /// Where it came from (file:line, entity, ...).
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// File I/O.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
