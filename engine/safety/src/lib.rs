//! The trusted safety supervisor of MOCA-MAN (docs/spec.md §Safety): the mode machine (autonomous,
//! conjoined with arm or base priority, hold, fault), the clamp-capacity thresholds, the sensor
//! watchdogs and the 3 s hold, and the same safety properties as a run-time [`monitor`].
//!
//! No dependency on the solver or on any task file; no clock, no IO, no allocation per tick.

pub mod monitor;
pub mod supervisor;

pub use monitor::{SafetyMonitor, Violation};
pub use supervisor::{
    EndReason, Event, FaultKind, Mode, MotionPermission, ParamsError, Priority, Refusal, Request,
    SensorSample, SupervisorConfig, SupervisorInput, SupervisorParams, SupervisorState, Verdict,
};
