//! The limits the controller enforces: the robot's own (torque, torque rate, joint position,
//! velocity and acceleration, base speed, acceleration and yaw; from the URDF and the robot
//! configuration), turned each tick into bounds on the law's acceleration `x` ([`TickLimits`]),
//! which both the closed form's check and the QP read.

use crate::command::ActiveLimits;
use crate::config::ControllerConfig;
use crate::error::ControlError;
use crate::weighted::{Mat6N, NA, NB, NV, VecN};
use mocaman_robot::{JointKind, Model, RobotConfig};
use nalgebra::{SMatrix, Vector2, Vector3};

/// The limits the controller enforces, from the model and the robot configuration.
#[derive(Clone, Debug)]
pub(crate) struct Limits {
    /// Arm torque limits (N m), URDF `effort`.
    pub tau_max: [f64; NA],
    /// Largest torque change per tick (N m).
    pub tau_step: f64,
    /// Arm joint speed limits (rad/s), URDF `velocity`.
    pub qd_max: [f64; NA],
    /// Arm joint acceleration limits (rad/s^2), robot configuration.
    pub qdd_max: [f64; NA],
    /// Arm joint position limits (rad), URDF `lower`, `upper`.
    pub q_min: [f64; NA],
    /// See above.
    pub q_max: [f64; NA],
    /// Base speed (m/s), acceleration (m/s^2), yaw rate (rad/s), yaw acceleration (rad/s^2).
    pub base_speed: f64,
    /// See above.
    pub base_accel: f64,
    /// See above.
    pub yaw_rate: f64,
    /// See above.
    pub yaw_accel: f64,
    /// The base's velocity lag (s, first order).
    pub base_lag_s: f64,
    /// The base's virtual admittance: inertia (kg, kg, kg m^2) and damping.
    pub m_adm: [f64; 3],
    /// See above.
    pub d_adm: [f64; 3],
    /// The robot adds the arm's gravity torque itself (Franka): the limits bound the total.
    pub robot_adds_gravity: bool,
    /// The tick (s).
    pub dt_s: f64,
}

impl Limits {
    /// From the model (MOCA: base x, y, yaw then 7 arm joints) and the robot configuration it was
    /// loaded with, for a tick of `dt_s`; the joint position limits `joint_limit_margin_rad`
    /// inside the robot's (the settings' `joint_limit_margin_rad`).
    pub(crate) fn new(
        model: &Model,
        robot: &RobotConfig,
        joint_limit_margin_rad: f64,
        dt_s: f64,
    ) -> Result<Self, ControlError> {
        let bad = |m: String| Err(ControlError::Model(m));
        if model.nv() != NV {
            return bad(format!(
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
            return bad(
                "the first three joints must be the configured mobile base (x, y, yaw)".into(),
            );
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return bad(format!("dt {dt_s} s must be finite and > 0"));
        }
        let al = &robot.arm_limits;
        if al.joint_accel_max_rad_per_s2.len() != NA {
            return bad(format!(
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
            robot_adds_gravity: robot.robot_compensates_arm_gravity,
            dt_s,
        };
        for i in 0..NA {
            let j = &model.joints[NB + 1 + i];
            if !(j.limits.effort.is_finite()
                && j.limits.velocity.is_finite()
                && j.limits.lower.is_finite()
                && j.limits.upper.is_finite())
            {
                return bad(format!(
                    "joint '{}' needs finite position, velocity and effort limits",
                    j.name
                ));
            }
            limits.tau_max[i] = j.limits.effort;
            limits.qd_max[i] = j.limits.velocity;
            let margin = joint_limit_margin_rad;
            if j.limits.upper - j.limits.lower <= 2.0 * margin {
                return bad(format!(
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
        Ok(limits)
    }

    /// 1 when the robot adds the arm's gravity itself, else 0: the commanded torque is
    /// `tau_cmd = tau - gf g`.
    pub(crate) fn gravity_factor(&self) -> f64 {
        if self.robot_adds_gravity { 1.0 } else { 0.0 }
    }

    /// Merged bounds of the commanded arm torque (N m) this tick: torque limit and rate limit,
    /// from the torque commanded last tick `prev_tau`.
    pub(crate) fn torque(&self, prev_tau: &[f64; NA], g_r: &[f64; NA]) -> ([f64; NA], [f64; NA]) {
        let (mut lo, mut hi) = ([0.0; NA], [0.0; NA]);
        let gf = self.gravity_factor();
        for i in 0..NA {
            // Total torque tau_cmd + gf g within +-tau_max; tau_cmd within prev +- step.
            let t_lo = -self.tau_max[i] - gf * g_r[i];
            let t_hi = self.tau_max[i] - gf * g_r[i];
            let r_lo = prev_tau[i] - self.tau_step;
            let r_hi = prev_tau[i] + self.tau_step;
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
    pub(crate) fn joints(
        &self,
        config: &ControllerConfig,
        q: &[f64; NV],
        qd: &[f64; NV],
        m_arm_diag: &[f64; NA],
    ) -> ([f64; NA], [f64; NA]) {
        let (mut lo, mut hi) = ([0.0; NA], [0.0; NA]);
        let dt = self.dt_s;
        let l = self;
        for i in 0..NA {
            let (qi, vi) = (q[NB + i], qd[NB + i]);
            let brake = config.braking_fraction * l.qdd_max[i];
            let jerk = JERK_FRACTION * l.tau_step / dt / m_arm_diag[i].max(1e-9);
            // The largest acceleration towards a limit `distance` ahead at speed `v` towards it.
            let towards = |distance: f64, v: f64| -> f64 {
                if distance >= 0.0 {
                    max_accel_towards(distance, v, jerk, brake, dt, l.qdd_max[i])
                } else {
                    // Beyond the limit: back at a speed proportional to the excess.
                    let v_back = (config.limit_return_gain_per_s * -distance).min(l.qd_max[i]);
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

/// This tick's bounds on the law's acceleration `x` and what they are made of: the drift `d`
/// (the realised acceleration is `x + d`), the arm's inertia and bias torques, the base's
/// velocity and the EE's linear Jacobian. The closed form is checked against them
/// ([`TickLimits::active`]) and the QP is filled from them (`qp.rs`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct TickLimits {
    /// The arm block of the whole-body inertia `M_r` (kg m^2).
    pub m_r: SMatrix<f64, NA, NA>,
    /// The arm's Coriolis, centrifugal and gravity torques `c_r` (N m).
    pub c_r: [f64; NA],
    /// The arm's gravity torques `g_r` (N m).
    pub g_r: [f64; NA],
    /// [`Limits::gravity_factor`].
    pub gf: f64,
    /// Bounds of the commanded torque (N m).
    pub tau_lo: [f64; NA],
    /// See above.
    pub tau_hi: [f64; NA],
    /// Bounds of the arm's `x` (rad/s^2), the drift and the disturbance taken off.
    pub j_lo: [f64; NA],
    /// See above.
    pub j_hi: [f64; NA],
    /// Bounds of the base's yaw `x` (rad/s^2), the drift taken off.
    pub yaw_lo: f64,
    /// See above.
    pub yaw_hi: f64,
    /// The drift `d` (m/s^2, rad/s^2).
    pub d: VecN,
    /// The base's commanded velocity, world frame (m/s, m/s, rad/s).
    pub base_velocity: Vector3<f64>,
    /// The velocity the EE's speed is measured from: the base's commanded, the arm's measured.
    pub qd0: VecN,
    /// The EE's linear Jacobian, world-aligned (3 x 10).
    pub j_lin: SMatrix<f64, 3, NV>,
    /// The base's speed and acceleration limits (m/s, m/s^2).
    pub base_speed: f64,
    /// See above.
    pub base_accel: f64,
    /// The EE speed cap (m/s).
    pub ee_speed_cap: f64,
    /// The tick (s).
    pub dt: f64,
}

impl TickLimits {
    /// The limits a candidate acceleration `x` reaches, within `tol`.
    pub(crate) fn active(&self, x: &VecN, tol: f64) -> ActiveLimits {
        let (tau_lo, tau_hi, j_lo, j_hi) = (&self.tau_lo, &self.tau_hi, &self.j_lo, &self.j_hi);
        let (c_r, g_r, gf, d, dt) = (&self.c_r, &self.g_r, self.gf, &self.d, self.dt);
        let mut a = ActiveLimits::default();
        let x_r = x.fixed_rows::<NA>(NB);
        let tau = self.m_r * x_r;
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
        if a_xy.norm() > self.base_accel - tol
            || x[2] > self.yaw_hi - tol
            || x[2] < self.yaw_lo + tol
        {
            a.base_accel = true;
        }
        let v_xy = Vector2::new(
            self.base_velocity[0] + dt * (x[0] + d[0]),
            self.base_velocity[1] + dt * (x[1] + d[1]),
        );
        if v_xy.norm() > self.base_speed - tol {
            a.base_speed = true;
        }
        let v_ee = self.j_lin * (self.qd0 + (x + d) * dt);
        if v_ee.norm() > self.ee_speed_cap - tol {
            a.ee_speed = true;
        }
        a
    }
}

/// The EE's linear rows of a Jacobian.
pub(crate) fn linear_rows(j: &Mat6N) -> SMatrix<f64, 3, NV> {
    j.fixed_rows::<3>(0).into_owned()
}
