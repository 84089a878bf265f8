//! CheckBool: a condition on a blackboard flag.

use crate::{Behaviour, Ctx};
use mocaman_tree::manifest::{Default, Direction, Outcomes, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "CheckBool",
    summary: "Succeeds when the key holds `expect`, fails otherwise. Instantaneous.",
    params: &[ParamSpec {
        name: "expect",
        ty: ParamType::Bool,
        default: Default::Bool(true),
        doc: "the value that succeeds",
    }],
    ports: &[PortSpec {
        name: "key",
        dir: Direction::In,
        ty: BbType::Bool,
        required: true,
        doc: "the flag",
    }],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: true,
    },
    failure_reasons: &["flag differs"],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of CheckBool for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Fact, Rule};
    crate::contract::Contract {
        name: "CheckBool",
        on_start: &[],
        on_tick: &[],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::KeyIsExpected])],
        failure: &[Rule::Must(&[Fact::KeyIsNotExpected])],
    }
};

/// CheckBool.
pub struct CheckBool {
    key: KeyId,
    expect: bool,
}

impl CheckBool {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: leaf.port("key").ok_or("port `key` unbound")?,
            expect: leaf.bool("expect").unwrap_or(true),
        })
    }
}

impl Behaviour for CheckBool {
    fn tick(&mut self, _cx: &mut Ctx, bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if bb.bool(self.key) == Some(self.expect) {
            LeafStatus::Success
        } else {
            LeafStatus::Failure("flag differs")
        }
    }
}
