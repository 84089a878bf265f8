//! The autonomous move of Approach and MoveTo: a fifth-order trajectory from the measured EE pose
//! to a target pose read once at the start, its duration from the speed and acceleration limits
//! (docs/tree.md, "The shipped leaves"). What the two leaves share of their manifest and
//! contract is here; each writes its name, summary, port and mode request.

use crate::contract::{Command, Contract, Fact, Rule};
use crate::goal::{Ctx, ModeRequest, MotionGoal};
use crate::leaf::{Behaviour, need_f, need_port, secs_to_ns};
use crate::pose::se3_from_pose;
use crate::resource::{MODE, REFERENCE};
use mocaman_control::{QuinticLimits, QuinticPose};
use mocaman_safety::Mode;
use mocaman_tree::manifest::{Default, ParamSpec};
use mocaman_tree::{Blackboard, HaltProgress, KeyId, LeafSpec, LeafStatus, Manifest, Outcomes};

/// The manifest fields both leaves share.
pub(crate) const MANIFEST: Manifest = Manifest {
    params: PARAMS,
    outcomes: Outcomes::ANY,
    failure_reasons: REASONS,
    resources: &[REFERENCE, MODE],
    ..Manifest::BLANK
};

/// The contract both leaves share, but for their `on_tick` (the mode they ask for).
pub(crate) const CONTRACT: Contract = Contract {
    on_halt: &[Command::always(crate::contract::Set::ReferenceHold)],
    success: &[Rule::May(&[Fact::Autonomous])],
    failure: &[Rule::Must(&[Fact::Fault]), Rule::May(&[Fact::Autonomous])],
    ..Contract::NONE
};

/// The failure reasons of both leaves.
const REASONS: &[&str] = &[
    "target pose not available",
    "target pose not finite",
    "target not reached",
    "supervisor fault",
];

/// The parameters of both leaves.
const PARAMS: &[ParamSpec] = &[
    ParamSpec::float(
        "max_speed_m_per_s",
        "m/s",
        [0.01, 1.0],
        Default::Float(0.25),
        "largest EE speed along the path (the peak of the quintic, 1.875 d / T)",
    ),
    ParamSpec::float(
        "max_accel_m_per_s2",
        "m/s^2",
        [0.05, 3.0],
        Default::Float(0.5),
        "largest EE acceleration (5.77 d / T^2)",
    ),
    ParamSpec::float(
        "max_angular_speed_rad_per_s",
        "rad/s",
        [0.05, 2.5],
        Default::Float(0.5),
        "largest EE angular speed",
    ),
    ParamSpec::float(
        "tolerance_m",
        "m",
        [0.001, 0.5],
        Default::Float(0.03),
        "success when the measured EE is this close to the target after the trajectory",
    ),
    ParamSpec::float(
        "settle_s",
        "s",
        [0.0, 30.0],
        Default::Float(2.0),
        "time allowed after the trajectory's end to come within the tolerance",
    ),
];

/// Approach (`uses_human_pose`) or MoveTo.
pub struct GoTo {
    uses_human_pose: bool,
    target: KeyId,
    limits: QuinticLimits,
    tolerance_m: f64,
    settle_ns: u64,
    plan: Option<QuinticPose>,
}

impl GoTo {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec, uses_human_pose: bool) -> Result<Self, String> {
        Ok(Self {
            uses_human_pose,
            target: need_port(leaf, "target")?,
            limits: QuinticLimits {
                max_speed_m_per_s: need_f(leaf, "max_speed_m_per_s")?,
                max_accel_m_per_s2: need_f(leaf, "max_accel_m_per_s2")?,
                max_angular_speed_rad_per_s: need_f(leaf, "max_angular_speed_rad_per_s")?,
                min_duration_s: 0.5,
            },
            tolerance_m: need_f(leaf, "tolerance_m")?,
            settle_ns: secs_to_ns(need_f(leaf, "settle_s")?),
            plan: None,
        })
    }
}

impl Behaviour for GoTo {
    fn start(&mut self, _cx: &mut Ctx, _bb: &Blackboard, _now_ns: u64) {
        self.plan = None;
    }
    fn tick(&mut self, cx: &mut Ctx, bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        cx.goal.mode = ModeRequest::Autonomous {
            uses_human_pose: self.uses_human_pose,
        };
        match cx.snapshot.mode {
            Mode::Fault(_) => return LeafStatus::Failure("supervisor fault"),
            Mode::Autonomous => {}
            _ => {
                // Not yet granted (startup, the hold after unclamping): wait, holding still.
                if self.plan.is_none() {
                    cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
                }
                return LeafStatus::Running;
            }
        }
        let plan = match self.plan {
            Some(p) => p,
            None => {
                let Some(p) = bb.pose(self.target) else {
                    return LeafStatus::Failure("target pose not available");
                };
                let Some(target) = se3_from_pose(&p) else {
                    return LeafStatus::Failure("target pose not finite");
                };
                let p = QuinticPose::plan(cx.snapshot.world_from_ee, target, now_ns, &self.limits);
                self.plan = Some(p);
                p
            }
        };
        cx.goal.motion = MotionGoal::Trajectory(plan);
        if now_ns < plan.end_ns() {
            return LeafStatus::Running;
        }
        let err = (cx.snapshot.world_from_ee.trans - plan.world_from_goal.trans).norm();
        if err <= self.tolerance_m {
            LeafStatus::Success
        } else if now_ns >= plan.end_ns().saturating_add(self.settle_ns) {
            LeafStatus::Failure("target not reached")
        } else {
            LeafStatus::Running
        }
    }
    fn halt(&mut self, cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> HaltProgress {
        cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
        self.plan = None;
        HaltProgress::Done
    }
}
