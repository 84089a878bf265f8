//! mocaman-runtime: the loop that runs a task tree against the simulator (`sim_run`), and what a
//! run leaves behind: the summary, the recording and the plots.

#![allow(clippy::needless_range_loop)]

pub mod carry;
pub mod msgs;
pub mod plot;
pub mod record;
pub mod sim_run;
pub mod software;
pub mod summary;
pub mod track;

pub use sim_run::{RunError, RunOptions, SimRun, Tick};
pub use summary::{AxisStats, PhaseSummary, RunSummary};
