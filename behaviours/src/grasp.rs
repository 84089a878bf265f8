//! Grasp: close the SoftHand and ramp the z stiffness up to carry the object's unknown weight
//! (SPEC.md section 4: 300 -> 1800 N/m).

use crate::goal::{HandCommand, Ramp};
use crate::resource::{HAND, STIFFNESS};
use crate::{Behaviour, Ctx, need_f, secs_to_ns};
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "Grasp",
    summary: "Closes the hand and ramps the Cartesian stiffness along the world z axis linearly from the value in effect to `stiffness_z_n_per_m` over `ramp_s` (the controller follows the ramp exactly, up to its gain rate limit of 7500 N/m per s); the stiffness then stays the task's until another leaf changes it. Succeeds when the hand reports closed and the ramp has ended. Halting leaves the hand and the stiffness as they are (opening on a halt would drop the object).",
    params: &[
        ParamSpec {
            name: "stiffness_z_n_per_m",
            ty: ParamType::Float {
                unit: "N/m",
                min: 0.0,
                max: 3000.0,
            },
            default: Default::Float(1800.0),
            doc: "z stiffness while holding (paper: 1800 N/m)",
        },
        ParamSpec {
            name: "ramp_s",
            ty: ParamType::Float {
                unit: "s",
                min: 0.0,
                max: 10.0,
            },
            default: Default::Float(1.0),
            doc: "duration of the stiffness ramp",
        },
        ParamSpec {
            name: "close_timeout_s",
            ty: ParamType::Float {
                unit: "s",
                min: 0.1,
                max: 30.0,
            },
            default: Default::Float(3.0),
            doc: "fail if the hand has not closed by then",
        },
    ],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: &["hand did not close"],
    resources: &[HAND, STIFFNESS],
    halt_ticks: 0,
};

/// The abstract contract of Grasp for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Grasp",
        on_start: &[
            Command::always(Set::HandClose),
            Command::always(Set::StiffnessRamp),
        ],
        on_tick: &[Command::always(Set::HandClose)],
        on_halt: &[],
        success: &[Rule::May(&[Fact::HandClosed])],
        failure: &[Rule::May(&[Fact::HandNotClosed])],
    }
};

/// Hand closure above which the hand counts as closed.
pub const CLOSED: f64 = 0.95;

/// Grasp and Release: move the hand, ramp the stiffness.
pub struct HandAction {
    pub(crate) command: HandCommand,
    pub(crate) stiffness_n_per_m: f64,
    pub(crate) ramp_ns: u64,
    pub(crate) timeout_ns: u64,
    pub(crate) start_ns: u64,
    pub(crate) failure: &'static str,
}

impl HandAction {
    pub(crate) fn done(&self, closure: f64) -> bool {
        match self.command {
            HandCommand::Close => closure >= CLOSED,
            HandCommand::Open => closure <= 1.0 - CLOSED,
        }
    }
}

/// The Grasp behaviour.
pub struct Grasp;

impl Grasp {
    /// From the loaded leaf.
    #[allow(clippy::new_ret_no_self)]
    pub fn new(leaf: &LeafSpec) -> Result<HandAction, String> {
        Ok(HandAction {
            command: HandCommand::Close,
            stiffness_n_per_m: need_f(leaf, "stiffness_z_n_per_m")?,
            ramp_ns: secs_to_ns(need_f(leaf, "ramp_s")?),
            timeout_ns: secs_to_ns(need_f(leaf, "close_timeout_s")?),
            start_ns: 0,
            failure: "hand did not close",
        })
    }
}

impl Behaviour for HandAction {
    fn start(&mut self, cx: &mut Ctx, _bb: &Blackboard, now_ns: u64) {
        self.start_ns = now_ns;
        cx.goal.hand = self.command;
        cx.goal.stiffness_z_n_per_m = Some(Ramp {
            from: cx.snapshot.stiffness_z_n_per_m,
            to: self.stiffness_n_per_m,
            start_ns: now_ns,
            duration_ns: self.ramp_ns,
        });
    }
    fn tick(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        cx.goal.hand = self.command;
        let hand_done = self.done(cx.snapshot.hand_closure);
        let ramp_done = cx.goal.stiffness_z_n_per_m.is_none_or(|r| r.done(now_ns));
        if hand_done && ramp_done {
            LeafStatus::Success
        } else if !hand_done && now_ns >= self.start_ns.saturating_add(self.timeout_ns) {
            LeafStatus::Failure(self.failure)
        } else {
            LeafStatus::Running
        }
    }
}
