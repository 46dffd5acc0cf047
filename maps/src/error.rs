//! Errors of map and rooms files; each names the file and, where there is one, the field,
//! the line or the room.

use std::path::PathBuf;

/// Why a map or rooms file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be read or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not valid YAML or TOML, or a field has the wrong type or is missing.
    #[error("{}{}: {message}", .path.display(), location(*.line, *.column))]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line, when the parser gives one.
        line: Option<usize>,
        /// 1-based column, when the parser gives one.
        column: Option<usize>,
        /// The parser's message.
        message: String,
    },
    /// A field parsed but its value is not usable.
    #[error("{}: field `{field}`: {message}", .path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The map's `image` names a file that does not exist.
    #[error("{}: field `image`: image file {} does not exist", .yaml.display(), .image.display())]
    MissingImage {
        /// The map's YAML file.
        yaml: PathBuf,
        /// The image path, resolved against the YAML's folder.
        image: PathBuf,
    },
    /// The image could not be decoded, or has no pixels.
    #[error("{}: {message}", .path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// One room of a rooms file is not usable.
    #[error("{}: room {index}: field `{field}`: {message}", .path.display())]
    Room {
        /// The rooms file.
        path: PathBuf,
        /// 0-based index of the `[[room]]` table.
        index: usize,
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
}

/// ":line:column", ":line" or nothing.
fn location(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_line_and_field() {
        let e = MapError::Syntax {
            path: "m.yaml".into(),
            line: Some(3),
            column: Some(7),
            message: "bad".into(),
        };
        assert_eq!(e.to_string(), "m.yaml:3:7: bad");
        let e = MapError::Room {
            path: "r.toml".into(),
            index: 2,
            field: "polygon",
            message: "2 vertices".into(),
        };
        assert_eq!(e.to_string(), "r.toml: room 2: field `polygon`: 2 vertices");
    }
}
