//! The control crate's setup errors (building the controller, reading its settings). The tick
//! itself has no error path: it falls back (`StepStatus::Fallback`).

use mocaman_input::RonError;

/// Why the controller or its settings could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The settings file: unreadable, malformed, or a value out of range, at `file:line:col`
    /// with the quoted line.
    #[error("{0}")]
    Settings(#[from] RonError),
    /// A setting out of range, named by its field (`presets.hold.weights`), when there is no
    /// file to locate it in.
    #[error("field `{field}`: {message}")]
    Field {
        /// The field, as a path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The robot model does not fit the controller (joints, limits, frames).
    #[error("{0}")]
    Model(String),
    /// The solver refused the QP's structure (a programming error, tested).
    #[error("clarabel refused the QP structure")]
    Solver,
}
