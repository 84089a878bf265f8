//! WaitGesture: succeed when the worker makes a gesture (Myo armband, SPEC.md section 4).

use crate::{Behaviour, Ctx};
use mocaman_human::Gesture;
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "WaitGesture",
    summary: "Waits until the worker makes `gesture` (an edge: a gesture held since before the leaf started does not count). Runs forever otherwise: put it under a `Timeout` or document why not.",
    params: &[ParamSpec {
        name: "gesture",
        ty: ParamType::Enum(&[
            "double_tap",
            "wave_in",
            "wave_out",
            "fist",
            "fingers_spread",
        ]),
        default: Default::Required,
        doc: "the gesture to wait for",
    }],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: false,
    },
    failure_reasons: &[],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of WaitGesture for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Fact, Rule};
    crate::contract::Contract {
        name: "WaitGesture",
        on_start: &[],
        on_tick: &[],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::GestureArrived])],
        failure: &[],
    }
};

/// The behaviour.
pub struct WaitGesture {
    want: Gesture,
}

impl WaitGesture {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        let name = leaf
            .choice("gesture")
            .ok_or("parameter `gesture` missing")?;
        let want = Gesture::parse(name).ok_or_else(|| format!("unknown gesture `{name}`"))?;
        Ok(Self { want })
    }
}

impl Behaviour for WaitGesture {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if cx.snapshot.gesture == Some(self.want) {
            LeafStatus::Success
        } else {
            LeafStatus::Running
        }
    }
}
