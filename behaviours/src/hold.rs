//! Hold: keep the EE still.

use crate::goal::MotionGoal;
use crate::resource::REFERENCE;
use crate::{Behaviour, Ctx, secs_to_ns};
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "Hold",
    summary: "Holds the EE at its pose when the leaf starts; succeeds after `duration_s`, or runs until halted when no duration is given.",
    params: &[ParamSpec {
        name: "duration_s",
        ty: ParamType::Float {
            unit: "s",
            min: 0.0,
            max: 3600.0,
        },
        default: Default::Optional,
        doc: "how long to hold; absent: until halted",
    }],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: false,
    },
    failure_reasons: &[],
    resources: &[REFERENCE],
    halt_ticks: 0,
};

/// The abstract contract of Hold for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Hold",
        on_start: &[Command::always(Set::ReferenceHold)],
        on_tick: &[],
        on_halt: &[],
        success: &[Rule::May(&[Fact::HasDuration])],
        failure: &[],
    }
};

/// The behaviour.
pub struct Hold {
    duration_ns: Option<u64>,
    start_ns: u64,
}

impl Hold {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            duration_ns: leaf.float("duration_s").map(secs_to_ns),
            start_ns: 0,
        })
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
