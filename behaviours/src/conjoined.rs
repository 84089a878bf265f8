//! Conjoined: follow the worker through the admittance interface with arm or base priority
//! (docs/controller.md, "Presets"), until halted or until conjoined mode ends.

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::{Ctx, MotionGoal};
use crate::leaf::{Behaviour, Leaf, need_choice, priority_of};
use crate::resource::{PRIORITY, REFERENCE};
use mocaman_safety::{EndReason, Priority};
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, HaltProgress, LeafSpec, LeafStatus, Manifest, Outcomes};

/// Conjoined.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Conjoined",
        summary: "The conjoined follow/carry: the EE follows the admittance model driven by the worker's force, with arm priority (W, K of the arm preset: reach) or base priority (carry). Runs until halted. When conjoined mode ends it fails, except that with `on_unclamp: success` the worker opening the clamp is a success (the normal end of a carry). Halting holds the current pose.",
        params: &[
            ParamSpec::choice(
                "priority",
                &["arm", "base"],
                Default::Required,
                "arm priority (reach, manipulate) or base priority (walk, carry)",
            ),
            ParamSpec::choice(
                "on_unclamp",
                &["failure", "success"],
                Default::Enum("failure"),
                "the status when the worker opens the clamp",
            ),
        ],
        outcomes: Outcomes::ANY,
        failure_reasons: &[
            "not conjoined",
            "left conjoined mode",
            "clamp force exceeded",
        ],
        resources: &[REFERENCE, PRIORITY],
        ..Manifest::BLANK
    },
    contract: Contract {
        on_tick: &[
            Command::when(&[Fact::Conjoined], Set::ReferenceFollow),
            Command::when(&[Fact::Conjoined], Set::PriorityFromParam),
            Command::when(&[Fact::NotConjoined], Set::ReferenceHold),
        ],
        on_halt: &[Command::always(Set::ReferenceHold)],
        success: &[Rule::Must(&[Fact::NotConjoined, Fact::UnclampAccepted])],
        failure: &[Rule::Must(&[Fact::NotConjoined])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(Conjoined::new(leaf)?)),
};

/// The behaviour.
pub struct Conjoined {
    priority: Priority,
    unclamp_succeeds: bool,
}

impl Conjoined {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            priority: priority_of(need_choice(leaf, "priority")?),
            unclamp_succeeds: leaf.choice("on_unclamp") == Some("success"),
        })
    }
}

impl Behaviour for Conjoined {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if !cx.snapshot.mode.is_conjoined() {
            cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
            return match cx.snapshot.conjoined_end {
                Some(EndReason::SwitchOpened) if self.unclamp_succeeds => LeafStatus::Success,
                Some(EndReason::ForceExceeded | EndReason::MomentExceeded) => {
                    LeafStatus::Failure("clamp force exceeded")
                }
                Some(_) => LeafStatus::Failure("left conjoined mode"),
                None => LeafStatus::Failure("not conjoined"),
            };
        }
        cx.goal.motion = MotionGoal::Follow;
        cx.goal.priority = self.priority;
        LeafStatus::Running
    }
    fn halt(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> HaltProgress {
        cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
        HaltProgress::Done
    }
}
