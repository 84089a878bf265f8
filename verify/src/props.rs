//! The properties the model checker decides: the task's written properties (the library's
//! defaults, the task file's own; `mocaman-props`, whose evaluator the run-time monitor and the
//! simulation search share) and the three reachability properties, which only a search over
//! every state can decide.

use mocaman_safety::{Mode, MotionPermission};
use mocaman_tree::Status;

pub use mocaman_props::commanders;

/// The resources, in the order of [`Observation::commanders`] (`mocaman_behaviours::resource::ALL`).
pub const RESOURCES: [&str; 5] = mocaman_behaviours::resource::ALL;

/// What one step of the model shows (for its traces).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Observation {
    /// Step time (ns).
    pub now_ns: u64,
    /// The clamp's switch as the world has it (true = closed).
    pub switch_closed: bool,
    /// The supervisor's mode before the step.
    pub mode_before: Mode,
    /// Its mode after the step.
    pub mode_after: Mode,
    /// The interaction wrench the supervisor read this step is above the clamp capacity.
    pub force_over: bool,
    /// What the supervisor let the controller do.
    pub motion: MotionPermission,
    /// The root's status after the step.
    pub root: Status,
    /// The hand holds an object.
    pub holding: bool,
    /// How many running leaves command each resource (order of [`RESOURCES`]).
    pub commanders: [u8; 5],
}

/// A property the model checker decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Property {
    /// A written property: its index in the task's `mocaman_props::PropertySet` (the library's
    /// defaults first, then the task file's, in order).
    Written(u16),
    /// Reachability: the task can complete with success.
    CanComplete,
    /// Reachability: from every reachable state the task can still finish (succeed or fail, after
    /// which the runtime holds the robot still).
    CanAlwaysFinish,
    /// Reachability: from every reachable state without a fault the task can finish without one
    /// (a fault ends most tasks, so `CanAlwaysFinish` alone is met by a sensor dropout).
    CanFinishWithoutFault,
}

impl Property {
    /// The reachability properties, in report order.
    pub const REACHABILITY: [Property; 3] = [
        Property::CanComplete,
        Property::CanAlwaysFinish,
        Property::CanFinishWithoutFault,
    ];
    /// Whether it is decided on the whole explored graph (not on single steps): not decided when
    /// the search was stopped.
    pub fn is_reachability(self) -> bool {
        !matches!(self, Property::Written(_))
    }
    /// A reachability property's name (`None` for a written one: its name is in the set).
    pub fn reachability_name(self) -> Option<&'static str> {
        match self {
            Property::Written(_) => None,
            Property::CanComplete => Some("can_complete"),
            Property::CanAlwaysFinish => Some("can_always_finish"),
            Property::CanFinishWithoutFault => Some("can_finish_without_fault"),
        }
    }
    /// A reachability property's doc.
    pub fn reachability_doc(self) -> Option<&'static str> {
        match self {
            Property::Written(_) => None,
            Property::CanComplete => Some("the task can complete with success"),
            Property::CanAlwaysFinish => {
                Some("from every reachable state the task can still finish")
            }
            Property::CanFinishWithoutFault => {
                Some("from every reachable state without a fault the task can finish without one")
            }
        }
    }
}
