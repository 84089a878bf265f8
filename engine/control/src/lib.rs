//! MOCA's whole-body impedance controller (Kim et al. 2020, eq. 1-7; SPEC.md section 2): the
//! block-diagonal whole-body inertia with the base's virtual admittance, Cartesian impedance with
//! orientation error on SO(3), the weighted dynamically consistent inverse, the soft null space, and
//! the safety limits as a QP solved by clarabel. The equations are in `docs/controller.md`.

// Numerical code indexes several arrays by the same joint index; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod controller;
pub mod qp;
pub mod trajectory;
pub mod weighted;

pub use config::{ControllerConfig, GainRate, Presets, PriorityPreset};
pub use controller::{
    ActiveLimits, Command, ControlInput, FallbackReason, Gains, Goal, Preset, Reference,
    StepStatus, WholeBodyController, preset_of,
};
pub use trajectory::{QuinticLimits, QuinticPose};
pub use weighted::{NA, NB, NV, WeightedInverse, weighted_inverse};
