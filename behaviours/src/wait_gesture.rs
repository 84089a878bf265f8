//! WaitGesture: succeed when the worker makes a gesture (the Myo armband's, docs/tree.md, "The
//! shipped leaves").

use crate::contract::{Contract, Fact, Rule};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf, need_choice};
use mocaman_human::Gesture;
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest, Outcomes};

/// WaitGesture.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "WaitGesture",
        summary: "Waits until the worker makes `gesture` (an edge: a gesture held since before the leaf started does not count). Runs forever otherwise: put it under a `Timeout` or document why not.",
        params: &[ParamSpec::choice(
            "gesture",
            &[
                "double_tap",
                "wave_in",
                "wave_out",
                "fist",
                "fingers_spread",
            ],
            Default::Required,
            "the gesture to wait for",
        )],
        outcomes: Outcomes::UNTIL_SUCCESS,
        ..Manifest::BLANK
    },
    contract: Contract {
        success: &[Rule::Must(&[Fact::GestureArrived])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(WaitGesture::new(leaf)?)),
};

/// The behaviour.
pub struct WaitGesture {
    want: Gesture,
}

impl WaitGesture {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        let name = need_choice(leaf, "gesture")?;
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
