//! The one reader of RON input files read with serde: the robot configuration
//! (`robots/moca/moca.ron`), the controller settings (`robots/moca/controller.ron`), the
//! scenarios (`tasks/*.scenario.ron`) and the ROS 2 configuration (`mocaman-ros2`'s
//! `Ros2Config`). A file is read as [`crate::source`] reads it; every error
//! is a [`RonError`] in the task loader's shape: `file:line:col: what`, then the quoted line with a
//! caret under the place. A syntax or type error is placed where `ron` stopped (with the name of a
//! look-alike character found there: a typographic quote, a Cyrillic letter); a value out of range
//! is placed at the value itself, located with [`crate::ron_reader`]'s positions.

use crate::diag::Diagnostic;
use crate::ron_reader::{self, Pos};
use crate::source;
use serde::de::DeserializeOwned;
use std::path::Path;

/// A RON input file's error: where and what.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RonError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The file.
        path: String,
        /// Why (the OS error, not a regular file, too large, not UTF-8).
        message: String,
    },
    /// RON syntax or type error.
    #[error("{path}:{line}:{col}: {message}{excerpt}")]
    Parse {
        /// The file.
        path: String,
        /// Line.
        line: usize,
        /// Column.
        col: usize,
        /// What.
        message: String,
        /// The quoted line with a caret (empty when there is none), starting with a line break.
        excerpt: String,
    },
    /// A value out of its range.
    #[error("{path}:{line}:{col}: `{field}`: {message}{excerpt}")]
    Invalid {
        /// The file.
        path: String,
        /// Line of the value (or of its nearest written parent, for a defaulted one).
        line: usize,
        /// Column.
        col: usize,
        /// The field, as a path (`human.path[1].t_s`).
        field: String,
        /// What.
        message: String,
        /// The quoted line with a caret, starting with a line break.
        excerpt: String,
    },
}

/// The quoted source line with a caret under `line:col`, as the task loader prints it.
pub fn excerpt(path: &str, text: &str, line: usize, col: usize) -> String {
    let pos = Pos {
        line: line as u32,
        col: col as u32,
        offset: 0,
    };
    let rendered = Diagnostic::new(path, text, pos, "").to_string();
    match rendered.split_once('\n') {
        Some((_, rest)) => format!("\n{rest}"),
        None => String::new(),
    }
}

/// A range error at `field` (a path: `presets.hold.weights[3]`), located in `text`, the file's
/// own text (`""`: at 1:1, without a quote).
pub fn invalid(path: &str, text: &str, field: &str, message: impl Into<String>) -> RonError {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let pos = ron_reader::parse_positions(text)
        .map(|v| v.locate(field))
        .unwrap_or(Pos {
            line: 1,
            col: 1,
            offset: 0,
        });
    let (line, col) = (pos.line as usize, pos.col as usize);
    RonError::Invalid {
        path: path.to_string(),
        line,
        col,
        field: field.to_string(),
        message: message.into(),
        excerpt: excerpt(path, text, line, col),
    }
}

/// The text of the file at `path`: a regular file of at most `limit` bytes, UTF-8 (a byte-order
/// mark removed).
pub fn read_text(path: &Path, limit: usize) -> Result<String, RonError> {
    source::read_text(path, limit).map_err(|e| RonError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Parse RON text into `T` (`path` names it in errors; a byte-order mark is skipped).
pub fn parse<T: DeserializeOwned>(path: &str, text: &str) -> Result<T, RonError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    ron::from_str(text).map_err(|e| {
        let (line, col) = (e.span.start.line, e.span.start.col);
        // A look-alike character where ron stopped (a typographic quote, a Cyrillic letter).
        let hint = text
            .lines()
            .nth(line.saturating_sub(1))
            .and_then(|l| {
                l.chars()
                    .skip(col.saturating_sub(1))
                    .find(|c| !c.is_ascii_whitespace())
            })
            .and_then(ron_reader::lookalike_hint)
            .map_or(String::new(), |h| format!(" {h}"));
        RonError::Parse {
            path: path.to_string(),
            line,
            col,
            message: format!("{}{hint}", e.code),
            excerpt: excerpt(path, text, line, col),
        }
    })
}

/// Read the file at `path` (at most `limit` bytes) and parse it into `T`; the text is returned
/// too, to locate range errors in it ([`invalid`]).
pub fn read<T: DeserializeOwned>(path: &Path, limit: usize) -> Result<(T, String), RonError> {
    let text = read_text(path, limit)?;
    let value = parse(&path.display().to_string(), &text)?;
    Ok((value, text))
}

/// A value's check: `Err((field, message))` names the first bad field as a path
/// (`presets.hold.weights[3]`) and says what is wrong.
pub type Check<'a, T> = &'a dyn Fn(&T) -> Result<(), (String, String)>;

/// [`read`], then `check` the value: a bad field placed at its value in the file.
pub fn read_checked<T: DeserializeOwned>(
    path: &Path,
    limit: usize,
    check: Check<'_, T>,
) -> Result<T, RonError> {
    let (value, text) = read(path, limit)?;
    placed(&path.display().to_string(), &text, value, check)
}

/// [`parse`], then `check` the value: a bad field placed at its value in `text`.
pub fn parse_checked<T: DeserializeOwned>(
    path: &str,
    text: &str,
    check: Check<'_, T>,
) -> Result<T, RonError> {
    let value = parse(path, text)?;
    placed(path, text, value, check)
}

fn placed<T>(path: &str, text: &str, value: T, check: Check<'_, T>) -> Result<T, RonError> {
    match check(&value) {
        Ok(()) => Ok(value),
        Err((field, message)) => Err(invalid(path, text, &field, message)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Settings {
        gain: f64,
        weights: [f64; 2],
    }

    #[test]
    fn a_type_error_is_placed_and_quoted() {
        let e = parse::<Settings>("s.ron", "(\n  gain: \"high\",\n  weights: (1, 2),\n)")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.ron:2:8: Expected float"), "{e}");
        assert!(e.contains("\n2 |   gain: \"high\","), "{e}");
        assert!(e.contains("^"), "{e}");
    }

    #[test]
    fn a_range_error_is_placed_at_its_value() {
        let text = "(\n  gain: 1.0,\n  weights: (1.0, -2.0),\n)";
        let e = invalid("s.ron", text, "weights[1]", "must be > 0").to_string();
        assert!(
            e.starts_with("s.ron:3:18: `weights[1]`: must be > 0"),
            "{e}"
        );
        assert!(
            e.contains("3 |   weights: (1.0, -2.0),\n  |                  ^^^^"),
            "{e}"
        );
    }

    #[test]
    fn a_look_alike_is_named() {
        let e = parse::<Settings>("s.ron", "(gain: \u{201c}1\u{201d}, weights: (1, 2))")
            .unwrap_err()
            .to_string();
        assert!(e.contains("U+201C"), "{e}");
    }
}
