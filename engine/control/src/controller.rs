//! The whole-body impedance controller: built once, then `step` every tick (1 kHz), allocation-free.
//! The equations are in `docs/controller.md`.

use crate::config::{ControllerConfig, PriorityPreset};
use crate::qp::{
    QpOutcome, ROW_BASE_ACC_SOC, ROW_BASE_SOC, ROW_EE_SOC, ROW_JOINT, ROW_TASK, ROW_TAU, ROW_YAW,
    TaskQp, VAR_EE_SLACK, VAR_JOINT_SLACK,
};
use crate::weighted::{Mat6N, MatN, NA, NB, NV, VecN, weighted_inverse};
use mocaman_robot::spatial::log3;
use mocaman_robot::{
    Data, JointKind, Model, RobotConfig, Se3, crba, forward_kinematics_second_order,
    frame_jacobian, frame_jdot_qd, generalized_gravity, nonlinear_effects,
};
use mocaman_safety::MotionPermission;
use nalgebra::{Matrix2, Matrix6, Vector2, Vector3, Vector6};

/// The largest task penalty (see the QP).
const RHO_MAX: f64 = 1e7;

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

/// The controller's inputs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlInput {
    /// Measured q: base (x, y, yaw) in the world, arm joints (m, rad).
    pub q: [f64; NV],
    /// Measured qd: base world-frame velocity (odometry), arm joint velocities.
    pub qd: [f64; NV],
    /// Measured external wrench at the EE, world-aligned `[f; m]` (N, N m): enters the base
    /// admittance as `Gamma_v_ext = J_v^T F` (paper eq. 1). Zero when unknown.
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

/// The limits the controller enforces, from the model and the robot configuration.
#[derive(Clone, Debug)]
struct Limits {
    tau_max: [f64; NA],
    tau_step: f64,
    qd_max: [f64; NA],
    qdd_max: [f64; NA],
    q_min: [f64; NA],
    q_max: [f64; NA],
    base_speed: f64,
    base_accel: f64,
    yaw_rate: f64,
    yaw_accel: f64,
    base_lag_s: f64,
    m_adm: [f64; 3],
    d_adm: [f64; 3],
}

/// A vector that follows its target continuously, each entry at most `max_step` per tick: a
/// target that moves slower is followed exactly, a step becomes a ramp.
#[derive(Clone, Copy, Debug)]
struct Slew<const N: usize> {
    value: [f64; N],
}

impl<const N: usize> Slew<N> {
    fn at(value: [f64; N]) -> Self {
        Self { value }
    }
    fn step(&mut self, target: &[f64; N], max_step: &[f64; N]) -> [f64; N] {
        for i in 0..N {
            self.value[i] += (target[i] - self.value[i]).clamp(-max_step[i], max_step[i]);
        }
        self.value
    }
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

/// What the base-follows-EE null-space task keeps: the base's pose relative to the EE, taken
/// when the preset began.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BaseFollow {
    /// The base's yaw minus the EE's heading (rad).
    yaw_offset_rad: f64,
    /// The EE's floor position in the base frame (m).
    base_from_ee_xy_m: Vector2<f64>,
}

/// The controller: description (model, limits, settings), workspace and state.
pub struct WholeBodyController {
    model: Model,
    data: Data,
    ee: usize,
    config: ControllerConfig,
    limits: Limits,
    robot_adds_gravity: bool,
    dt_s: f64,
    qp: TaskQp,
    state: MotionState,
    force_qp: bool,
    cross_check: Option<f64>,
}

/// What the controller carries from tick to tick.
#[derive(Clone, Copy, Debug)]
struct MotionState {
    /// Cartesian stiffness in effect, rate-limited.
    stiffness: Slew<6>,
    /// ln of W's diagonal in effect, rate-limited.
    log_weights: Slew<NV>,
    /// ln of the correction weights in effect, rate-limited.
    log_correction_weights: Slew<NV>,
    /// The base-follows-EE task's relative pose, while a preset with it runs.
    follow: Option<BaseFollow>,
    /// The base's commanded velocity, world frame (the admittance's state).
    base_velocity: Vector3<f64>,
    /// The torque commanded on the previous tick (the torque-rate limit starts from it).
    prev_tau: [f64; NA],
    /// The pose held since a `Hold` began.
    hold_pose: Option<Se3>,
    /// Arm velocities of the previous tick, to measure the realised acceleration.
    prev_qd_arm: Option<[f64; NA]>,
    /// The arm acceleration the model predicted for the previous tick's command (`x + d`).
    prev_predicted: [f64; NA],
    /// What the model misses (an unknown held load, contact): the low-passed difference between
    /// the realised and the predicted arm acceleration (rad/s^2). The joint limits bound the
    /// realised acceleration, `x + d + disturbance`, not the model's prediction alone.
    disturbance: [f64; NA],
}

/// The share of `torque rate / M_ii` the braking envelope counts on as the joint's jerk (the rest
/// is left to the coupling of the other joints' torques through M).
const JERK_FRACTION: f64 = 0.5;

/// Distance (rad) a joint covers before it stops, from speed `v` and acceleration `a` (towards
/// the limit positive), turning its acceleration at `jerk` (rad/s^3) down to `-brake`, then braking
/// at `brake` (rad/s^2).
fn stopping_distance(v: f64, a: f64, jerk: f64, brake: f64) -> f64 {
    let t1 = ((a + brake) / jerk).max(0.0);
    // It may stop while the acceleration turns: v + a t - jerk t^2 / 2 = 0.
    let disc = a * a + 2.0 * jerk * v;
    if v <= 0.0 && a <= 0.0 {
        return 0.0;
    }
    if disc >= 0.0 {
        let t_stop = (a + disc.sqrt()) / jerk;
        if t_stop <= t1 {
            return v * t_stop + a * t_stop * t_stop / 2.0 - jerk * t_stop.powi(3) / 6.0;
        }
    }
    let d1 = v * t1 + a * t1 * t1 / 2.0 - jerk * t1.powi(3) / 6.0;
    let v1 = v + a * t1 - jerk * t1 * t1 / 2.0;
    d1 + v1.max(0.0).powi(2) / (2.0 * brake)
}

/// The largest acceleration in `[-cap, cap]` towards a limit `distance` ahead (speed `v` towards
/// it) after which the joint can still stop before the limit (bisection, 40 steps; `-cap` when
/// even that cannot).
fn max_accel_towards(distance: f64, v: f64, jerk: f64, brake: f64, dt: f64, cap: f64) -> f64 {
    let stops = |a: f64| {
        let v1 = v + a * dt;
        let d1 = distance - (v + v1) * 0.5 * dt;
        d1 >= 0.0 && stopping_distance(v1, a, jerk, brake) <= d1
    };
    if stops(cap) {
        return cap;
    }
    if !stops(-cap) {
        return -cap;
    }
    let (mut lo, mut hi) = (-cap, cap);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if stops(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// A base vector (x, y, yaw).
type VecB = nalgebra::SVector<f64, NB>;

/// The hold's factor on the base's weights (ln 1e4).
const HOLD_BASE_LOG_WEIGHT: f64 = 9.210_340_371_976_184;

/// Cut-off of the acceleration-disturbance estimate (Hz).
const DISTURBANCE_CUTOFF_HZ: f64 = 20.0;

/// The preset's settings.
pub fn preset_of(c: &ControllerConfig, p: Preset) -> &PriorityPreset {
    match p {
        Preset::Autonomous => &c.presets.autonomous,
        Preset::ArmPriority => &c.presets.arm_priority,
        Preset::BasePriority => &c.presets.base_priority,
        Preset::Hold => &c.presets.hold,
    }
}

/// A preset's correction weights (its plan weights when it names none).
fn correction_weights_of(p: &PriorityPreset) -> [f64; NV] {
    p.correction_weights.unwrap_or(p.weights)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl WholeBodyController {
    /// Build the controller for `model` (MOCA: base x, y, yaw then 7 arm joints), the robot
    /// configuration it was loaded with, the controller settings and the tick `dt_s`.
    pub fn new(
        model: Model,
        robot: &RobotConfig,
        config: ControllerConfig,
        dt_s: f64,
    ) -> Result<Self, String> {
        config.validate()?;
        if model.nv() != NV {
            return Err(format!(
                "the whole-body controller needs 3 base + 7 arm joints, the model has {}",
                model.nv()
            ));
        }
        let kinds: Vec<JointKind> = model.joints[1..=NB].iter().map(|j| j.kind).collect();
        if kinds
            != [
                JointKind::Prismatic,
                JointKind::Prismatic,
                JointKind::Revolute,
            ]
            || robot.base.is_none()
        {
            return Err(
                "the first three joints must be the configured mobile base (x, y, yaw)".into(),
            );
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(format!("dt {dt_s} s must be finite and > 0"));
        }
        let ee = model
            .frame_id(&robot.frames.end_effector)
            .map_err(|e| e.to_string())?;
        let al = &robot.arm_limits;
        if al.joint_accel_max_rad_per_s2.len() != NA {
            return Err(format!(
                "arm_limits.joint_accel_max_rad_per_s2 needs {NA} values"
            ));
        }
        let mut limits = Limits {
            tau_max: [0.0; NA],
            tau_step: al.torque_rate_max_nm_per_s * dt_s,
            qd_max: [0.0; NA],
            qdd_max: [0.0; NA],
            q_min: [0.0; NA],
            q_max: [0.0; NA],
            base_speed: 0.0,
            base_accel: 0.0,
            yaw_rate: 0.0,
            base_lag_s: 0.0,
            yaw_accel: 0.0,
            m_adm: robot.base_admittance.inertia,
            d_adm: robot.base_admittance.damping,
        };
        for i in 0..NA {
            let j = &model.joints[NB + 1 + i];
            if !(j.limits.effort.is_finite()
                && j.limits.velocity.is_finite()
                && j.limits.lower.is_finite()
                && j.limits.upper.is_finite())
            {
                return Err(format!(
                    "joint '{}' needs finite position, velocity and effort limits",
                    j.name
                ));
            }
            limits.tau_max[i] = j.limits.effort;
            limits.qd_max[i] = j.limits.velocity;
            let margin = config.joint_limit_margin_rad;
            if j.limits.upper - j.limits.lower <= 2.0 * margin {
                return Err(format!(
                    "joint '{}': its range is narrower than twice joint_limit_margin_rad",
                    j.name
                ));
            }
            limits.q_min[i] = j.limits.lower + margin;
            limits.q_max[i] = j.limits.upper - margin;
            limits.qdd_max[i] = al.joint_accel_max_rad_per_s2[i];
        }
        if let Some(b) = &robot.base {
            limits.base_speed = b.max_speed_m_per_s;
            limits.base_accel = b.max_accel_m_per_s2;
            limits.yaw_rate = b.max_yaw_rate_rad_per_s;
            limits.yaw_accel = b.max_yaw_accel_rad_per_s2;
            limits.base_lag_s = b.velocity_lag_s;
        }
        if config.ee_speed_cap_m_per_s > al.ee_speed_max_m_per_s {
            return Err(format!(
                "ee_speed_cap_m_per_s {} is above the robot's ee_speed_max_m_per_s {}",
                config.ee_speed_cap_m_per_s, al.ee_speed_max_m_per_s
            ));
        }
        let qp = TaskQp::new().ok_or("clarabel refused the QP structure")?;
        let data = Data::new(&model);
        let p = &config.presets.autonomous;
        let k0 = p.stiffness();
        let w0 = p.weights.map(f64::ln);
        let wc0 = correction_weights_of(p).map(f64::ln);
        Ok(Self {
            model,
            data,
            ee,
            limits,
            robot_adds_gravity: robot.robot_compensates_arm_gravity,
            dt_s,
            qp,
            state: MotionState {
                stiffness: Slew::at(k0),
                log_weights: Slew::at(w0),
                log_correction_weights: Slew::at(wc0),
                follow: None,
                base_velocity: Vector3::zeros(),
                prev_tau: [0.0; NA],
                hold_pose: None,
                prev_qd_arm: None,
                prev_predicted: [0.0; NA],
                disturbance: [0.0; NA],
            },
            config,
            force_qp: false,
            cross_check: None,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The EE frame index.
    pub fn ee_frame(&self) -> usize {
        self.ee
    }

    /// Cross-check every active-set solve against clarabel (tests: allocates); the largest
    /// difference seen is in [`WholeBodyController::active_set_error`].
    pub fn set_cross_check(&mut self, on: bool) {
        self.cross_check = on.then_some(0.0);
    }

    /// The largest relative difference between the active-set path and clarabel since
    /// [`WholeBodyController::set_cross_check`], if checking.
    pub fn active_set_error(&self) -> Option<f64> {
        self.cross_check
    }

    /// Skip the closed-form and active-set paths and always call clarabel (for tests and
    /// benchmarks).
    pub fn set_force_qp(&mut self, on: bool) {
        self.force_qp = on;
    }

    /// Reset the state to a still robot: base velocity zero, previous torque `prev_tau` (what the
    /// robot is commanded now), stiffness and weights at `preset` without a ramp.
    pub fn reset_with_preset(&mut self, preset: Preset, prev_tau: [f64; NA]) {
        self.state.base_velocity = Vector3::zeros();
        self.state.prev_tau = prev_tau;
        self.state.hold_pose = None;
        self.state.prev_qd_arm = None;
        self.state.disturbance = [0.0; NA];
        self.state.follow = None;
        let p = preset_of(&self.config, preset);
        self.state.stiffness = Slew::at(p.stiffness());
        self.state.log_weights = Slew::at(p.weights.map(f64::ln));
        self.state.log_correction_weights = Slew::at(correction_weights_of(p).map(f64::ln));
    }

    /// The QP data of the last QP tick, dense (see [`TaskQp::dense`]), for exporting to another solver.
    pub fn qp_dense(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        self.qp.dense()
    }

    /// The last QP solution `z` (30: x, task slacks, joint slacks, EE slack), for cross-checks.
    pub fn qp_solution(&self) -> &[f64] {
        self.qp.solution()
    }

    /// Set the torque the robot is commanded now (the torque-rate limit starts from it).
    pub fn set_previous_torque(&mut self, tau: [f64; NA]) {
        self.state.prev_tau = tau;
    }

    /// The stiffness in effect (after the rate limit): (N/m x3, N m/rad x3).
    pub fn stiffness(&self) -> [f64; 6] {
        self.state.stiffness.value
    }

    /// The gains in effect after the last tick.
    pub fn gains(&self) -> Gains {
        Gains {
            stiffness: self.state.stiffness.value,
            weights: self.state.log_weights.value.map(f64::exp),
            correction_weights: self.state.log_correction_weights.value.map(f64::exp),
        }
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Merged bounds of the commanded arm torque (N m) this tick: torque limit and rate limit.
    fn torque_bounds(&self, g_r: &[f64; NA]) -> ([f64; NA], [f64; NA]) {
        let (mut lo, mut hi) = ([0.0; NA], [0.0; NA]);
        let gf = if self.robot_adds_gravity { 1.0 } else { 0.0 };
        for i in 0..NA {
            // Total torque tau_cmd + gf g within +-tau_max; tau_cmd within prev +- step.
            let t_lo = -self.limits.tau_max[i] - gf * g_r[i];
            let t_hi = self.limits.tau_max[i] - gf * g_r[i];
            let r_lo = self.state.prev_tau[i] - self.limits.tau_step;
            let r_hi = self.state.prev_tau[i] + self.limits.tau_step;
            let (l, h) = (t_lo.max(r_lo), t_hi.min(r_hi));
            if l <= h {
                lo[i] = l;
                hi[i] = h;
            } else {
                // The previous torque is outside the torque limit: move towards it at the rate limit.
                let v = if r_lo > t_hi { r_lo } else { r_hi };
                lo[i] = v;
                hi[i] = v;
            }
        }
        (lo, hi)
    }

    /// Bounds of the arm accelerations (rad/s^2): braking before position limits, velocity and
    /// acceleration. Towards a position limit the acceleration is bounded so that the joint can
    /// still stop before it, braking at `braking_fraction` of its acceleration limit after the
    /// acceleration has turned at the jerk the torque rate allows (`jerk_fraction` of
    /// `torque rate / M_ii`, M_ii the joint's own inertia): a braking envelope that assumed the
    /// braking acceleration at once let a joint pass its limit by 3 mrad when its torque had to
    /// reverse (engine/control/tests/properties.rs, `no_joint_passes_its_position_limit_under_a_push`).
    fn joint_bounds(
        &self,
        q: &[f64; NV],
        qd: &[f64; NV],
        m_arm_diag: &[f64; NA],
    ) -> ([f64; NA], [f64; NA]) {
        let (mut lo, mut hi) = ([0.0; NA], [0.0; NA]);
        let dt = self.dt_s;
        let l = &self.limits;
        for i in 0..NA {
            let (qi, vi) = (q[NB + i], qd[NB + i]);
            let brake = self.config.braking_fraction * l.qdd_max[i];
            let jerk = JERK_FRACTION * l.tau_step / dt / m_arm_diag[i].max(1e-9);
            // The largest acceleration towards a limit `distance` ahead at speed `v` towards it.
            let towards = |distance: f64, v: f64| -> f64 {
                if distance >= 0.0 {
                    max_accel_towards(distance, v, jerk, brake, dt, l.qdd_max[i])
                } else {
                    // Beyond the limit: back at a speed proportional to the excess.
                    let v_back = (self.config.limit_return_gain_per_s * -distance).min(l.qd_max[i]);
                    (-v_back - v) / dt
                }
            };
            let mut a_hi = towards(l.q_max[i] - qi, vi).min((l.qd_max[i] - vi) / dt);
            let mut a_lo = (-towards(qi - l.q_min[i], -vi)).max((-l.qd_max[i] - vi) / dt);
            if a_lo > a_hi {
                let mid = 0.5 * (a_lo + a_hi);
                a_lo = mid;
                a_hi = mid;
            }
            // The acceleration limit yields to position and velocity safety when they conflict.
            let (c_lo, c_hi) = (a_lo.max(-l.qdd_max[i]), a_hi.min(l.qdd_max[i]));
            if c_lo <= c_hi {
                lo[i] = c_lo;
                hi[i] = c_hi;
            } else {
                lo[i] = a_lo;
                hi[i] = a_hi;
            }
        }
        (lo, hi)
    }

    /// The fallback command: arm damping only, rate- and torque-limited; zero base twist.
    fn fallback(
        &mut self,
        reason: FallbackReason,
        qd: &[f64; NV],
        g_r: Option<&[f64; NA]>,
    ) -> Command {
        // A fallback tick predicts nothing: restart the disturbance estimate afterwards.
        self.state.prev_qd_arm = None;
        let zeros = [0.0; NA];
        let g = g_r.unwrap_or(&zeros);
        let (lo, hi) = self.torque_bounds(g);
        let mut tau = [0.0; NA];
        let qd_ok = finite(qd);
        for i in 0..NA {
            let damping = if qd_ok {
                -self.config.fallback_damping_nms_per_rad[i] * qd[NB + i]
            } else {
                0.0
            };
            let gravity = if self.robot_adds_gravity || g_r.is_none() {
                0.0
            } else {
                g[i]
            };
            tau[i] = (damping + gravity).clamp(lo[i], hi[i]);
        }
        self.state.prev_tau = tau;
        self.state.base_velocity = Vector3::zeros();
        Command {
            arm_torque_nm: tau,
            base_twist: [0.0; 3],
            status: StepStatus::Fallback(reason),
            active: ActiveLimits::default(),
            qdd: [0.0; NV],
        }
    }

    /// This tick's gains: their targets (the goal's, else the preset's) followed at the
    /// configured rates. Returns K (N/m x3, N m/rad x3), W and the correction weights; during a
    /// hold both weights make the base 1e4 times dearer, at once (the base is stopped anyway).
    fn gains_step(&mut self, goal: &Goal, holding: bool) -> ([f64; 6], VecN, VecN) {
        let preset = preset_of(&self.config, goal.preset);
        let rate = &self.config.gain_rate;
        let dt = self.dt_s;
        let (kt, kr) = (
            rate.stiffness_n_per_m_per_s * dt,
            rate.stiffness_nm_per_rad_per_s * dt,
        );
        let mut k_target = goal.stiffness.unwrap_or(preset.stiffness());
        if let Some(kz) = goal.stiffness_z_n_per_m {
            k_target[2] = kz;
        }
        let k = self
            .state
            .stiffness
            .step(&k_target, &[kt, kt, kt, kr, kr, kr]);
        let lw = [rate.log_weight_per_s * dt; NV];
        let w_target = goal.weights.unwrap_or(preset.weights).map(f64::ln);
        let wc_target = goal
            .weights
            .unwrap_or(correction_weights_of(preset))
            .map(f64::ln);
        let mut lw_plan = self.state.log_weights.step(&w_target, &lw);
        let mut lw_corr = self.state.log_correction_weights.step(&wc_target, &lw);
        if holding {
            for i in 0..NB {
                lw_plan[i] += HOLD_BASE_LOG_WEIGHT;
                lw_corr[i] += HOLD_BASE_LOG_WEIGHT;
            }
        }
        (
            k,
            VecN::from_iterator(lw_plan.map(f64::exp)),
            VecN::from_iterator(lw_corr.map(f64::exp)),
        )
    }

    /// The base's planned acceleration (m/s^2, m/s^2, rad/s^2, world) that keeps its pose relative
    /// to the EE (taken on the first tick of the preset): the target is the EE's heading plus the
    /// yaw offset, and the EE's floor position minus its place in the base frame; the target moves
    /// with the EE's desired twist `twist_d` and acceleration `accel_d` (world-aligned at the EE)
    /// as a rigid body. Through the base's virtual admittance (paper eq. 1),
    /// `M_adm a = M_adm a_d + D_adm v_d + K e + D (v_d - v)`: the target's motion fed forward (the
    /// virtual damping's drag included, else the base trails the EE by `D_adm v / K`), a spring
    /// `K` and a damper critically damped against `M_adm`. The arm's corrections keep the EE on
    /// its reference while the base moves so: the base never closes the EE's loop, whose lag it
    /// would add.
    fn base_follows_ee(
        &mut self,
        world_from_ee: &Se3,
        twist_d: &Vector6<f64>,
        accel_d: &Vector6<f64>,
        q: &[f64; NV],
        qd: &[f64; NV],
        stiffness: &[f64; NB],
    ) -> VecB {
        let r = &world_from_ee.rot;
        let heading = r[(1, 0)].atan2(r[(0, 0)]);
        let ee_xy = Vector2::new(world_from_ee.trans.x, world_from_ee.trans.y);
        let base_xy = Vector2::new(q[0], q[1]);
        let f = *self.state.follow.get_or_insert_with(|| BaseFollow {
            yaw_offset_rad: q[2] - heading,
            base_from_ee_xy_m: Matrix2::new(q[2].cos(), q[2].sin(), -q[2].sin(), q[2].cos())
                * (ee_xy - base_xy),
        });
        let yaw_d = heading + f.yaw_offset_rad;
        let rot_d = Matrix2::new(yaw_d.cos(), -yaw_d.sin(), yaw_d.sin(), yaw_d.cos());
        let xy_d = ee_xy - rot_d * f.base_from_ee_xy_m;
        let lever = ee_xy - xy_d;
        // The target moves with the EE as a rigid body: v_b = v_ee - w x r,
        // a_b = a_ee - dw x r - w x (w x r), r = p_ee - p_b (on the floor, w about z).
        let (w_z, dw_z) = (twist_d[5], accel_d[5]);
        let v_d = [twist_d[0] + w_z * lever.y, twist_d[1] - w_z * lever.x, w_z];
        let a_d = [
            accel_d[0] + dw_z * lever.y + w_z * w_z * lever.x,
            accel_d[1] - dw_z * lever.x + w_z * w_z * lever.y,
            dw_z,
        ];
        let yaw_error = (yaw_d - q[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let error = [xy_d.x - q[0], xy_d.y - q[1], yaw_error];
        let (m_adm, d_adm) = (self.limits.m_adm, self.limits.d_adm);
        VecB::from_fn(|i, _| {
            let damping = 2.0 * (stiffness[i] * m_adm[i]).sqrt();
            a_d[i]
                + (d_adm[i] * v_d[i] + stiffness[i] * error[i] + damping * (v_d[i] - qd[i]))
                    / m_adm[i]
        })
    }

    /// One control tick.
    pub fn step(&mut self, input: &ControlInput) -> Command {
        let (q, qd) = (&input.q, &input.qd);
        let goal = &input.goal;
        let r = &goal.reference;
        let inputs_finite = finite(q)
            && finite(qd)
            && finite(&input.external_wrench)
            && finite(&r.twist)
            && finite(&r.accel)
            && finite(r.world_from_ee.rot.as_slice())
            && finite(r.world_from_ee.trans.as_slice())
            && goal
                .weights
                .is_none_or(|w| w.iter().all(|x| x.is_finite() && *x > 0.0))
            && goal
                .stiffness
                .is_none_or(|k| k.iter().all(|x| x.is_finite() && *x >= 0.0))
            && goal
                .stiffness_z_n_per_m
                .is_none_or(|k| k.is_finite() && k >= 0.0);
        if !inputs_finite {
            return self.fallback(FallbackReason::NonFiniteInput, qd, None);
        }
        // Dynamics.
        let (model, data) = (&self.model, &mut self.data);
        forward_kinematics_second_order(model, data, q, qd, None);
        frame_jacobian(model, data, self.ee);
        let jdot_qd = frame_jdot_qd(model, data, self.ee);
        let pose = data.world_from_frame[self.ee];
        let j = Mat6N::from_fn(|r, c| data.frame_jacobian[(r, c)]);
        crba(model, data, q);
        let m_full = MatN::from_fn(|r, c| data.mass_matrix[(r, c)]);
        nonlinear_effects(model, data, q, qd);
        let mut c_r = [0.0; NA];
        for i in 0..NA {
            c_r[i] = data.tau[NB + i];
        }
        generalized_gravity(model, data, q);
        let mut g_r = [0.0; NA];
        for i in 0..NA {
            g_r[i] = data.tau[NB + i];
        }
        if input.permission == MotionPermission::Stop {
            self.state.hold_pose = None;
            return self.fallback(FallbackReason::Stopped, qd, Some(&g_r));
        }
        let mut m = MatN::zeros();
        for i in 0..NB {
            m[(i, i)] = self.limits.m_adm[i];
        }
        for r in 0..NA {
            for c in 0..NA {
                m[(NB + r, NB + c)] = m_full[(NB + r, NB + c)];
            }
        }
        // Goal, filtered by the permission: Hold keeps the pose at the moment the hold began.
        let holding = input.permission == MotionPermission::Hold;
        if holding {
            self.state.hold_pose.get_or_insert(pose);
        } else {
            self.state.hold_pose = None;
        }
        let (target_pose, twist_d, accel_d) = match self.state.hold_pose {
            Some(p) => (p, Vector6::zeros(), Vector6::zeros()),
            None => (
                r.world_from_ee,
                Vector6::from_column_slice(&r.twist),
                Vector6::from_column_slice(&r.accel),
            ),
        };
        let (k, w, w_c) = self.gains_step(goal, holding);
        let follows = preset_of(&self.config, goal.preset).base_follows_ee;
        let Some(wi) = weighted_inverse(&m, &j, &w) else {
            return self.fallback(FallbackReason::SingularTask, qd, Some(&g_r));
        };
        let wi_c = if w_c == w {
            wi
        } else {
            match wi.reweighted(&j, &w_c) {
                Some(wi_c) => wi_c,
                None => return self.fallback(FallbackReason::SingularTask, qd, Some(&g_r)),
            }
        };
        // Task: b = b_plan + b_correction, the plan xdd_d - Jdot qd, the correction
        // -Lambda^-1 (K e + D e_v).
        let e_p = pose.trans - target_pose.trans;
        let e_o = log3(&(pose.rot * target_pose.rot.transpose()));
        let e = Vector6::new(e_p.x, e_p.y, e_p.z, e_o.x, e_o.y, e_o.z);
        let qdv = VecN::from_column_slice(qd);
        let e_v = j * qdv - twist_d;
        let mut kd = Matrix6::zeros();
        let mut dd = Matrix6::zeros();
        for i in 0..6 {
            kd[(i, i)] = k[i];
            dd[(i, i)] =
                2.0 * self.config.damping_ratio * (k[i] * wi.lambda[(i, i)].max(0.0)).sqrt();
        }
        let b_plan = accel_d - jdot_qd;
        let b = b_plan - wi.lambda_inv * (kd * e + dd * e_v);
        // Soft null space: the posture, and the base's own task.
        let mut gamma_n = VecN::zeros();
        for i in 0..NV {
            gamma_n[i] = self.config.null_space_stiffness[i] * (self.config.posture[i] - q[i])
                - self.config.null_space_damping[i] * qd[i];
        }
        let base_plan = match follows.filter(|_| !holding && goal.weights.is_none()) {
            Some(stiffness) => {
                Some(self.base_follows_ee(&pose, &twist_d, &accel_d, q, qd, &stiffness))
            }
            None => {
                self.state.follow = None;
                None
            }
        };
        // The plan: W distributes the reference's acceleration and the null space,
        // `x_plan = Jbar_W b_plan + M^-1 N_W Gamma_n`; where the base follows the EE, the base's
        // part of the plan is that task's. The correction weights distribute the rest of the task,
        // `x = x_plan + Jbar_C (b - J x_plan)` (with W_C = W and no base task: the paper's law).
        let f_ext = Vector6::from_column_slice(&input.external_wrench);
        let mut gamma_d = j.transpose() * f_ext;
        // The measured wrench's own acceleration, M^-1 J^T F_ext, taken out of the plan: the
        // correction below puts back its task part J M^-1 J^T F_ext, distributed by W_C, so the push
        // moves the EE as the task's stiffness allows and nothing else. Without it, the part of a
        // sustained push outside the task (W is not M, so the W-null space is not dynamically
        // consistent) drifts the posture and the base, which only the soft posture resists: a 40 N
        // push held for a second carried joint 4 past its limit by 0.57 rad (docs/controller.md).
        let mut x_plan = wi.closed_form(&j, &b_plan, &gamma_n) - wi.m_inv * gamma_d;
        if let Some(a) = base_plan {
            x_plan.fixed_rows_mut::<NB>(0).copy_from(&a);
        }
        let x_cf = x_plan + wi_c.jbar_w * (b - j * x_plan);
        // The drift of the realised acceleration beyond x: the measured external wrench on every joint
        // and the base's virtual damping, d = M^-1 (J^T F_ext - [D_adm v; 0]). Limits bound x + d.
        for i in 0..NB {
            gamma_d[i] -= self.limits.d_adm[i] * self.state.base_velocity[i];
        }
        let d = wi.m_inv * gamma_d;
        let (tau_lo, tau_hi) = self.torque_bounds(&g_r);
        let m_arm_diag: [f64; NA] = std::array::from_fn(|i| m[(NB + i, NB + i)]);
        let (mut j_lo, mut j_hi) = self.joint_bounds(q, qd, &m_arm_diag);
        // The disturbance estimate: realised minus predicted acceleration, low-passed.
        if let Some(prev) = self.state.prev_qd_arm {
            let alpha =
                1.0 - (-2.0 * std::f64::consts::PI * DISTURBANCE_CUTOFF_HZ * self.dt_s).exp();
            for i in 0..NA {
                let realised = (qd[NB + i] - prev[i]) / self.dt_s;
                let e = realised - self.state.prev_predicted[i] - self.state.disturbance[i];
                self.state.disturbance[i] += alpha * e;
            }
        }
        for i in 0..NA {
            j_lo[i] -= d[NB + i] + self.state.disturbance[i];
            j_hi[i] -= d[NB + i] + self.state.disturbance[i];
        }
        let yaw = q[2];
        let rot = Matrix2::new(yaw.cos(), -yaw.sin(), yaw.sin(), yaw.cos());
        let m_r = m.fixed_view::<NA, NA>(NB, NB).into_owned();
        let gf = if self.robot_adds_gravity { 1.0 } else { 0.0 };
        let mut qd0 = qdv;
        for i in 0..NB {
            qd0[i] = self.state.base_velocity[i];
        }
        let dt = self.dt_s;
        let j_lin = j.fixed_rows::<3>(0).into_owned();
        let yaw_lo = ((-self.limits.yaw_rate - self.state.base_velocity[2]) / dt)
            .max(-self.limits.yaw_accel)
            - d[2];
        let yaw_hi = ((self.limits.yaw_rate - self.state.base_velocity[2]) / dt)
            .min(self.limits.yaw_accel)
            - d[2];
        // Check a candidate acceleration against every limit; returns the active set.
        let evaluate = |x: &VecN, tol: f64| -> ActiveLimits {
            let mut a = ActiveLimits::default();
            let x_r = x.fixed_rows::<NA>(NB);
            let tau = m_r * x_r;
            for i in 0..NA {
                let t = tau[i] + c_r[i] - gf * g_r[i];
                if t > tau_hi[i] - tol || t < tau_lo[i] + tol {
                    a.torque = true;
                }
                if x_r[i] > j_hi[i] - tol || x_r[i] < j_lo[i] + tol {
                    a.joint = true;
                }
            }
            let a_xy = Vector2::new(x[0] + d[0], x[1] + d[1]);
            if a_xy.norm() > self.limits.base_accel - tol
                || x[2] > yaw_hi - tol
                || x[2] < yaw_lo + tol
            {
                a.base_accel = true;
            }
            let v_xy = Vector2::new(
                self.state.base_velocity[0] + dt * (x[0] + d[0]),
                self.state.base_velocity[1] + dt * (x[1] + d[1]),
            );
            if v_xy.norm() > self.limits.base_speed - tol {
                a.base_speed = true;
            }
            let v_ee = j_lin * (qd0 + (x + d) * dt);
            if v_ee.norm() > self.config.ee_speed_cap_m_per_s - tol {
                a.ee_speed = true;
            }
            a
        };
        let closed_form_active = evaluate(&x_cf, 0.0);
        let (x, status, active) = if !closed_form_active.any() && !self.force_qp {
            (x_cf, StepStatus::ClosedForm, ActiveLimits::default())
        } else {
            // Fill the QP.
            let s = w_c.map(f64::sqrt);
            let metric = MatN::from_fn(|r, c| s[r] * m[(r, c)] * s[c]);
            let x0 = x_plan;
            let nu = wi_c.lambda_w * (b - j * x0);
            // Exact penalty: rho above the task multipliers. Capped: near a singularity Lambda_W, and so
            // nu, grow without bound and a huge rho makes the solver misread the problem as unbounded;
            // there the task is relaxed rather than met at any cost.
            // The factor 1000: the multiplier with limits active can far exceed the unconstrained one.
            let rho = (1e3 * (nu.amax() + 1.0) + 1e3).min(RHO_MAX);
            let qp = &mut self.qp;
            qp.set_metric(&metric);
            let ax0 = metric * x0;
            for i in 0..NV {
                qp.q[i] = -ax0[i];
            }
            for i in NV..VAR_JOINT_SLACK {
                qp.q[i] = rho;
            }
            for i in VAR_JOINT_SLACK..qp.q.len() {
                qp.q[i] = 10.0 * rho;
            }
            for r in 0..6 {
                for c in 0..NV {
                    qp.set_a(ROW_TASK + r, c, j[(r, c)]);
                    if r < 3 {
                        qp.set_a(ROW_EE_SOC + 1 + r, c, -dt * j_lin[(r, c)]);
                    }
                }
                qp.b[ROW_TASK + r] = b[r];
            }
            for i in 0..NA {
                for c in 0..NA {
                    qp.set_a(ROW_TAU + i, NB + c, m_r[(i, c)]);
                    qp.set_a(ROW_TAU + NA + i, NB + c, -m_r[(i, c)]);
                }
                // tau_cmd = M_r x + c_r - gf g within [lo, hi].
                let off = c_r[i] - gf * g_r[i];
                qp.b[ROW_TAU + i] = tau_hi[i] - off;
                qp.b[ROW_TAU + NA + i] = -(tau_lo[i] - off);
                qp.b[ROW_JOINT + i] = j_hi[i];
                qp.b[ROW_JOINT + NA + i] = -j_lo[i];
            }
            for r2 in 0..2 {
                qp.b[ROW_BASE_ACC_SOC + 1 + r2] = d[r2];
                qp.set_a(ROW_BASE_SOC + 1 + r2, r2, -dt);
                qp.b[ROW_BASE_SOC + 1 + r2] = self.state.base_velocity[r2] + dt * d[r2];
            }
            qp.b[ROW_BASE_ACC_SOC] = self.limits.base_accel;
            qp.b[ROW_YAW] = yaw_hi;
            qp.b[ROW_YAW + 1] = -yaw_lo;
            qp.b[ROW_BASE_SOC] = self.limits.base_speed;
            qp.b[ROW_EE_SOC] = self.config.ee_speed_cap_m_per_s;
            let v_ee0 = j_lin * (qd0 + d * dt);
            for r3 in 0..3 {
                qp.b[ROW_EE_SOC + 1 + r3] = v_ee0[r3];
            }
            let fast = if self.force_qp {
                None
            } else {
                qp.solve_active_set(rho)
            };
            if fast.is_some()
                && let Some(worst) = self.cross_check
                && let Some(e) = qp.cross_check()
            {
                self.cross_check = Some(worst.max(e));
            }
            let outcome = match fast {
                Some(_) => QpOutcome::Solved,
                None => qp.solve(),
            };
            match outcome {
                QpOutcome::Solved => {
                    let sol = qp.solution();
                    let x = VecN::from_column_slice(&sol[..NV]);
                    let slack: f64 = sol[NV..VAR_JOINT_SLACK].iter().map(|v| v.abs()).sum();
                    let joint_slack: f64 = sol[VAR_JOINT_SLACK..VAR_EE_SLACK]
                        .iter()
                        .map(|v| v.abs())
                        .sum();
                    let mut active = evaluate(&x, 1e-6);
                    active.task_relaxed = slack > 1e-6 * (1.0 + b.amax());
                    active.joint |= joint_slack > 1e-6;
                    active.ee_speed |= sol[VAR_EE_SLACK].abs() > 1e-6;
                    let status = match fast {
                        Some(iterations) => StepStatus::ActiveSet { iterations },
                        None => StepStatus::Qp {
                            iterations: qp.iterations(),
                        },
                    };
                    (x, status, active)
                }
                QpOutcome::Failed(_) => {
                    return self.fallback(FallbackReason::SolverFailed, qd, Some(&g_r));
                }
            }
        };
        // Outputs, clamped to the limits (a net under the solver's tolerance).
        let x_r = x.fixed_rows::<NA>(NB);
        let tau_r = m_r * x_r;
        let mut tau = [0.0; NA];
        for i in 0..NA {
            tau[i] = (tau_r[i] + c_r[i] - gf * g_r[i]).clamp(tau_lo[i], tau_hi[i]);
        }
        let mut v_next =
            self.state.base_velocity + Vector3::new(x[0] + d[0], x[1] + d[1], x[2] + d[2]) * dt;
        // Base: acceleration (its norm, as the base's own controller limits it), speed, yaw rate.
        let dv = Vector2::new(
            v_next.x - self.state.base_velocity.x,
            v_next.y - self.state.base_velocity.y,
        );
        let amax = self.limits.base_accel * dt;
        let dv = if dv.norm() > amax {
            dv * (amax / dv.norm())
        } else {
            dv
        };
        let v_xy = Vector2::new(self.state.base_velocity.x, self.state.base_velocity.y) + dv;
        let n = v_xy.norm();
        let v_xy = if n > self.limits.base_speed {
            v_xy * (self.limits.base_speed / n)
        } else {
            v_xy
        };
        v_next.x = v_xy.x;
        v_next.y = v_xy.y;
        let ymax = self.limits.yaw_accel * dt;
        v_next.z = (self.state.base_velocity.z
            + (v_next.z - self.state.base_velocity.z).clamp(-ymax, ymax))
        .clamp(-self.limits.yaw_rate, self.limits.yaw_rate);
        if holding {
            v_next = Vector3::zeros();
        }
        // The base's velocity loop lags the command (first order, `base_lag_s`): lead the command
        // by the planned acceleration so that the base's velocity follows `v_next`, within the
        // speed and yaw-rate limits.
        let mut v_cmd =
            v_next + (v_next - self.state.base_velocity) * (self.limits.base_lag_s / dt);
        let n_cmd = Vector2::new(v_cmd.x, v_cmd.y).norm();
        if n_cmd > self.limits.base_speed {
            v_cmd.x *= self.limits.base_speed / n_cmd;
            v_cmd.y *= self.limits.base_speed / n_cmd;
        }
        v_cmd.z = v_cmd.z.clamp(-self.limits.yaw_rate, self.limits.yaw_rate);
        if holding {
            v_cmd = Vector3::zeros();
        }
        let body = rot.transpose() * Vector2::new(v_cmd.x, v_cmd.y);
        let twist = [body.x, body.y, v_cmd.z];
        if !(finite(&tau) && finite(&twist)) {
            return self.fallback(FallbackReason::NonFiniteOutput, qd, Some(&g_r));
        }
        self.state.prev_tau = tau;
        self.state.base_velocity = v_next;
        let mut arm_qd = [0.0; NA];
        for i in 0..NA {
            arm_qd[i] = qd[NB + i];
            // What the model predicts for the torque sent (after the clamp): x + d.
            self.state.prev_predicted[i] = x[NB + i] + d[NB + i];
        }
        self.state.prev_qd_arm = Some(arm_qd);
        let mut qdd = [0.0; NV];
        qdd.copy_from_slice(x.as_slice());
        Command {
            arm_torque_nm: tau,
            base_twist: twist,
            status,
            active,
            qdd,
        }
    }

    /// The closed-form law alone for the same inputs, without limits or state changes: the torque
    /// `tau = M qdd + c` it would command (N m, all 10 rows, base rows `M_adm qdd_v`) and `qdd`. For
    /// tests of the QP against the law.
    pub fn closed_form_torque(&mut self, input: &ControlInput) -> Option<([f64; NA], [f64; NV])> {
        let (saved, force_qp) = (self.state, self.force_qp);
        self.force_qp = false;
        // Relax every limit by using a copy of the limits that cannot bind.
        let limits = self.limits.clone();
        let cap = self.config.ee_speed_cap_m_per_s;
        self.limits.tau_max = [1e12; NA];
        self.limits.tau_step = 1e12;
        self.limits.qd_max = [1e12; NA];
        self.limits.qdd_max = [1e12; NA];
        self.limits.q_min = [-1e12; NA];
        self.limits.q_max = [1e12; NA];
        self.limits.base_speed = 1e12;
        self.limits.base_accel = 1e12;
        self.limits.yaw_rate = 1e12;
        self.limits.yaw_accel = 1e12;
        self.config.ee_speed_cap_m_per_s = 1e12;
        let c = self.step(input);
        self.limits = limits;
        self.config.ee_speed_cap_m_per_s = cap;
        (self.state, self.force_qp) = (saved, force_qp);
        (c.status == StepStatus::ClosedForm).then_some((c.arm_torque_nm, c.qdd))
    }
}
