//! IsConjoined: a condition on the supervisor's mode.

use crate::contract::{Contract, Fact, Rule};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf};
use mocaman_tree::{Blackboard, LeafStatus, Manifest, Outcomes};

/// IsConjoined.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "IsConjoined",
        summary: "Succeeds while the supervisor is in conjoined mode, fails otherwise. Instantaneous: a guard's condition.",
        outcomes: Outcomes::CONDITION,
        failure_reasons: &["not conjoined"],
        ..Manifest::BLANK
    },
    contract: Contract {
        success: &[Rule::Must(&[Fact::Conjoined])],
        failure: &[Rule::Must(&[Fact::NotConjoined])],
        ..Contract::NONE
    },
    make: |_| Ok(Box::new(IsConjoined)),
};

/// The behaviour.
pub struct IsConjoined;

impl Behaviour for IsConjoined {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if cx.snapshot.mode.is_conjoined() {
            LeafStatus::Success
        } else {
            LeafStatus::Failure("not conjoined")
        }
    }
}
