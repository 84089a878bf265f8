//! Unclamp: wait for the worker to open the clamp, then for the supervisor's 3 s hold to end.

use crate::goal::ModeRequest;
use crate::resource::MODE;
use crate::{Behaviour, Ctx};
use mocaman_safety::Mode;
use mocaman_tree::manifest::Outcomes;
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "Unclamp",
    summary: "Waits for the clamp's switch to open; then asks for autonomous mode, which the supervisor grants only after its 3 s hold (SPEC.md section 4). Succeeds when the robot is autonomous again.",
    params: &[],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: &["supervisor fault"],
    resources: &[MODE],
    halt_ticks: 0,
};

/// The abstract contract of Unclamp for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Unclamp",
        on_start: &[],
        on_tick: &[Command::when(&[Fact::ClampOpen], Set::ModeAutonomous)],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::ClampOpen, Fact::Autonomous])],
        failure: &[Rule::Must(&[Fact::Fault])],
    }
};

/// The behaviour.
pub struct Unclamp;

impl Unclamp {
    /// From the loaded leaf.
    pub fn new(_leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self)
    }
}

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
