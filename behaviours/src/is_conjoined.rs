//! IsConjoined: a condition on the supervisor's mode.

use crate::{Behaviour, Ctx};
use mocaman_tree::manifest::Outcomes;
use mocaman_tree::{Blackboard, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "IsConjoined",
    summary: "Succeeds while the supervisor is in conjoined mode, fails otherwise. Instantaneous: a guard's condition.",
    params: &[],
    ports: &[],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: true,
    },
    failure_reasons: &["not conjoined"],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of IsConjoined for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Fact, Rule};
    crate::contract::Contract {
        name: "IsConjoined",
        on_start: &[],
        on_tick: &[],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::Conjoined])],
        failure: &[Rule::Must(&[Fact::NotConjoined])],
    }
};

/// IsConjoined.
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
