//! The error type of garvey-dataset. Every variant names the file, and parse errors the
//! 1-based line and, where one token is at fault, the 1-based token.

use std::fmt;
use std::path::PathBuf;

/// Where in a text file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextPosition {
    /// The file.
    pub path: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based whitespace-separated token within the line, when one token is at fault.
    pub token: Option<usize>,
}

impl fmt::Display for TextPosition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.path.display(), self.line)?;
        if let Some(t) = self.token {
            write!(f, ": token {t}")?;
        }
        Ok(())
    }
}

/// Errors from reading or writing a SUN RGB-D-layout dataset.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file the layout requires for this frame is not there.
    #[error("{path}: missing file ({what})")]
    Missing {
        /// The file that was looked for (the first candidate when several are accepted).
        path: PathBuf,
        /// What it should hold, e.g. "calibration".
        what: &'static str,
    },
    /// A file or folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A text file does not follow the layout.
    #[error("{at}: {message}")]
    Parse {
        /// File, line and token.
        at: TextPosition,
        /// What is wrong, in words.
        message: String,
    },
    /// An object class name the taxonomy does not know (and unknown classes are not skipped).
    #[error("{}:{line}: unknown object class '{name}'{}", path.display(), suggestion.as_ref().map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default())]
    UnknownClass {
        /// The label file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The class name given.
        name: String,
        /// The nearest known name.
        suggestion: Option<String>,
    },
    /// An image could not be decoded or encoded.
    #[error("{path}: {message}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// What the codec said.
        message: String,
    },
    /// A value handed to the writer cannot be stored faithfully.
    #[error("frame {id:06}: {message}")]
    InvalidRecord {
        /// The frame id.
        id: u32,
        /// What is wrong.
        message: String,
    },
    /// A configuration file of the reader (a class alias table) is not valid.
    #[error(transparent)]
    Config(#[from] garvey_core::CoreError),
    /// The dataset folder is not usable.
    #[error("{path}: {message}")]
    Layout {
        /// The dataset folder.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl DatasetError {
    /// An I/O error on a path; a missing file becomes [`DatasetError::Missing`].
    pub(crate) fn io(path: impl Into<PathBuf>, what: &'static str, source: std::io::Error) -> Self {
        let path = path.into();
        if source.kind() == std::io::ErrorKind::NotFound {
            DatasetError::Missing { path, what }
        } else {
            DatasetError::Io { path, source }
        }
    }

    /// A parse error at a line, optionally a token.
    pub(crate) fn parse(
        path: impl Into<PathBuf>,
        line: usize,
        token: Option<usize>,
        message: impl Into<String>,
    ) -> Self {
        DatasetError::Parse {
            at: TextPosition {
                path: path.into(),
                line,
                token,
            },
            message: message.into(),
        }
    }
}

/// Results of this crate.
pub type Result<T, E = DatasetError> = std::result::Result<T, E>;
