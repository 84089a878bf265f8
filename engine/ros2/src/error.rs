//! The ROS 2 crate's one error ([`Ros2Error`]): its configuration (at `file:line:col`), the
//! run's setup (the runtime's [`RunError`]), the DDS entities, the start-up and the threads.

use mocaman_input::RonError;
use mocaman_runtime::RunError;
use mocaman_runtime::record::RecordError;
use mocaman_safety::ParamsError;

/// Why the ROS 2 link or a run on the robot could not start, or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The ROS 2 configuration file: unreadable, malformed, or a value out of range, at
    /// `file:line:col` with the quoted line.
    #[error("{0}")]
    Config(#[from] RonError),
    /// A value out of range in a configuration built in code (a file's is a [`RonError`]).
    #[error("field `{field}`: {message}")]
    Field {
        /// The field, as a path (`topics.wrench.name`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// `ROS_DOMAIN_ID` is not a domain id.
    #[error("ROS_DOMAIN_ID=`{0}` is not a domain id (0..=232)")]
    Domain(String),
    /// The run's setup: the task, the robot, the controller's or the supervisor's settings.
    #[error("{0}")]
    Setup(#[from] RunError),
    /// The configuration's clock policy as the supervisor's settings.
    #[error("staleness: {0}")]
    Staleness(ParamsError),
    /// The bag.
    #[error("{0}")]
    Record(#[from] RecordError),
    /// A DDS entity (participant, node, topic, subscription, publisher) or a publication.
    #[error("DDS: {what}: {message}")]
    Dds {
        /// The entity, with its topic.
        what: String,
        /// RustDDS's or ros2-client's error.
        message: String,
    },
    /// The control loop could not wait on the joint states' subscription.
    #[error("cannot wait on {topic}: {message}")]
    Wait {
        /// The joint states' topic.
        topic: String,
        /// The OS's error.
        message: String,
    },
    /// The start-up timed out (nothing was commanded): what was missing.
    #[error(
        "start-up: {why} after {timeout_s} s (control.startup_timeout_s); nothing was commanded; rejected so far: {rejected}"
    )]
    Startup {
        /// No data on which topics, no subscriber on which.
        why: String,
        /// `control.startup_timeout_s`.
        timeout_s: f64,
        /// The counters of the inputs by then.
        rejected: String,
    },
    /// Ctrl-C before every input had fresh data (nothing was commanded).
    #[error("interrupted before the robot's data arrived")]
    InterruptedAtStartup,
    /// One of the run's threads panicked (a bug: reported, not propagated).
    #[error("the {0}'s thread panicked")]
    Panicked(&'static str),
}

/// A DDS error on `what` (its `Debug` form: RustDDS's errors have no `Display`).
pub(crate) fn dds<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> Ros2Error {
    move |e| Ros2Error::Dds {
        what: what.into(),
        message: format!("{e:?}"),
    }
}
