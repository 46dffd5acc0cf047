//! Turns TOML/serde errors into [`CoreError::Config`] with line, column, the offending
//! line, and a suggestion for a misspelt key.

use crate::error::CoreError;
use crate::taxonomy::closest;

/// 1-based line and column of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The line holding `offset`, with a caret under it.
fn snippet(text: &str, line: usize, column: usize) -> String {
    let src = text.lines().nth(line - 1).unwrap_or("");
    format!(
        "{line:>5} | {src}\n      | {}^",
        " ".repeat(column.saturating_sub(1))
    )
}

/// Pulls the unknown key and the expected keys out of serde's message
/// "unknown field `x`, expected one of `a`, `b`" (or "expected `a`").
fn suggestion_for(message: &str) -> Option<String> {
    let rest = message.split("unknown field `").nth(1)?;
    let (unknown, expected) = rest.split_once('`')?;
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    closest(unknown, candidates)
}

/// A config error for `origin` from a TOML deserialisation error on `text`.
pub fn config_error(origin: &str, text: &str, err: &toml::de::Error) -> CoreError {
    let (line, column) = err.span().map_or((1, 1), |s| line_column(text, s.start));
    let message = err.message().trim().to_string();
    CoreError::Config {
        origin: origin.to_string(),
        line,
        column,
        suggestion: suggestion_for(&message),
        snippet: snippet(text, line, column),
        message,
    }
}

/// A config error at a known byte span, for checks made after parsing.
pub fn config_error_at(origin: &str, text: &str, offset: usize, message: String) -> CoreError {
    let (line, column) = line_column(text, offset);
    CoreError::Config {
        origin: origin.to_string(),
        line,
        column,
        suggestion: suggestion_for(&message),
        snippet: snippet(text, line, column),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        assert_eq!(line_column(t, 8), (2, 3));
    }

    #[test]
    fn suggestion_from_serde_message() {
        assert_eq!(
            suggestion_for("unknown field `sede`, expected one of `name`, `seed`").as_deref(),
            Some("seed")
        );
        assert_eq!(suggestion_for("unknown field `zzz`, expected `name`"), None);
    }
}
