//! mocaman-ros2: the ROS 2 link of the robot backend (issue 8, in progress).
//!
//! - [`config`]: every topic's name, type and QoS, the domain id (`ROS_DOMAIN_ID` honoured), the
//!   arm's joint names and the gesture codes, from a RON file with defaults that match the drivers.
//! - [`inputs`]: each incoming message validated and mapped (joint states by name, not by order;
//!   non-finite values, wrong lengths, unknown joints, stale or out-of-order stamps rejected), with
//!   a counter per topic and reason. Pure functions: tested without DDS.
//! - [`link`]: the DDS side (ros2-client): the subscriptions and publications of the
//!   configuration, drained through [`inputs`].

pub mod backend;
pub mod config;
pub mod inputs;
pub mod link;
pub mod wire;

pub use config::Ros2Config;
pub use inputs::{Counters, Reject};
