//! Diagnostics: every load error names the file, line and column, quotes the source line, and
//! suggests a fix where there is a likely one.
//!
//! The renderer is a few lines of our own rather than a crate (codespan-reporting, ariadne): one
//! fixed, colourless format that tests compare as text and that editors parse as `file:line:col`.

use crate::ron_reader::Pos;
use std::fmt;

/// One error in a task file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// The file, as given.
    pub file: String,
    /// Where.
    pub pos: Pos,
    /// What is wrong.
    pub message: String,
    /// The source line at `pos` (without its newline).
    pub source_line: String,
    /// A suggested fix.
    pub help: Option<String>,
    /// Further context (e.g. the include chain).
    pub note: Option<String>,
}

impl Diagnostic {
    /// A diagnostic at `pos` in `src`.
    pub fn new(file: &str, src: &str, pos: Pos, message: impl Into<String>) -> Self {
        let source_line = src
            .lines()
            .nth(pos.line.saturating_sub(1) as usize)
            .unwrap_or("")
            .to_string();
        Self {
            file: file.to_string(),
            pos,
            message: message.into(),
            source_line,
            help: None,
            note: None,
        }
    }
    /// A diagnostic about a whole file (or a folder), at 1:1, with no excerpt.
    pub fn without_source(file: &str, message: impl Into<String>) -> Self {
        Self::new(
            file,
            "",
            Pos {
                line: 1,
                col: 1,
                offset: 0,
            },
            message,
        )
    }
    /// With a suggestion.
    pub fn help(mut self, h: impl Into<String>) -> Self {
        self.help = Some(h.into());
        self
    }
    /// With a note.
    pub fn note(mut self, n: impl Into<String>) -> Self {
        self.note = Some(n.into());
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: error: {}",
            self.file, self.pos.line, self.pos.col, self.message
        )?;
        let num = self.pos.line.to_string();
        let pad = " ".repeat(num.len());
        // Nothing to quote for a whole-file error, or a file whose text is not shown.
        if !self.source_line.is_empty() {
            let line: String = self.source_line.chars().take(160).collect();
            write!(f, "\n{pad} |\n{num} | {line}\n")?;
            let caret: String = self
                .source_line
                .chars()
                .take(self.pos.col.saturating_sub(1) as usize)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            // Underline the token at the position: a name, a number or a quoted string.
            let rest: Vec<char> = self
                .source_line
                .chars()
                .skip(self.pos.col.saturating_sub(1) as usize)
                .collect();
            let len = match rest.first() {
                Some('"') => rest
                    .iter()
                    .skip(1)
                    .position(|c| *c == '"')
                    .map_or(1, |i| i + 2),
                Some(c) if c.is_alphanumeric() || *c == '_' || *c == '-' || *c == '.' => rest
                    .iter()
                    .take_while(|c| c.is_alphanumeric() || **c == '_' || **c == '-' || **c == '.')
                    .count(),
                _ => 1,
            };
            write!(f, "{pad} | {caret}{}", "^".repeat(len.clamp(1, 80)))?;
        }
        if let Some(n) = &self.note {
            write!(f, "\n{pad} = note: {n}")?;
        }
        if let Some(h) = &self.help {
            write!(f, "\n{pad} = help: {h}")?;
        }
        Ok(())
    }
}

/// Levenshtein distance (case-insensitive), for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The closest candidates to `name` (at most 3, within a third of the length, at least 2).
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let limit = (name.chars().count() / 3).max(2);
    let mut scored: Vec<(usize, &str)> = candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= limit || c.to_lowercase().contains(&name.to_lowercase()))
        .collect();
    scored.sort();
    scored.dedup_by(|a, b| a.1 == b.1);
    scored.into_iter().take(3).map(|(_, c)| c).collect()
}

/// "did you mean `a` or `b`?" or None.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let s = suggest(name, candidates);
    if s.is_empty() {
        None
    } else {
        let list: Vec<String> = s.iter().map(|c| format!("`{c}`")).collect();
        Some(format!("did you mean {}?", list.join(" or ")))
    }
}

/// Unit suffixes of parameter names and their factor to the SI unit of a sibling suffix.
const UNIT_SUFFIXES: &[(&str, &str, f64)] = &[
    ("_ms", "_s", 1e-3),
    ("_us", "_s", 1e-6),
    ("_min", "_s", 60.0),
    ("_mm", "_m", 1e-3),
    ("_cm", "_m", 1e-2),
    ("_deg", "_rad", std::f64::consts::PI / 180.0),
    ("_mm_per_s", "_m_per_s", 1e-3),
    ("_cm_per_s", "_m_per_s", 1e-2),
    ("_deg_per_s", "_rad_per_s", std::f64::consts::PI / 180.0),
    ("_kg", "_kg", 1.0),
    ("_g", "_kg", 1e-3),
    ("_n_per_mm", "_n_per_m", 1e3),
];

/// If `given` is a known parameter written with another unit (`timeout_ms` for `timeout_s`), the
/// parameter meant and the factor that converts the given value.
pub fn unit_mismatch<'a>(
    given: &str,
    params: impl IntoIterator<Item = &'a str>,
) -> Option<(&'a str, f64)> {
    let params: Vec<&str> = params.into_iter().collect();
    // Longest suffix first: `_n_per_mm` before `_mm`.
    let mut suffixes: Vec<&(&str, &str, f64)> = UNIT_SUFFIXES.iter().collect();
    suffixes.sort_by_key(|s| std::cmp::Reverse(s.0.len()));
    for (from, to, factor) in suffixes {
        if let Some(stem) = given.strip_suffix(from) {
            let want = format!("{stem}{to}");
            if let Some(p) = params.iter().find(|p| **p == want) {
                return Some((p, *factor));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions() {
        assert_eq!(
            suggest("Aproach", ["Approach", "Clamp", "MoveTo"]),
            vec!["Approach"]
        );
        assert_eq!(
            unit_mismatch("timeout_ms", ["timeout_s"]),
            Some(("timeout_s", 1e-3))
        );
        assert_eq!(
            unit_mismatch("max_speed_mm_per_s", ["max_speed_m_per_s"]).map(|x| x.0),
            Some("max_speed_m_per_s")
        );
    }
}
