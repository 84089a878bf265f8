//! mocaman-ros2: the robot backend through ROS 2 (the only crate that knows ROS 2).
//!
//! - [`config`]: every topic's name, type and QoS, the domain id (`ROS_DOMAIN_ID` honoured), the
//!   arm's joint names, the gesture codes, the staleness and the control trigger, from a RON file
//!   with defaults that match the drivers (read as every RON file of mocaman is: errors at
//!   `file:line:col`).
//! - [`inputs`]: each incoming message validated and mapped (joint states by name, not by order;
//!   non-finite values, wrong lengths, unknown joints, stale or out-of-order stamps rejected), with
//!   a counter per topic and reason. Pure functions: tested without DDS.
//! - [`wire`]: the bounded decoding of the inputs.
//! - [`link`]: the DDS side (ros2-client): the subscriptions and publications of the
//!   configuration, drained through [`inputs`].
//! - [`backend`]: `mocaman run --backend ros2`: the control loop, its threads, its clocks and its
//!   report.
//! - [`diagnostics`]: the tree's status changes, its description and the backend's health as
//!   ROS 2 diagnostics (`diagnostic_msgs/DiagnosticArray`).
//! - [`error`]: the crate's one error, [`Ros2Error`].

pub mod backend;
pub mod config;
pub mod diagnostics;
pub mod error;
pub mod inputs;
pub mod link;
pub mod wire;

pub use config::Ros2Config;
pub use error::Ros2Error;
pub use inputs::{Counters, Reject};
