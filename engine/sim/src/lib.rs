//! mocaman-sim: the embedded simulator. `scenario` reads a scenario file; `world` steps
//! the robot, the hand and objects, the worker and the sensors at 1 kHz; `human` is the worker's
//! wrist and its coupling to the interface. Deterministic: the same scenario and seed give the same
//! trajectory bit for bit (one seeded ChaCha8 stream, fixed step, no clock, no threads).

// Physics code indexes several arrays by the same joint or axis index.
#![allow(clippy::needless_range_loop)]

pub mod human;
pub mod scenario;
pub mod world;

pub use scenario::{DrivenStep, Scenario, ScenarioError};
pub use world::{Actuation, Sensors, SimSettings, Truth, World};
