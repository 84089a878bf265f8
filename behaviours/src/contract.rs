//! The abstract contract of each leaf: what it commands and when it may finish, in terms of a few
//! discrete facts about the world. The model checker (`verify/`) runs the tree engine's own tick
//! and the supervisor's own step with leaves that follow these contracts instead of the real
//! behaviours (whose trajectories, ramps and timers are continuous); each behaviour file declares
//! its `CONTRACT` next to its `MANIFEST`.
//!
//! A contract over-approximates its behaviour: a `May` outcome can happen at any tick its facts
//! hold (a trajectory's end, a hand's timeout), a `Must` outcome happens at the first tick its facts
//! hold. `verify/tests/contracts.rs` checks, over whole simulated runs of the shipped tasks, that
//! every status the real behaviours return is one their contract allows in that world.

/// A discrete fact about the world at a tick, as the leaf sees it (its [`crate::Snapshot`], its
/// parameters and ports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fact {
    /// Always true.
    Always,
    /// The gesture named by the leaf's `gesture` parameter arrived this tick.
    GestureArrived,
    /// The supervisor's debounced clamp switch reads closed.
    ClampClosed,
    /// The switch reads open.
    ClampOpen,
    /// The supervisor is in conjoined mode.
    Conjoined,
    /// It is not.
    NotConjoined,
    /// The supervisor is autonomous.
    Autonomous,
    /// It is in a fault.
    Fault,
    /// The hand reports closed.
    HandClosed,
    /// The hand does not report closed.
    HandNotClosed,
    /// The hand reports open.
    HandOpen,
    /// The hand does not report open.
    HandNotOpen,
    /// Conjoined mode ended because the switch opened and the leaf's `on_unclamp` is `success`.
    UnclampAccepted,
    /// The key bound to port `key` holds the leaf's `expect` parameter.
    KeyIsExpected,
    /// It does not (or is not set).
    KeyIsNotExpected,
    /// The leaf's optional `duration_s` parameter is given.
    HasDuration,
}

/// A rule for one outcome: `Must` when every fact holds, or `May` when every fact holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rule {
    /// The outcome happens at the first tick its facts all hold.
    Must(&'static [Fact]),
    /// The outcome may happen at any tick its facts all hold.
    May(&'static [Fact]),
}

/// What a leaf writes to the task goal or the blackboard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Set {
    /// Mode request: hold still.
    ModeHold,
    /// Mode request: autonomous motion.
    ModeAutonomous,
    /// Mode request: autonomous motion that uses the human's pose (the approach).
    ModeAutonomousHuman,
    /// Mode request: conjoined.
    ModeConjoined,
    /// Priority: the leaf's `priority` parameter.
    PriorityFromParam,
    /// Reference: hold the current pose.
    ReferenceHold,
    /// Reference: a trajectory.
    ReferenceTrajectory,
    /// Reference: follow the admittance model.
    ReferenceFollow,
    /// Hand: close.
    HandClose,
    /// Hand: open.
    HandOpen,
    /// Stiffness: a ramp to the leaf's `stiffness_z_n_per_m`.
    StiffnessRamp,
    /// Tare the FT sensor before conjoined mode (part of the mode request).
    TareFt,
    /// Blackboard: the leaf's `value` parameter to the key bound to port `key`.
    PortFromParam,
    /// Blackboard: a measured value to the leaf's output port.
    PortMeasured,
}

impl Set {
    /// The resource (manifest `resources`) this command writes; `None` for the blackboard.
    pub fn resource(self) -> Option<&'static str> {
        use crate::resource::*;
        Some(match self {
            Set::ModeHold
            | Set::ModeAutonomous
            | Set::ModeAutonomousHuman
            | Set::ModeConjoined
            | Set::TareFt => MODE,
            Set::PriorityFromParam => PRIORITY,
            Set::ReferenceHold | Set::ReferenceTrajectory | Set::ReferenceFollow => REFERENCE,
            Set::HandClose | Set::HandOpen => HAND,
            Set::StiffnessRamp => STIFFNESS,
            Set::PortFromParam | Set::PortMeasured => return None,
        })
    }
}

/// A command, applied when every fact in `when` holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Command {
    /// The facts that must hold.
    pub when: &'static [Fact],
    /// What is written.
    pub set: Set,
}

impl Command {
    /// A command applied every time.
    pub const fn always(set: Set) -> Self {
        Self { when: &[], set }
    }
    /// A command applied when `when` holds.
    pub const fn when(when: &'static [Fact], set: Set) -> Self {
        Self { when, set }
    }
}

/// A leaf's contract.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Contract {
    /// The leaf it describes (its manifest's name).
    pub name: &'static str,
    /// Commands when it starts.
    pub on_start: &'static [Command],
    /// Commands on every tick, before the outcome.
    pub on_tick: &'static [Command],
    /// Commands when it is halted.
    pub on_halt: &'static [Command],
    /// When it succeeds.
    pub success: &'static [Rule],
    /// When it fails (with its manifest's first failure reason).
    pub failure: &'static [Rule],
}

/// Every contract, in the order of [`crate::MANIFESTS`].
pub const CONTRACTS: &[&Contract] = &[
    &crate::wait_gesture::CONTRACT,
    &crate::approach::APPROACH_CONTRACT,
    &crate::move_to::CONTRACT,
    &crate::clamp::CONTRACT,
    &crate::conjoined::CONTRACT,
    &crate::set_priority::CONTRACT,
    &crate::grasp::CONTRACT,
    &crate::release::CONTRACT,
    &crate::unclamp::CONTRACT,
    &crate::hold::CONTRACT,
    &crate::record_pose::CONTRACT,
    &crate::is_conjoined::CONTRACT,
    &crate::check_bool::CONTRACT,
    &crate::set_bool::CONTRACT,
    &crate::script::SCRIPT_CONTRACT,
    &crate::script_condition::CONTRACT,
];

/// The contract of the leaf called `name`.
pub fn contract(name: &str) -> Option<&'static Contract> {
    CONTRACTS.iter().copied().find(|c| c.name == name)
}
