//! The error type of garvey-core. Every variant says where the problem is: a file with
//! line and column, a field, a class name or a plugin name.

use std::path::{Path, PathBuf};

/// Errors from loading configuration, taxonomies and plugins.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A configuration file is malformed.
    #[error("{origin}:{line}:{column}: {message}{}\n{snippet}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    Config {
        /// The file, or what the text came from.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
        /// The key that was probably meant, for a misspelt one.
        suggestion: Option<String>,
        /// The offending line with a caret under the column.
        snippet: String,
    },
    /// A file parses but says something impossible.
    #[error("{origin}: {message}")]
    Invalid {
        /// The file or field.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// An object or scene class name the taxonomy does not know.
    #[error("unknown {kind} class `{name}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    UnknownClass {
        /// "object" or "scene".
        kind: &'static str,
        /// The name given.
        name: String,
        /// The nearest known name.
        suggestion: Option<String>,
    },
    /// A mission names a plugin that no registry knows.
    #[error("unknown {role} plugin `{name}`; known {role} plugins: {}", if known.is_empty() { "none".to_string() } else { known.join(", ") })]
    UnknownPlugin {
        /// The slot it was asked for (perception, planner, ...).
        role: String,
        /// The name given.
        name: String,
        /// Names registered for that role.
        known: Vec<String>,
    },
    /// A plugin refused its settings or failed to build.
    #[error("plugin `{plugin}`: {message}")]
    Plugin {
        /// The plugin.
        plugin: String,
        /// Why.
        message: String,
    },
}

impl CoreError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
