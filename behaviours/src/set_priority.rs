//! SetPriority: switch between arm and base priority (docs/tree.md, "The shipped leaves": the
//! worker's wave in and wave out in the paper's tasks).

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf, need_choice, priority_of};
use crate::resource::PRIORITY;
use mocaman_safety::Priority;
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest, Outcomes};

/// SetPriority.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "SetPriority",
        summary: "Sets the conjoined priority (arm: the weights and impedance for reaching; base: for walking). Instantaneous. The supervisor applies it while conjoined.",
        params: &[ParamSpec::choice(
            "priority",
            &["arm", "base"],
            Default::Required,
            "the new priority",
        )],
        outcomes: Outcomes::INSTANT,
        resources: &[PRIORITY],
        ..Manifest::BLANK
    },
    contract: Contract {
        on_tick: &[Command::always(Set::PriorityFromParam)],
        success: &[Rule::Must(&[Fact::Always])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(SetPriority::new(leaf)?)),
};

/// The behaviour.
pub struct SetPriority {
    priority: Priority,
}

impl SetPriority {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            priority: priority_of(need_choice(leaf, "priority")?),
        })
    }
}

impl Behaviour for SetPriority {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        cx.goal.priority = self.priority;
        LeafStatus::Success
    }
}
