//! Writing what a verb prints, without panicking when the output is closed or full.
//!
//! `println!` panics (exit 101) when standard output is a closed pipe or a full device; every verb
//! prints through here instead, and a write error becomes a message on standard error (if that
//! still works) and exit code 2.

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
