//! The whole-body impedance controller: built once, then [`WholeBodyController::step`] every tick
//! (1 kHz), allocation-free. The equations are in `docs/controller.md`.
//!
//! A step is a sequence of named stages: [`inputs_finite`] (else the fallback), the dynamics at
//! (q, qd) (`dynamics`), the
//! target (the hold's pose or the reference), the gains (`gains.rs`), the law (`law`: the
//! impedance, the null space, the base's plan, the closed form), the limits of the tick
//! (`tick_limits`, `limits.rs`), the QP when a limit binds (`solve_qp`, filled by `qp.rs`), and the
//! outputs (`output`: the torque clamped, the base's command from `base.rs`).

use crate::base::{BaseFollow, base_command, base_follows_ee};
use crate::command::{
    ActiveLimits, Command, ControlInput, FallbackReason, Gains, Preset, Reference, StepStatus,
};
use crate::config::ControllerConfig;
use crate::error::ControlError;
use crate::gains::{GainState, preset_of};
use crate::limits::{Limits, TickLimits, linear_rows};
use crate::qp::{QpOutcome, Solution, Task, TaskQp};
use crate::weighted::{Mat6N, MatN, NA, NB, NV, VecN, WeightedInverse, weighted_inverse};
use mocaman_robot::spatial::log3;
use mocaman_robot::{
    Data, Model, RobotConfig, Se3, crba, forward_kinematics_second_order, frame_jacobian,
    frame_jdot_qd, generalized_gravity, nonlinear_effects, update_frame_placement,
};
use mocaman_safety::MotionPermission;
use nalgebra::{Matrix6, Vector3, Vector6};

/// The controller: description (model, limits, settings), workspace and state.
pub struct WholeBodyController {
    pub(crate) model: Model,
    data: Data,
    ee: usize,
    pub(crate) config: ControllerConfig,
    pub(crate) limits: Limits,
    pub(crate) qp: TaskQp,
    pub(crate) state: MotionState,
    pub(crate) gains: GainState,
    /// The (q, qd) of the cycle's forward kinematics in `data`, when [`Self::forward_kinematics`]
    /// ran it and no step has used it yet: the next step at the same (q, qd) uses it.
    kinematics_at: Option<([f64; NV], [f64; NV])>,
    #[cfg(feature = "diagnostics")]
    pub(crate) diag: Diagnostics,
}

/// The diagnostics' settings (`diagnostics.rs`).
#[cfg(feature = "diagnostics")]
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Diagnostics {
    /// Always call clarabel.
    pub force_qp: bool,
    /// Cross-check the active-set path: the largest difference so far.
    pub cross_check: Option<f64>,
    /// The last QP tick's limits, task and `rho` (for the reference solve).
    pub last_qp: Option<(TickLimits, Vector6<f64>)>,
}

/// What the controller carries from tick to tick, besides the gains.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MotionState {
    /// The base-follows-EE task's relative pose, while a preset with it runs.
    follow: Option<BaseFollow>,
    /// The base's commanded velocity, world frame (the admittance's state).
    pub(crate) base_velocity: Vector3<f64>,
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

impl MotionState {
    fn still(prev_tau: [f64; NA]) -> Self {
        Self {
            follow: None,
            base_velocity: Vector3::zeros(),
            prev_tau,
            hold_pose: None,
            prev_qd_arm: None,
            prev_predicted: [0.0; NA],
            disturbance: [0.0; NA],
        }
    }
}

/// Cut-off of the acceleration-disturbance estimate (Hz).
const DISTURBANCE_CUTOFF_HZ: f64 = 20.0;

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Every input finite, the goal's weights positive and its stiffness non-negative.
pub fn inputs_finite(input: &ControlInput) -> bool {
    let (q, qd) = (&input.q, &input.qd);
    let goal = &input.goal;
    let r = &goal.reference;
    finite(q)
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
            .is_none_or(|k| k.is_finite() && k >= 0.0)
}

/// The dynamics at (q, qd): the EE's pose, Jacobian and drift, the mass matrix, the arm's bias
/// and gravity torques.
struct Dynamics {
    pose: Se3,
    j: Mat6N,
    jdot_qd: Vector6<f64>,
    m_full: MatN,
    c_r: [f64; NA],
    g_r: [f64; NA],
}

/// The law's result: the task's right-hand side, the plan and the closed form.
struct Law {
    b: Vector6<f64>,
    x_plan: VecN,
    x_cf: VecN,
}

impl WholeBodyController {
    /// Build the controller for `model` (MOCA: base x, y, yaw then 7 arm joints), the robot
    /// configuration it was loaded with, the controller settings and the tick `dt_s`.
    pub fn new(
        model: Model,
        robot: &RobotConfig,
        config: ControllerConfig,
        dt_s: f64,
    ) -> Result<Self, ControlError> {
        config.validate()?;
        let limits = Limits::new(&model, robot, config.joint_limit_margin_rad, dt_s)?;
        let ee = model
            .frame_id(&robot.frames.end_effector)
            .map_err(|e| ControlError::Model(e.to_string()))?;
        let al = &robot.arm_limits;
        if config.ee_speed_cap_m_per_s > al.ee_speed_max_m_per_s {
            return Err(ControlError::Field {
                field: "ee_speed_cap_m_per_s".into(),
                message: format!(
                    "{} is above the robot's ee_speed_max_m_per_s {}",
                    config.ee_speed_cap_m_per_s, al.ee_speed_max_m_per_s
                ),
            });
        }
        let qp = TaskQp::new().ok_or(ControlError::Solver)?;
        let data = Data::new(&model);
        Ok(Self {
            model,
            data,
            ee,
            limits,
            qp,
            state: MotionState::still([0.0; NA]),
            gains: GainState::at(preset_of(&config, Preset::Autonomous)),
            kinematics_at: None,
            config,
            #[cfg(feature = "diagnostics")]
            diag: Default::default(),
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

    /// The cycle's forward kinematics at `q`, `qd` (placements, velocities and the acceleration
    /// drift): the one pass of a cycle, so that what reads the robot's pose before the step (the
    /// admittance interface, the supervisor) and the step itself see the same kinematics. The
    /// next [`Self::step`] at the same (q, qd) uses it instead of running its own. Read the frames
    /// with [`Self::world_from_frame`].
    pub fn forward_kinematics(&mut self, q: &[f64; NV], qd: &[f64; NV]) {
        forward_kinematics_second_order(&self.model, &mut self.data, q, qd, None);
        self.kinematics_at = Some((*q, *qd));
    }

    /// `world_from_frame` of the model's frame `frame` at the configuration of the latest
    /// [`Self::forward_kinematics`] or step.
    pub fn world_from_frame(&mut self, frame: usize) -> Se3 {
        update_frame_placement(&self.model, &mut self.data, frame)
    }

    /// The linear velocity (m/s, world axes) of the origin of the model's frame `frame` at the
    /// (q, qd) of the latest [`Self::forward_kinematics`] or step: `J qd` from the forward pass,
    /// not a difference of successive poses (which reads every step of a pose measured at a
    /// lower rate than the cycle's, as a base's odometry, as a burst of speed).
    pub fn world_velocity_of_frame(&mut self, frame: usize) -> nalgebra::Vector3<f64> {
        mocaman_robot::frame_velocity(&self.model, &mut self.data, frame).lin
    }

    /// Reset the state to a still robot: base velocity zero, previous torque `prev_tau` (what the
    /// robot is commanded now), stiffness and weights at `preset` without a ramp.
    pub fn reset_with_preset(&mut self, preset: Preset, prev_tau: [f64; NA]) {
        self.state = MotionState {
            prev_predicted: self.state.prev_predicted,
            ..MotionState::still(prev_tau)
        };
        self.gains = GainState::at(preset_of(&self.config, preset));
    }

    /// Set the torque the robot is commanded now (the torque-rate limit starts from it).
    pub fn set_previous_torque(&mut self, tau: [f64; NA]) {
        self.state.prev_tau = tau;
    }

    /// The stiffness in effect (after the rate limit): (N/m x3, N m/rad x3).
    pub fn stiffness(&self) -> [f64; 6] {
        self.gains.stiffness()
    }

    /// The gains in effect after the last tick.
    pub fn gains(&self) -> Gains {
        self.gains.gains()
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Always call clarabel (the diagnostics' `set_force_qp`; never in a build without them).
    fn force_qp(&self) -> bool {
        #[cfg(feature = "diagnostics")]
        {
            self.diag.force_qp
        }
        #[cfg(not(feature = "diagnostics"))]
        {
            false
        }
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
        let (lo, hi) = self.limits.torque(&self.state.prev_tau, g);
        let mut tau = [0.0; NA];
        let qd_ok = finite(qd);
        for i in 0..NA {
            let damping = if qd_ok {
                -self.config.fallback_damping_nms_per_rad[i] * qd[NB + i]
            } else {
                0.0
            };
            let gravity = if self.limits.robot_adds_gravity || g_r.is_none() {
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

    /// One control tick.
    pub fn step(&mut self, input: &ControlInput) -> Command {
        let command = self.step_once(input);
        #[cfg(feature = "diagnostics")]
        crate::recorded::record(input, &command);
        command
    }

    /// [`WholeBodyController::step`]'s stages.
    fn step_once(&mut self, input: &ControlInput) -> Command {
        let (q, qd) = (&input.q, &input.qd);
        let goal = &input.goal;
        if !inputs_finite(input) {
            return self.fallback(FallbackReason::NonFiniteInput, qd, None);
        }
        let dy = self.dynamics(q, qd);
        if input.permission == MotionPermission::Stop {
            self.state.hold_pose = None;
            return self.fallback(FallbackReason::Stopped, qd, Some(&dy.g_r));
        }
        let m = self.whole_body_inertia(&dy.m_full);
        // Goal, filtered by the permission: Hold keeps the pose at the moment the hold began.
        let holding = input.permission == MotionPermission::Hold;
        let (target_pose, twist_d, accel_d) = self.target(&goal.reference, &dy.pose, holding);
        let (k, w, w_c) = self
            .gains
            .step(&self.config, goal, holding, self.limits.dt_s);
        let Some(wi) = weighted_inverse(&m, &dy.j, &w) else {
            return self.fallback(FallbackReason::SingularTask, qd, Some(&dy.g_r));
        };
        let wi_c = if w_c == w {
            wi
        } else {
            match wi.reweighted(&dy.j, &w_c) {
                Some(wi_c) => wi_c,
                None => return self.fallback(FallbackReason::SingularTask, qd, Some(&dy.g_r)),
            }
        };
        let target = (target_pose, twist_d, accel_d);
        let law = self.law(input, &dy, &wi, &wi_c, &k, &target, holding);
        let lim = self.tick_limits(input, &dy, &m, &wi);
        let closed_form_active = lim.active(&law.x_cf, 0.0);
        let (x, status, active) = if !closed_form_active.any() && !self.force_qp() {
            (law.x_cf, StepStatus::ClosedForm, ActiveLimits::default())
        } else {
            match self.solve_qp(&m, &dy.j, &w_c, &wi_c, &law, &lim) {
                Some(solved) => solved,
                None => return self.fallback(FallbackReason::SolverFailed, qd, Some(&dy.g_r)),
            }
        };
        self.output(&x, &lim, qd, q[2], holding, status, active, &dy.g_r)
    }

    /// The dynamics at (q, qd).
    fn dynamics(&mut self, q: &[f64; NV], qd: &[f64; NV]) -> Dynamics {
        // The cycle's pass, unless `forward_kinematics` ran it at this (q, qd); taken, since the
        // algorithms below overwrite the velocities and accelerations in `data`.
        if self.kinematics_at.take() != Some((*q, *qd)) {
            forward_kinematics_second_order(&self.model, &mut self.data, q, qd, None);
        }
        let (model, data) = (&self.model, &mut self.data);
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
        Dynamics {
            pose,
            j,
            jdot_qd,
            m_full,
            c_r,
            g_r,
        }
    }

    /// The whole-body inertia: the base's virtual admittance `M_adm` and the arm's block of `M`
    /// (paper eq. 1-2).
    fn whole_body_inertia(&self, m_full: &MatN) -> MatN {
        let mut m = MatN::zeros();
        for i in 0..NB {
            m[(i, i)] = self.limits.m_adm[i];
        }
        for r in 0..NA {
            for c in 0..NA {
                m[(NB + r, NB + c)] = m_full[(NB + r, NB + c)];
            }
        }
        m
    }

    /// The EE's target: the pose held since the hold began (still), or the reference.
    fn target(
        &mut self,
        r: &Reference,
        pose: &Se3,
        holding: bool,
    ) -> (Se3, Vector6<f64>, Vector6<f64>) {
        if holding {
            self.state.hold_pose.get_or_insert(*pose);
        } else {
            self.state.hold_pose = None;
        }
        match self.state.hold_pose {
            Some(p) => (p, Vector6::zeros(), Vector6::zeros()),
            None => (
                r.world_from_ee,
                Vector6::from_column_slice(&r.twist),
                Vector6::from_column_slice(&r.accel),
            ),
        }
    }

    /// The law (docs/controller.md, "The law"): the task `b = b_plan + b_correction`, the plan
    /// `x_plan` (W distributes the reference's acceleration and the null space; where the base
    /// follows the EE, the base's part is that task's) and the closed form
    /// `x = x_plan + Jbar_C (b - J x_plan)`.
    #[allow(clippy::too_many_arguments)]
    fn law(
        &mut self,
        input: &ControlInput,
        dy: &Dynamics,
        wi: &WeightedInverse,
        wi_c: &WeightedInverse,
        k: &[f64; 6],
        target: &(Se3, Vector6<f64>, Vector6<f64>),
        holding: bool,
    ) -> Law {
        let (q, qd, goal) = (&input.q, &input.qd, &input.goal);
        let (pose, j) = (&dy.pose, &dy.j);
        let (target_pose, twist_d, accel_d) = target;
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
        let b_plan = accel_d - dy.jdot_qd;
        let b = b_plan - wi.lambda_inv * (kd * e + dd * e_v);
        // Soft null space: the posture, and the base's own task.
        let mut gamma_n = VecN::zeros();
        for i in 0..NV {
            gamma_n[i] = self.config.null_space_stiffness[i] * (self.config.posture[i] - q[i])
                - self.config.null_space_damping[i] * qd[i];
        }
        let follows = preset_of(&self.config, goal.preset).base_follows_ee;
        let base_plan = match follows.filter(|_| !holding && goal.weights.is_none()) {
            Some(stiffness) => Some(base_follows_ee(
                &mut self.state.follow,
                &self.limits,
                pose,
                twist_d,
                accel_d,
                q,
                qd,
                &stiffness,
            )),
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
        // The measured wrench's own acceleration, M^-1 J^T F_ext, taken out of the plan: the
        // correction below puts back its task part J M^-1 J^T F_ext, distributed by W_C, so the push
        // moves the EE as the task's stiffness allows and nothing else. Without it, the part of a
        // sustained push outside the task (W is not M, so the W-null space is not dynamically
        // consistent) drifts the posture and the base, which only the soft posture resists: a 40 N
        // push held for a second carried joint 4 past its limit by 0.57 rad (docs/controller.md).
        let mut x_plan = wi.closed_form(j, &b_plan, &gamma_n) - wi.m_inv * (j.transpose() * f_ext);
        if let Some(a) = base_plan {
            x_plan.fixed_rows_mut::<NB>(0).copy_from(&a);
        }
        let x_cf = x_plan + wi_c.jbar_w * (b - j * x_plan);
        Law { b, x_plan, x_cf }
    }

    /// This tick's limits on `x`: the drift, the torque bounds, the joint bounds (with the
    /// disturbance estimate, updated here), the yaw bounds.
    fn tick_limits(
        &mut self,
        input: &ControlInput,
        dy: &Dynamics,
        m: &MatN,
        wi: &WeightedInverse,
    ) -> TickLimits {
        let (q, qd) = (&input.q, &input.qd);
        let j = &dy.j;
        // The drift of the realised acceleration beyond x: the measured external wrench on every joint
        // and the base's virtual damping, d = M^-1 (J^T F_ext - [D_adm v; 0]). Limits bound x + d.
        let f_ext = Vector6::from_column_slice(&input.external_wrench);
        let mut gamma_d = j.transpose() * f_ext;
        for i in 0..NB {
            gamma_d[i] -= self.limits.d_adm[i] * self.state.base_velocity[i];
        }
        let d = wi.m_inv * gamma_d;
        let (tau_lo, tau_hi) = self.limits.torque(&self.state.prev_tau, &dy.g_r);
        let m_arm_diag: [f64; NA] = std::array::from_fn(|i| m[(NB + i, NB + i)]);
        let (mut j_lo, mut j_hi) = self.limits.joints(&self.config, q, qd, &m_arm_diag);
        let dt = self.limits.dt_s;
        // The disturbance estimate: realised minus predicted acceleration, low-passed.
        if let Some(prev) = self.state.prev_qd_arm {
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * DISTURBANCE_CUTOFF_HZ * dt).exp();
            for i in 0..NA {
                let realised = (qd[NB + i] - prev[i]) / dt;
                let e = realised - self.state.prev_predicted[i] - self.state.disturbance[i];
                self.state.disturbance[i] += alpha * e;
            }
        }
        for i in 0..NA {
            j_lo[i] -= d[NB + i] + self.state.disturbance[i];
            j_hi[i] -= d[NB + i] + self.state.disturbance[i];
        }
        let mut qd0 = VecN::from_column_slice(qd);
        for i in 0..NB {
            qd0[i] = self.state.base_velocity[i];
        }
        let v = self.state.base_velocity;
        let l = &self.limits;
        TickLimits {
            m_r: m.fixed_view::<NA, NA>(NB, NB).into_owned(),
            c_r: dy.c_r,
            g_r: dy.g_r,
            gf: l.gravity_factor(),
            tau_lo,
            tau_hi,
            j_lo,
            j_hi,
            yaw_lo: ((-l.yaw_rate - v[2]) / dt).max(-l.yaw_accel) - d[2],
            yaw_hi: ((l.yaw_rate - v[2]) / dt).min(l.yaw_accel) - d[2],
            d,
            base_velocity: v,
            qd0,
            j_lin: linear_rows(j),
            base_speed: l.base_speed,
            base_accel: l.base_accel,
            ee_speed_cap: self.config.ee_speed_cap_m_per_s,
            dt,
        }
    }

    /// The QP (`qp.rs`) when a limit binds: the active-set path, else clarabel; `None` when the
    /// solver fails.
    fn solve_qp(
        &mut self,
        m: &MatN,
        j: &Mat6N,
        w_c: &VecN,
        wi_c: &WeightedInverse,
        law: &Law,
        lim: &TickLimits,
    ) -> Option<(VecN, StepStatus, ActiveLimits)> {
        let b = &law.b;
        let x0 = law.x_plan;
        let nu = wi_c.lambda_w * (b - j * x0);
        let task = Task {
            m,
            w_c,
            x0: &x0,
            j,
            b,
            nu: &nu,
        };
        let rho = self.qp.fill(&task, lim);
        // The active-set path, then the extended one (cones, many limits, relaxed rows), then
        // clarabel, the last resort.
        let fast = if self.force_qp() {
            None
        } else {
            match self.qp.solve_active_set(rho) {
                Some(iterations) => Some(StepStatus::ActiveSet { iterations }),
                None => self
                    .qp
                    .solve_cone_set(rho)
                    .map(|(solves, _)| StepStatus::Extended { solves }),
            }
        };
        #[cfg(feature = "diagnostics")]
        {
            self.diag.last_qp = Some((*lim, *b));
            self.cross_check(fast.is_some());
        }
        let outcome = match fast {
            Some(_) => QpOutcome::Solved,
            None => {
                let outcome = self.qp.solve();
                if outcome == QpOutcome::Solved && !self.force_qp() {
                    self.qp.warm_start_from_solver(rho);
                }
                outcome
            }
        };
        match outcome {
            QpOutcome::Solved => {
                let sol = self.qp.read();
                let x = sol.x;
                let active = active_of(&sol, lim, b);
                let status = match fast {
                    Some(status) => status,
                    None => StepStatus::Qp {
                        iterations: self.qp.iterations(),
                    },
                };
                Some((x, status, active))
            }
            QpOutcome::Failed(_) => None,
        }
    }

    /// The command: the torque of `x`, clamped to the limits (a net under the solver's tolerance);
    /// the base's command; the fallback when either is not finite; the state for the next tick.
    #[allow(clippy::too_many_arguments)]
    fn output(
        &mut self,
        x: &VecN,
        lim: &TickLimits,
        qd: &[f64; NV],
        yaw: f64,
        holding: bool,
        status: StepStatus,
        active: ActiveLimits,
        g_r: &[f64; NA],
    ) -> Command {
        let (c_r, gf, d) = (&lim.c_r, lim.gf, &lim.d);
        let x_r = x.fixed_rows::<NA>(NB);
        let tau_r = lim.m_r * x_r;
        let mut tau = [0.0; NA];
        for i in 0..NA {
            tau[i] = (tau_r[i] + c_r[i] - gf * g_r[i]).clamp(lim.tau_lo[i], lim.tau_hi[i]);
        }
        let a = Vector3::new(x[0] + d[0], x[1] + d[1], x[2] + d[2]);
        let (v_next, twist) =
            base_command(&self.limits, &self.state.base_velocity, a, yaw, holding);
        if !(finite(&tau) && finite(&twist)) {
            return self.fallback(FallbackReason::NonFiniteOutput, qd, Some(g_r));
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
}

/// The limits a QP solution reaches, its relaxed task and slacks included.
pub(crate) fn active_of(sol: &Solution, lim: &TickLimits, b: &Vector6<f64>) -> ActiveLimits {
    let mut active = lim.active(&sol.x, 1e-6);
    active.task_relaxed = sol.task_slack > 1e-6 * (1.0 + b.amax());
    active.joint |= sol.joint_slack > 1e-6;
    active.ee_speed |= sol.ee_slack > 1e-6;
    active
}
