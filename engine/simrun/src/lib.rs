//! mocaman-simrun: a task run in the simulator, the first of the two backends (the robot's is
//! `mocaman-ros2`): [`run`] drives the robot's software (`mocaman-runtime`) against the
//! simulated world (`mocaman-sim`) in one thread, [`replay`] drives one by a trace (a model
//! checker's counterexample), and [`plot`] draws the run's figures. Its
//! setup errors are the runtime's [`RunError`].

#![allow(clippy::needless_range_loop)]

pub mod plot;
pub mod replay;
pub mod run;

pub use mocaman_runtime::RunError;
pub use run::{CARRY_WINDOW_S, SimRun, TREE_EVERY, simulated_world};
