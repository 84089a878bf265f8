//! What the controller takes and gives each tick: the [`Goal`] and [`ControlInput`], the
//! [`Command`] with how it was computed ([`StepStatus`], [`ActiveLimits`]) and the [`Gains`] in
//! effect.

use crate::weighted::{NA, NV};
use mocaman_robot::Se3;
use mocaman_safety::MotionPermission;

/// A named priority preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    /// Autonomous motion.
    Autonomous,
    /// Conjoined, arm priority.
    ArmPriority,
    /// Conjoined, base priority.
    BasePriority,
    /// The supervisor's hold: still base, compliant arm.
    Hold,
}

/// The desired EE motion, world-aligned at the EE origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Desired pose `world_from_ee_desired`.
    pub world_from_ee: Se3,
    /// Desired twist `[v; w]` (m/s, rad/s).
    pub twist: [f64; 6],
    /// Desired acceleration `[dv; dw]` (m/s^2, rad/s^2).
    pub accel: [f64; 6],
}

impl Reference {
    /// At rest at `world_from_ee`: zero twist and acceleration.
    pub fn at_rest(world_from_ee: Se3) -> Self {
        Self {
            world_from_ee,
            twist: [0.0; 6],
            accel: [0.0; 6],
        }
    }
}

/// What the task wants from the controller this tick (written by the tree, filtered by the supervisor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// Desired EE motion.
    pub reference: Reference,
    /// The preset giving W and K.
    pub preset: Preset,
    /// Arbitrary weights overriding the preset's (10, > 0), for the plan and the corrections alike.
    pub weights: Option<[f64; NV]>,
    /// Stiffness overriding the preset's: (N/m x3, N m/rad x3).
    pub stiffness: Option<[f64; 6]>,
    /// The stiffness along the world z axis (N/m) overriding the preset's or `stiffness`'s (a
    /// task's ramp when it grasps an object of unknown weight).
    pub stiffness_z_n_per_m: Option<f64>,
}

impl Goal {
    /// Hold still at `world_from_ee` with `preset`'s own weights and stiffness (no override).
    pub fn hold_at(world_from_ee: Se3, preset: Preset) -> Self {
        Self {
            reference: Reference::at_rest(world_from_ee),
            preset,
            weights: None,
            stiffness: None,
            stiffness_z_n_per_m: None,
        }
    }
}

/// The controller's inputs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlInput {
    /// Measured q: base (x, y, yaw) in the world, arm joints (m, rad).
    pub q: [f64; NV],
    /// Measured qd: base world-frame velocity (odometry), arm joint velocities.
    pub qd: [f64; NV],
    /// Measured external wrench at the EE, world-aligned `[f; m]` (N, N m): its own acceleration
    /// `M^-1 J^T F` is taken out of the plan, so it moves the EE as the task's stiffness allows and
    /// the rest as the correction weights distribute it; where the base follows the EE it enters the
    /// base admittance as `Gamma_v_ext = J_v^T F` (paper eq. 1). The limits bound the motion it
    /// causes. Zero when unknown (docs/controller.md, the law, step 8).
    pub external_wrench: [f64; 6],
    /// The goal.
    pub goal: Goal,
    /// The supervisor's permission.
    pub permission: MotionPermission,
}

/// Which limits bound the command this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ActiveLimits {
    /// An arm torque or torque-rate bound.
    pub torque: bool,
    /// An arm joint position, velocity or acceleration bound.
    pub joint: bool,
    /// A base acceleration or yaw bound.
    pub base_accel: bool,
    /// The base speed.
    pub base_speed: bool,
    /// The EE speed cap.
    pub ee_speed: bool,
    /// The task could not be met exactly (the slack is non-zero).
    pub task_relaxed: bool,
}

impl ActiveLimits {
    /// The flags in the order of their fields (torque, joint, base acceleration, base speed, EE
    /// speed, task relaxed), for counting per limit.
    pub fn flags(&self) -> [bool; 6] {
        [
            self.torque,
            self.joint,
            self.base_accel,
            self.base_speed,
            self.ee_speed,
            self.task_relaxed,
        ]
    }

    /// Any limit active.
    pub fn any(&self) -> bool {
        self.torque
            || self.joint
            || self.base_accel
            || self.base_speed
            || self.ee_speed
            || self.task_relaxed
    }
}

/// Why the fallback command was sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FallbackReason {
    /// The supervisor said stop.
    Stopped,
    /// q, qd, the wrench or the goal had a non-finite value.
    NonFiniteInput,
    /// The Jacobian is singular (no task inertia).
    SingularTask,
    /// The QP solver failed or the limits were infeasible.
    SolverFailed,
    /// The computed command was not finite.
    NonFiniteOutput,
}

/// How the command was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// The closed-form law satisfied every limit: the QP's optimum, without calling the solver.
    ClosedForm,
    /// The QP bounded the command.
    Qp {
        /// Solver iterations.
        iterations: u32,
    },
    /// A few linear limits bounded the command: the QP solved by the active-set path, its
    /// optimality checked (`TaskQp::solve_active_set`).
    ActiveSet {
        /// Active-set iterations.
        iterations: u32,
    },
    /// A cone bound the command (the base's acceleration or speed, the EE's speed), or more linear
    /// limits than the first active-set path takes, or the task or a joint row had to be relaxed:
    /// the QP solved by the extended active-set path (`cone_set/`), its optimality checked,
    /// within a fixed budget of linear solves.
    Extended {
        /// Linear solves (each a 10 x 10 Cholesky and a Schur complement of at most 10 rows).
        solves: u32,
    },
    /// The safe fallback: arm damping only (rate-limited), zero base twist.
    Fallback(FallbackReason),
}

/// The controller's output for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Arm joint torques to send (N m); without arm gravity when the robot adds it itself.
    pub arm_torque_nm: [f64; NA],
    /// Base twist in the base frame: (vx m/s, vy m/s, wz rad/s).
    pub base_twist: [f64; 3],
    /// How it was computed.
    pub status: StepStatus,
    /// Which limits were active.
    pub active: ActiveLimits,
    /// The law's generalised acceleration (for logs).
    pub qdd: [f64; NV],
}

/// The gains in effect this tick (after their rate limit), for logs and recordings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Cartesian stiffness K: (N/m x3, N m/rad x3), world axes.
    pub stiffness: [f64; 6],
    /// W's diagonal (the plan's weights), before the hold's base factor.
    pub weights: [f64; NV],
    /// The corrections' weights.
    pub correction_weights: [f64; NV],
}
