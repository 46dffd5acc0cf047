//! Shared pieces of the whitespace-separated text files of the layout: numbered lines,
//! finite-number parsing with file/line/token errors, and the float formatting that
//! makes every written `f32` read back bit-exactly.

use crate::error::{DatasetError, Result};
use std::fmt::Write;
use std::path::Path;

/// The non-blank lines of `text` with their 1-based line numbers, split into tokens.
///
/// Blank lines are skipped (a frame without objects has an empty label file, and some
/// exporters end files with an extra newline); `\r` of Windows line ends is whitespace.
pub(crate) fn token_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split_whitespace().collect::<Vec<_>>()))
        .filter(|(_, t)| !t.is_empty())
}

/// Parses token `index` (0-based) of a line as a finite `f32`.
pub(crate) fn finite_f32(path: &Path, line: usize, tokens: &[&str], index: usize) -> Result<f32> {
    let tok = tokens[index];
    match tok.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(DatasetError::parse(
            path,
            line,
            Some(index + 1),
            format!("'{tok}' is not a finite number"),
        )),
        Err(_) => Err(DatasetError::parse(
            path,
            line,
            Some(index + 1),
            format!("'{tok}' is not a number"),
        )),
    }
}

/// Parses `n` consecutive finite floats starting at token `start` (0-based).
pub(crate) fn finite_f32s<const N: usize>(
    path: &Path,
    line: usize,
    tokens: &[&str],
    start: usize,
) -> Result<[f32; N]> {
    let mut out = [0.0; N];
    for (i, v) in out.iter_mut().enumerate() {
        *v = finite_f32(path, line, tokens, start + i)?;
    }
    Ok(out)
}

/// Appends floats separated by single spaces. Rust's `{}` for `f32` prints the shortest
/// decimal that parses back to the same bits, which is what makes the round trip exact.
pub(crate) fn push_floats(out: &mut String, values: &[f32]) {
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        // Writing into a String cannot fail.
        let _ = write!(out, "{v}");
    }
}
