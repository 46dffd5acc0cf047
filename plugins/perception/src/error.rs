//! Errors of the perception pipeline. Every variant says which input, file or field was wrong.

use std::path::PathBuf;

/// What can go wrong between a camera frame and fused objects.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// An image buffer does not have the size its header claims.
    #[error("{what}: expected {expected} bytes for {width}x{height} {encoding}, got {actual}")]
    ImageSize {
        /// Which image ("rgb", "depth").
        what: &'static str,
        /// Declared width, pixels.
        width: u32,
        /// Declared height, pixels.
        height: u32,
        /// Expected encoding ("rgb8", "32FC1").
        encoding: &'static str,
        /// Bytes (or values) expected.
        expected: usize,
        /// Bytes (or values) present.
        actual: usize,
    },
    /// An image has an encoding the pipeline cannot read.
    #[error("unsupported image encoding `{encoding}` for {what}; expected one of {expected}")]
    Encoding {
        /// Which image.
        what: &'static str,
        /// What arrived.
        encoding: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// Camera intrinsics that cannot project anything.
    #[error("invalid camera intrinsics: {0}")]
    Intrinsics(String),
    /// A model output does not have the shape the decoder needs.
    #[error("model output `{name}`: {message}")]
    ModelOutput {
        /// Output name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration value is out of range.
    #[error("{origin}: {message}")]
    Config {
        /// Where the value came from (file, field).
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A data file is malformed (names the file and, where known, the line).
    #[error("{}: {message}", path.display())]
    Data {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A model file could not be loaded or run.
    #[error("model {}: {message}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl PerceptionError {
    /// An I/O error on a path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
