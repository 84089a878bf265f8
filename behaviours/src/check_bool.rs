//! CheckBool: a condition on a blackboard flag.

use crate::contract::{Contract, Fact, Rule};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf, need_port};
use mocaman_tree::manifest::{Default, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Outcomes};

/// CheckBool.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "CheckBool",
        summary: "Succeeds when the key holds `expect`, fails otherwise. Instantaneous.",
        params: &[ParamSpec::of(
            "expect",
            ParamType::Bool,
            Default::Bool(true),
            "the value that succeeds",
        )],
        ports: &[PortSpec::input("key", BbType::Bool, "the flag")],
        outcomes: Outcomes::CONDITION,
        failure_reasons: &["flag differs"],
        ..Manifest::BLANK
    },
    contract: Contract {
        success: &[Rule::Must(&[Fact::KeyIsExpected])],
        failure: &[Rule::Must(&[Fact::KeyIsNotExpected])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(CheckBool::new(leaf)?)),
};

/// The behaviour.
pub struct CheckBool {
    key: KeyId,
    expect: bool,
}

impl CheckBool {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: need_port(leaf, "key")?,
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
