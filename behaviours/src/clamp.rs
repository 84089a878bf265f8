//! Clamp: wait for the magnetic clamp's switch, tare the FT sensor, enter conjoined mode.

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::{Ctx, ModeRequest};
use crate::leaf::{Behaviour, Leaf, priority_of};
use crate::resource::{MODE, PRIORITY};
use mocaman_safety::{Mode, Priority};
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest, Outcomes};

/// Clamp.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Clamp",
        summary: "Waits for the worker to clamp the interface to the forearm (the switch closes), then asks for the FT sensor to be tared (once) and for conjoined mode with `priority`; succeeds at the first tick the supervisor is in conjoined mode with the switch closed (at once when it already is: the request, priority included, is written in that tick too). The supervisor decides (debounce, force below the clamp capacity).",
        params: &[ParamSpec::choice(
            "priority",
            &["arm", "base"],
            Default::Enum("arm"),
            "the priority conjoined mode starts with",
        )],
        outcomes: Outcomes::ANY,
        failure_reasons: &["supervisor fault"],
        resources: &[MODE, PRIORITY],
        ..Manifest::BLANK
    },
    contract: Contract {
        // The tare is asked once, at the first tick the switch reads closed (the model checker
        // does not model the tare; `tests/contracts.rs` lets a `TareFt` be left out).
        on_tick: &[
            Command::when(&[Fact::ClampClosed, Fact::NotFault], Set::TareFt),
            Command::when(&[Fact::ClampClosed, Fact::NotFault], Set::ModeConjoined),
            Command::when(&[Fact::ClampClosed, Fact::NotFault], Set::PriorityFromParam),
        ],
        success: &[Rule::Must(&[Fact::Conjoined, Fact::ClampClosed])],
        failure: &[Rule::Must(&[Fact::Fault])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(Clamp::new(leaf))),
};

/// The behaviour.
pub struct Clamp {
    priority: Priority,
    requested: bool,
}

impl Clamp {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Self {
        Self {
            priority: priority_of(leaf.choice("priority").unwrap_or("arm")),
            requested: false,
        }
    }
}

impl Behaviour for Clamp {
    fn start(&mut self, _cx: &mut Ctx, _bb: &Blackboard, _now_ns: u64) {
        self.requested = false;
    }
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        if let Mode::Fault(_) = cx.snapshot.mode {
            return LeafStatus::Failure("supervisor fault");
        }
        if !cx.snapshot.clamp_closed {
            return LeafStatus::Running;
        }
        // The request is written on every tick the switch reads closed, the success tick
        // included: a Clamp that starts while the supervisor is already conjoined sets its
        // priority and succeeds at once, as its contract says (issue 17: it used to return
        // Running first).
        if !self.requested {
            cx.goal.tare_ft = true;
            self.requested = true;
        }
        cx.goal.mode = ModeRequest::Conjoined;
        cx.goal.priority = self.priority;
        if cx.snapshot.mode.is_conjoined() {
            LeafStatus::Success
        } else {
            LeafStatus::Running
        }
    }
}
