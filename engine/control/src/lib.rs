//! MOCA's whole-body impedance controller (Kim et al. 2020, eq. 1-7; docs/controller.md): the
//! block-diagonal whole-body inertia with the base's virtual admittance, Cartesian impedance with
//! orientation error on SO(3), the weighted dynamically consistent inverse, the soft null space,
//! and the safety limits as a QP solved by clarabel.
//!
//! Files: `command.rs` (what a tick takes and gives), `controller.rs` (the controller and its
//! step's stages), `gains.rs` (the presets and their ramps), `limits.rs` (the robot's limits and
//! a tick's bounds), `base.rs` (the base's plan and command), `qp.rs` (the QP: its layout, its
//! fill, the active-set path and clarabel), `weighted.rs` (the weighted inverse), `config.rs`
//! (the settings file), `trajectory.rs` (the quintic), `error.rs`; `diagnostics.rs` (test hooks,
//! feature `diagnostics` only).

// Numerical code indexes several arrays by the same joint index; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

mod base;
pub mod command;
mod cone_set;
pub mod config;
pub mod controller;
#[cfg(feature = "diagnostics")]
mod diagnostics;
pub mod error;
mod gains;
mod limits;
mod linalg;
mod qp;
#[cfg(feature = "diagnostics")]
mod recorded;
pub mod trajectory;
pub mod weighted;

pub use command::{
    ActiveLimits, Command, ControlInput, FallbackReason, Gains, Goal, Preset, Reference, StepStatus,
};
pub use config::{ControllerConfig, GainRate, Presets, PriorityPreset};
pub use controller::{WholeBodyController, inputs_finite};
#[cfg(feature = "diagnostics")]
pub use diagnostics::{ReferenceAnswer, cone_set_failures};
pub use error::ControlError;
pub use gains::{Ramp, preset_for, preset_of};
#[cfg(feature = "diagnostics")]
pub use qp::DenseQp;
#[cfg(feature = "diagnostics")]
pub use recorded::{record_inputs, take_recorded_inputs};
pub use trajectory::{QuinticLimits, QuinticPose};
pub use weighted::{NA, NB, NV, WeightedInverse, weighted_inverse};
