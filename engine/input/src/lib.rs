//! mocaman-input: reading what users write, for every loader of the project.
//!
//! - [`source`]: a named file read only if it is a regular file, within a size limit enforced on
//!   the stream, as UTF-8 with the byte-order mark removed.
//! - [`ron_reader`]: RON keeping the position of every value (the `ron` crate's data model drops
//!   them), for the task loader and for locating a bad value in any RON file.
//! - [`diag`]: the task loader's [`Diagnostic`] (`file:line:col`, the quoted line with a caret, a
//!   suggestion) and its helpers (edit distance, "did you mean", unit mismatches).
//! - [`ron_file`]: the one reader of RON input files read with serde (the robot configuration,
//!   the controller settings, the scenarios, the ROS 2 configuration): every error a
//!   [`RonError`] at `file:line:col` with the
//!   quoted line, a value out of range located at its field.
//!
//! Nothing here knows of robots or trees; every crate that reads a file depends on this one.

pub mod diag;
pub mod ron_file;
pub mod ron_reader;
pub mod source;

pub use diag::Diagnostic;
pub use ron_file::RonError;
