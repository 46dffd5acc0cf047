//! Errors of recording and replay, naming the file and what went wrong.

use std::path::PathBuf;

/// What can go wrong writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be opened, written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP library refused something.
    #[error("{}: MCAP: {message}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What it said.
        message: String,
    },
    /// A message could not be encoded or decoded.
    #[error("CDR: {0}")]
    Cdr(String),
    /// Not an MCAP file at all.
    #[error("{}: not an MCAP file ({why})", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The recorder was already finished.
    #[error("the recording is already finished")]
    Finished,
}

impl From<garvey_ros_msgs::cdr::CdrError> for RecordError {
    fn from(e: garvey_ros_msgs::cdr::CdrError) -> Self {
        RecordError::Cdr(e.0)
    }
}

impl RecordError {
    pub(crate) fn mcap(path: &std::path::Path, e: mcap::McapError) -> Self {
        RecordError::Mcap {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}
