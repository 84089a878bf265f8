//! Writing what a verb prints, without panicking when the output is closed or full.
//!
//! `println!` panics (exit 101) when standard output is a closed pipe or a full device; every verb
//! prints through here instead, and a write error becomes a message on standard error (if that
//! still works) and exit code 2. [`Failed`] is how a verb ended, and so the exit code.

use std::io::Write;

/// Write `text` and a line break to standard output, and flush (a full device reports at the
/// flush).
pub fn stdout_line(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")
        .and_then(|()| out.flush())
        .map_err(|e| format!("cannot write to standard output: {e}"))
}

/// Write `text` and a line break to standard error; false when that fails too.
pub fn stderr_line(text: &str) -> bool {
    let mut err = std::io::stderr().lock();
    writeln!(err, "{text}").and_then(|()| err.flush()).is_ok()
}

/// How a verb ended, and so the exit code (README, "Exit codes").
pub enum Failed {
    /// `check` or `verify` read the files and found errors: exit 1.
    Findings(String),
    /// The verb could not do its job (bad input, options, files, output), or `run`'s task did
    /// not succeed: exit 2. `report` (the run's summary) goes to standard output first.
    Error {
        /// What to print on standard output first (a run's summary), if anything.
        report: Option<String>,
        /// The message, on standard error.
        message: String,
    },
}

impl From<String> for Failed {
    fn from(message: String) -> Self {
        Failed::Error {
            report: None,
            message,
        }
    }
}
