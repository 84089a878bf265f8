//! SetBool: write a blackboard flag.

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf, need_port};
use mocaman_tree::manifest::{Default, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Outcomes, Value};

/// SetBool.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "SetBool",
        summary: "Writes `value` to the key. Instantaneous.",
        params: &[ParamSpec::of(
            "value",
            ParamType::Bool,
            Default::Required,
            "the value to write",
        )],
        ports: &[PortSpec::output("key", BbType::Bool, "the flag")],
        outcomes: Outcomes::INSTANT,
        ..Manifest::BLANK
    },
    contract: Contract {
        on_tick: &[Command::always(Set::PortFromParam)],
        success: &[Rule::Must(&[Fact::Always])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(SetBool::new(leaf)?)),
};

/// The behaviour.
pub struct SetBool {
    key: KeyId,
    value: bool,
}

impl SetBool {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: need_port(leaf, "key")?,
            value: leaf.bool("value").ok_or("parameter `value` missing")?,
        })
    }
}

impl Behaviour for SetBool {
    fn tick(&mut self, _cx: &mut Ctx, bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        bb.set(self.key, Value::Bool(self.value));
        LeafStatus::Success
    }
}
