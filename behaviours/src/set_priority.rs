//! SetPriority: switch between arm and base priority (SPEC.md section 4: wave in / wave out).

use crate::resource::PRIORITY;
use crate::{Behaviour, Ctx, priority_of};
use mocaman_safety::Priority;
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "SetPriority",
    summary: "Sets the conjoined priority (arm: the weights and impedance for reaching; base: for walking). Instantaneous. The supervisor applies it while conjoined.",
    params: &[ParamSpec {
        name: "priority",
        ty: ParamType::Enum(&["arm", "base"]),
        default: Default::Required,
        doc: "the new priority",
    }],
    ports: &[],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: false,
    },
    failure_reasons: &[],
    resources: &[PRIORITY],
    halt_ticks: 0,
};

/// The abstract contract of SetPriority for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "SetPriority",
        on_start: &[],
        on_tick: &[Command::always(Set::PriorityFromParam)],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::Always])],
        failure: &[],
    }
};

/// The behaviour.
pub struct SetPriority {
    priority: Priority,
}

impl SetPriority {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            priority: priority_of(
                leaf.choice("priority")
                    .ok_or("parameter `priority` missing")?,
            ),
        })
    }
}

impl Behaviour for SetPriority {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        cx.goal.priority = self.priority;
        LeafStatus::Success
    }
}
