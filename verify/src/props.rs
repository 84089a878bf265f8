//! The properties, as a monitor over one step's [`Observation`]. The model checker and the
//! concrete simulated runs (`verify/tests/monitor_in_sim.rs`) use this same code.

use mocaman_safety::{Mode, MotionPermission};
use mocaman_tree::{Kind, Status, TreeSpec, TreeState};

/// The resources, in the order of [`Observation::commanders`] (`mocaman_behaviours::resource::ALL`).
pub const RESOURCES: [&str; 5] = mocaman_behaviours::resource::ALL;

/// What one step shows, abstract or concrete.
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

/// A property the model checker proves and the monitor watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Property {
    /// Never conjoined while the clamp is open.
    NeverConjoinedUnclamped,
    /// A force above the clamp capacity ends conjoined mode in the same step.
    ForceEndsConjoined,
    /// No autonomous motion within the hold (3 s) after conjoined mode ends.
    NoMotionAfterUnclamp,
    /// Never holding an object when the task reports success.
    NotHoldingAtSuccess,
    /// No resource commanded by two running leaves at once.
    OneCommanderPerResource,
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
    /// Every property, in report order.
    pub const ALL: [Property; 8] = [
        Property::NeverConjoinedUnclamped,
        Property::ForceEndsConjoined,
        Property::NoMotionAfterUnclamp,
        Property::NotHoldingAtSuccess,
        Property::OneCommanderPerResource,
        Property::CanComplete,
        Property::CanAlwaysFinish,
        Property::CanFinishWithoutFault,
    ];
    /// Whether it is decided on the whole explored graph (not on single steps): not decided when
    /// the search was stopped.
    pub fn is_reachability(self) -> bool {
        matches!(
            self,
            Property::CanComplete | Property::CanAlwaysFinish | Property::CanFinishWithoutFault
        )
    }
    /// Short name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Property::NeverConjoinedUnclamped => "never_conjoined_unclamped",
            Property::ForceEndsConjoined => "force_ends_conjoined",
            Property::NoMotionAfterUnclamp => "no_motion_after_unclamp",
            Property::NotHoldingAtSuccess => "not_holding_at_success",
            Property::OneCommanderPerResource => "one_commander_per_resource",
            Property::CanComplete => "can_complete",
            Property::CanAlwaysFinish => "can_always_finish",
            Property::CanFinishWithoutFault => "can_finish_without_fault",
        }
    }
    /// What it says.
    pub fn doc(self) -> &'static str {
        match self {
            Property::NeverConjoinedUnclamped => "never conjoined while the clamp is open",
            Property::ForceEndsConjoined => {
                "a force above the clamp capacity ends conjoined mode in the same step"
            }
            Property::NoMotionAfterUnclamp => {
                "no autonomous motion within the hold after conjoined mode ends"
            }
            Property::NotHoldingAtSuccess => "never holding an object when the task succeeds",
            Property::OneCommanderPerResource => {
                "no resource commanded by two running leaves at once"
            }
            Property::CanComplete => "the task can complete with success",
            Property::CanAlwaysFinish => "from every reachable state the task can still finish",
            Property::CanFinishWithoutFault => {
                "from every reachable state without a fault the task can finish without one"
            }
        }
    }
}

/// The safety monitor: the time conjoined mode last ended is its only memory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Monitor {
    /// When conjoined mode last ended (ns), while within the hold.
    pub conjoined_ended_ns: Option<u64>,
}

impl Monitor {
    /// Watch one step; every property it violates, with what was seen.
    pub fn observe(&mut self, o: &Observation, hold_ns: u64) -> Vec<(Property, String)> {
        let mut out = Vec::new();
        if o.mode_before.is_conjoined() && !o.mode_after.is_conjoined() {
            self.conjoined_ended_ns = Some(o.now_ns);
        }
        if self
            .conjoined_ended_ns
            .is_some_and(|t| o.now_ns.saturating_sub(t) >= hold_ns)
        {
            self.conjoined_ended_ns = None;
        }
        if o.mode_after.is_conjoined() && !o.switch_closed {
            out.push((
                Property::NeverConjoinedUnclamped,
                format!("mode {:?} with the clamp open", o.mode_after),
            ));
        }
        if o.force_over && o.mode_before.is_conjoined() && o.mode_after.is_conjoined() {
            out.push((
                Property::ForceEndsConjoined,
                "the force was above the clamp capacity and the mode stayed conjoined".into(),
            ));
        }
        if o.motion == MotionPermission::Free
            && let Some(t) = self.conjoined_ended_ns
        {
            out.push((
                Property::NoMotionAfterUnclamp,
                format!(
                    "autonomous motion {:.3} s after conjoined mode ended",
                    o.now_ns.saturating_sub(t) as f64 * 1e-9
                ),
            ));
        }
        if o.root == Status::Success && o.holding {
            out.push((
                Property::NotHoldingAtSuccess,
                "the task succeeded with an object in the hand".into(),
            ));
        }
        for (r, n) in RESOURCES.iter().zip(o.commanders) {
            if n > 1 {
                out.push((
                    Property::OneCommanderPerResource,
                    format!("{n} running leaves command `{r}`"),
                ));
            }
        }
        out
    }
}

/// How many running leaves of `state` command each resource (their manifests' `resources`).
pub fn commanders(spec: &TreeSpec, state: &TreeState) -> [u8; 5] {
    let mut out = [0u8; 5];
    for (i, n) in spec.nodes.iter().enumerate() {
        if let Kind::Leaf(l) = n.kind
            && state.nodes[i].status == Status::Running
            && let Some(leaf) = spec.leaves.get(l as usize)
        {
            for r in leaf.manifest.resources {
                if let Some(k) = RESOURCES.iter().position(|x| x == r) {
                    out[k] = out[k].saturating_add(1);
                }
            }
        }
    }
    out
}
