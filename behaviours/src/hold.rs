//! Hold: keep the EE still.

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::{Ctx, MotionGoal};
use crate::leaf::{Behaviour, Leaf, secs_to_ns};
use crate::resource::REFERENCE;
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest, Outcomes};

/// Hold.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Hold",
        summary: "Holds the EE at its pose when the leaf starts; succeeds after `duration_s`, or runs until halted when no duration is given.",
        params: &[ParamSpec::float(
            "duration_s",
            "s",
            [0.0, 3600.0],
            Default::Optional,
            "how long to hold; absent: until halted",
        )],
        outcomes: Outcomes::UNTIL_SUCCESS,
        resources: &[REFERENCE],
        ..Manifest::BLANK
    },
    contract: Contract {
        on_start: &[Command::always(Set::ReferenceHold)],
        success: &[Rule::Must(&[Fact::DurationElapsed])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(Hold::new(leaf))),
};

/// The behaviour.
pub struct Hold {
    duration_ns: Option<u64>,
    start_ns: u64,
}

impl Hold {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Self {
        Self {
            duration_ns: leaf.float("duration_s").map(secs_to_ns),
            start_ns: 0,
        }
    }
}

impl Behaviour for Hold {
    fn start(&mut self, cx: &mut Ctx, _bb: &Blackboard, now_ns: u64) {
        self.start_ns = now_ns;
        cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
    }
    fn tick(&mut self, _cx: &mut Ctx, _bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        match self.duration_ns {
            Some(d) if now_ns >= self.start_ns.saturating_add(d) => LeafStatus::Success,
            _ => LeafStatus::Running,
        }
    }
}
