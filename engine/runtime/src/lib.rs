//! mocaman-runtime: the robot's software apart from any world, and what both backends share
//! (the simulator's, `mocaman-simrun`, and the robot's, `mocaman-ros2`):
//!
//! - [`software`]: `ControlLoop` (every 1 ms) and `TaskRunner` (every 10 ms), joined by `Copy`
//!   hand-offs;
//! - [`setup`]: the robot's files of a run; [`error`]: the one setup error, [`RunError`];
//! - [`tick`]: a cycle's record; [`track`] and [`summary`]: the run's summary; [`carry`]: the
//!   carry's quality; [`record`] and [`msgs`]: the rosbag2 recording and its messages.
//!
//! Nothing here knows the simulated world or the plots: the ROS 2 build does not link them.

#![allow(clippy::needless_range_loop)]

pub mod carry;
pub mod error;
pub mod monitor;
pub mod msgs;
pub mod record;
pub mod setup;
pub mod software;
pub mod summary;
pub mod tick;
pub mod track;

pub use error::RunError;
pub use setup::{RunOptions, read_robot};
pub use summary::{AxisStats, PhaseSummary, RunSummary};
pub use tick::Tick;
