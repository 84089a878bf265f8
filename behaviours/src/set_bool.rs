//! SetBool: write a blackboard flag.

use crate::{Behaviour, Ctx};
use mocaman_tree::manifest::{Default, Direction, Outcomes, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Value};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "SetBool",
    summary: "Writes `value` to the key. Instantaneous.",
    params: &[ParamSpec {
        name: "value",
        ty: ParamType::Bool,
        default: Default::Required,
        doc: "the value to write",
    }],
    ports: &[PortSpec {
        name: "key",
        dir: Direction::Out,
        ty: BbType::Bool,
        required: true,
        doc: "the flag",
    }],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: false,
    },
    failure_reasons: &[],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of SetBool for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "SetBool",
        on_start: &[],
        on_tick: &[Command::always(Set::PortFromParam)],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::Always])],
        failure: &[],
    }
};

/// SetBool.
pub struct SetBool {
    key: KeyId,
    value: bool,
}

impl SetBool {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: leaf.port("key").ok_or("port `key` unbound")?,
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
