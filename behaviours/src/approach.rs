//! Approach: a fifth-order trajectory from the EE's pose to a target pose
//! (SPEC.md section 4: approaching the human's wrist), the duration from the speed and
//! acceleration limits.

use crate::goal::{ModeRequest, MotionGoal};
use crate::resource::{MODE, REFERENCE};
use crate::{Behaviour, Ctx, need_f, se3_from_pose};
use mocaman_control::{QuinticLimits, QuinticPose};
use mocaman_safety::Mode;
use mocaman_tree::manifest::{Default, Direction, Outcomes, ParamSpec, ParamType, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest};

pub(crate) const REASONS: &[&str] = &[
    "target pose not available",
    "target pose not finite",
    "target not reached",
    "supervisor fault",
];

pub(crate) const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "max_speed_m_per_s",
        ty: ParamType::Float {
            unit: "m/s",
            min: 0.01,
            max: 1.0,
        },
        default: Default::Float(0.25),
        doc: "largest EE speed along the path (the peak of the quintic, 1.875 d / T)",
    },
    ParamSpec {
        name: "max_accel_m_per_s2",
        ty: ParamType::Float {
            unit: "m/s^2",
            min: 0.05,
            max: 3.0,
        },
        default: Default::Float(0.5),
        doc: "largest EE acceleration (5.77 d / T^2)",
    },
    ParamSpec {
        name: "max_angular_speed_rad_per_s",
        ty: ParamType::Float {
            unit: "rad/s",
            min: 0.05,
            max: 2.5,
        },
        default: Default::Float(0.5),
        doc: "largest EE angular speed",
    },
    ParamSpec {
        name: "tolerance_m",
        ty: ParamType::Float {
            unit: "m",
            min: 0.001,
            max: 0.5,
        },
        default: Default::Float(0.03),
        doc: "success when the measured EE is this close to the target after the trajectory",
    },
    ParamSpec {
        name: "settle_s",
        ty: ParamType::Float {
            unit: "s",
            min: 0.0,
            max: 30.0,
        },
        default: Default::Float(2.0),
        doc: "time allowed after the trajectory's end to come within the tolerance",
    },
];

/// Manifest of Approach.
pub const APPROACH: Manifest = Manifest {
    name: "Approach",
    summary: "Autonomous approach to a pose read once at the start (normally the human's wrist from motion capture): requests autonomous mode with the human pose watched by the supervisor, waits until the supervisor grants it, then follows a quintic from the measured EE pose. Succeeds when within `tolerance_m` after the trajectory. Halting holds the current pose.",
    params: PARAMS,
    ports: &[PortSpec {
        name: "target",
        dir: Direction::In,
        ty: BbType::Pose,
        required: true,
        doc: "`world_from_target`, e.g. the external `human_wrist`",
    }],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: REASONS,
    resources: &[REFERENCE, MODE],
    halt_ticks: 0,
};

/// The abstract contract of Approach for the model checker (see `contract.rs`).
pub const APPROACH_CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Approach",
        on_start: &[],
        on_tick: &[
            Command::always(Set::ModeAutonomousHuman),
            Command::when(&[Fact::Autonomous], Set::ReferenceTrajectory),
        ],
        on_halt: &[Command::always(Set::ReferenceHold)],
        success: &[Rule::May(&[Fact::Autonomous])],
        failure: &[Rule::Must(&[Fact::Fault]), Rule::May(&[Fact::Autonomous])],
    }
};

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
            target: leaf.port("target").ok_or("port `target` unbound")?,
            limits: QuinticLimits {
                max_speed_m_per_s: need_f(leaf, "max_speed_m_per_s")?,
                max_accel_m_per_s2: need_f(leaf, "max_accel_m_per_s2")?,
                max_angular_speed_rad_per_s: need_f(leaf, "max_angular_speed_rad_per_s")?,
                min_duration_s: 0.5,
            },
            tolerance_m: need_f(leaf, "tolerance_m")?,
            settle_ns: crate::secs_to_ns(need_f(leaf, "settle_s")?),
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
    fn halt(
        &mut self,
        cx: &mut Ctx,
        _bb: &mut Blackboard,
        _now_ns: u64,
    ) -> mocaman_tree::HaltProgress {
        cx.goal.motion = MotionGoal::Hold(cx.snapshot.world_from_ee);
        self.plan = None;
        mocaman_tree::HaltProgress::Done
    }
}
