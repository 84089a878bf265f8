//! Unclamp: wait for the worker to open the clamp, then for the supervisor's 3 s hold to end.

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::{Ctx, ModeRequest};
use crate::leaf::{Behaviour, Leaf};
use crate::resource::MODE;
use mocaman_safety::Mode;
use mocaman_tree::{Blackboard, LeafStatus, Manifest, Outcomes};

/// Unclamp.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Unclamp",
        summary: "Waits for the clamp's switch to open; then asks for autonomous mode, which the supervisor grants only after its 3 s hold (docs/supervisor.md). Succeeds when the robot is autonomous again.",
        outcomes: Outcomes::ANY,
        failure_reasons: &["supervisor fault"],
        resources: &[MODE],
        ..Manifest::BLANK
    },
    contract: Contract {
        on_tick: &[Command::when(
            &[Fact::ClampOpen, Fact::NotFault],
            Set::ModeAutonomous,
        )],
        success: &[Rule::Must(&[Fact::ClampOpen, Fact::Autonomous])],
        failure: &[Rule::Must(&[Fact::Fault])],
        ..Contract::NONE
    },
    make: |_| Ok(Box::new(Unclamp)),
};

/// The behaviour.
pub struct Unclamp;

impl Behaviour for Unclamp {
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if let Mode::Fault(_) = cx.snapshot.mode {
            return LeafStatus::Failure("supervisor fault");
        }
        if cx.snapshot.clamp_closed {
            return LeafStatus::Running;
        }
        cx.goal.mode = ModeRequest::Autonomous {
            uses_human_pose: false,
        };
        if cx.snapshot.mode == Mode::Autonomous {
            LeafStatus::Success
        } else {
            LeafStatus::Running
        }
    }
}
