//! Conjoined: follow the worker through the admittance interface with arm or base priority
//! (SPEC.md sections 2-3), until halted or until conjoined mode ends.

use crate::goal::MotionGoal;
use crate::resource::{PRIORITY, REFERENCE};
use crate::{Behaviour, Ctx, priority_of};
use mocaman_safety::{EndReason, Priority};
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{Blackboard, HaltProgress, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "Conjoined",
    summary: "The conjoined follow/carry: the EE follows the admittance model driven by the worker's force, with arm priority (W, K of the arm preset: reach) or base priority (carry). Runs until halted. When conjoined mode ends it fails, except that with `on_unclamp: success` the worker opening the clamp is a success (the normal end of a carry). Halting holds the current pose.",
    params: &[
        ParamSpec {
            name: "priority",
            ty: ParamType::Enum(&["arm", "base"]),
            default: Default::Required,
            doc: "arm priority (reach, manipulate) or base priority (walk, carry)",
        },
        ParamSpec {
            name: "on_unclamp",
            ty: ParamType::Enum(&["failure", "success"]),
            default: Default::Enum("failure"),
            doc: "the status when the worker opens the clamp",
        },
    ],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: &[
        "not conjoined",
        "left conjoined mode",
        "clamp force exceeded",
    ],
    resources: &[REFERENCE, PRIORITY],
    halt_ticks: 0,
};

/// The abstract contract of Conjoined for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Conjoined",
        on_start: &[],
        on_tick: &[
            Command::when(&[Fact::Conjoined], Set::ReferenceFollow),
            Command::when(&[Fact::Conjoined], Set::PriorityFromParam),
            Command::when(&[Fact::NotConjoined], Set::ReferenceHold),
        ],
        on_halt: &[Command::always(Set::ReferenceHold)],
        success: &[Rule::Must(&[Fact::NotConjoined, Fact::UnclampAccepted])],
        failure: &[Rule::Must(&[Fact::NotConjoined])],
    }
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
            priority: priority_of(
                leaf.choice("priority")
                    .ok_or("parameter `priority` missing")?,
            ),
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
