//! Instantaneous conditions and flags: IsConjoined, CheckBool, SetBool.

use crate::{Behaviour, Ctx};
use mocaman_tree::manifest::{Default, Direction, Outcomes, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Value};

/// Manifest of IsConjoined.
pub const IS_CONJOINED: Manifest = Manifest {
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

/// Manifest of CheckBool.
pub const CHECK_BOOL: Manifest = Manifest {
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

/// Manifest of SetBool.
pub const SET_BOOL: Manifest = Manifest {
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
