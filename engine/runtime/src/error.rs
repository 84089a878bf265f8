//! The runtime's one setup error ([`RunError`]): what a run could not set up, and where; and the
//! recording's ([`RecordError`]). The loops themselves have no error path (the controller falls
//! back, the supervisor faults).

use mocaman_control::ControlError;
use mocaman_input::{Diagnostic, RonError};
use mocaman_robot::ModelError;
use mocaman_safety::ParamsError;

/// Why a run could not be set up (either backend).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The task file does not load: every diagnostic (`file:line:col`, the quoted line with a
    /// caret), a blank line between two.
    #[error("{}", join(.0))]
    Task(Vec<Diagnostic>),
    /// A checked task's leaves could not be built: each reason, one a line.
    #[error("{}", .0.join("\n"))]
    Leaves(Vec<String>),
    /// The robot's description or configuration (the URDF, `moca.ron`), or a frame it names:
    /// at `file:line:col` where a file is involved.
    #[error("{0}")]
    Robot(#[from] ModelError),
    /// The controller's settings (`controller.ron`, at `file:line:col`), or a robot that the
    /// controller does not fit.
    #[error("{0}")]
    Control(#[from] ControlError),
    /// The supervisor's settings (a field out of range).
    #[error("{0}")]
    Supervisor(#[from] ParamsError),
    /// Another RON input of the run (a scenario): at `file:line:col` with the quoted line.
    #[error("{0}")]
    Input(#[from] RonError),
    /// The recording (the bag's folder or a file in it).
    #[error("{0}")]
    Record(#[from] RecordError),
}

fn join(ds: &[Diagnostic]) -> String {
    ds.iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("\n\n")
}

/// Why the recording failed: the bag's folder or file, and what.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The folder given exists and holds files: it is never overwritten.
    #[error("`{0}` exists and is not empty: choose another --out")]
    NotEmpty(String),
    /// A file of the bag could not be created or written.
    #[error("recording `{path}`: {what}: {message}")]
    Io {
        /// The folder or the file.
        path: String,
        /// What was being done.
        what: &'static str,
        /// The cause (the OS's or the MCAP writer's).
        message: String,
    },
    /// A write after the last file was closed.
    #[error("the recording is closed")]
    Closed,
    /// A topic index that `Recorder::add_topic` did not give.
    #[error("no topic {0} in the recording")]
    NoTopic(usize),
    /// A message that does not encode as CDR.
    #[error("a message does not encode as CDR: {0}")]
    Encode(#[from] cdr_encoding::Error),
}
