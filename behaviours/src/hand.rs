//! The hand action of Grasp and Release: move the SoftHand, ramp the z stiffness (docs/tree.md,
//! "The shipped leaves"). What the two leaves share of their manifest and contract is here.

use crate::contract::{Contract, Fact, Rule};
use crate::goal::{Ctx, HandCommand, Ramp};
use crate::leaf::{Behaviour, need_f, secs_to_ns};
use crate::resource::{HAND, STIFFNESS};
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, LeafSpec, LeafStatus, Manifest, Outcomes};

/// The manifest fields both leaves share.
pub(crate) const MANIFEST: Manifest = Manifest {
    outcomes: Outcomes::ANY,
    resources: &[HAND, STIFFNESS],
    ..Manifest::BLANK
};

/// The parameter `ramp_s` of both leaves.
pub(crate) const RAMP_S: ParamSpec = ParamSpec::float(
    "ramp_s",
    "s",
    [0.0, 10.0],
    Default::Float(1.0),
    "duration of the stiffness ramp",
);

/// The contract of a hand action: `done` is the fact of the hand having reached its command.
pub(crate) const fn contract(
    on_start: &'static [crate::contract::Command],
    on_tick: &'static [crate::contract::Command],
    done: &'static [Rule],
    not_done: &'static [Rule],
) -> Contract {
    Contract {
        on_start,
        on_tick,
        success: done,
        failure: not_done,
        ..Contract::NONE
    }
}

/// The outcomes of the contracts, as [`HandAction::tick`] decides them: success at the first tick
/// the hand has reached its command and the ramp has ended; failure at the first tick the timeout
/// has passed with the hand not there.
pub(crate) const CLOSED: &[Rule] = &[Rule::Must(&[Fact::HandClosed, Fact::RampElapsed])];
/// See above.
pub(crate) const NOT_CLOSED: &[Rule] = &[Rule::Must(&[Fact::HandNotClosed, Fact::TimedOut])];
/// See above.
pub(crate) const OPEN: &[Rule] = &[Rule::Must(&[Fact::HandOpen, Fact::RampElapsed])];
/// See above.
pub(crate) const NOT_OPEN: &[Rule] = &[Rule::Must(&[Fact::HandNotOpen, Fact::TimedOut])];

/// Grasp and Release: move the hand, ramp the stiffness.
pub struct HandAction {
    command: HandCommand,
    stiffness_n_per_m: f64,
    ramp_ns: u64,
    timeout_ns: u64,
    start_ns: u64,
    failure: &'static str,
}

impl HandAction {
    /// From the loaded leaf: `command` the hand, with the timeout parameter `timeout` and the
    /// failure reason `failure`.
    pub fn new(
        leaf: &LeafSpec,
        command: HandCommand,
        timeout: &str,
        failure: &'static str,
    ) -> Result<Self, String> {
        Ok(Self {
            command,
            stiffness_n_per_m: need_f(leaf, "stiffness_z_n_per_m")?,
            ramp_ns: secs_to_ns(need_f(leaf, "ramp_s")?),
            timeout_ns: secs_to_ns(need_f(leaf, timeout)?),
            start_ns: 0,
            failure,
        })
    }

    fn done(&self, cx: &Ctx) -> bool {
        match self.command {
            HandCommand::Close => cx.snapshot.hand_closed(),
            HandCommand::Open => cx.snapshot.hand_open(),
        }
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
        let hand_done = self.done(cx);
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
