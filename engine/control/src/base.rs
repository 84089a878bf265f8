//! The base: its plan where it follows the EE (the base-follows-EE task of a preset), and its
//! command (the law's base acceleration through the base's limits, led for its velocity lag, in
//! the base frame).

use crate::limits::Limits;
use crate::weighted::{NB, NV};
use mocaman_robot::Se3;
use nalgebra::{Matrix2, Vector2, Vector3, Vector6};

/// A base vector (x, y, yaw).
pub(crate) type VecB = nalgebra::SVector<f64, NB>;

/// What the base-follows-EE null-space task keeps: the base's pose relative to the EE, taken
/// when the preset began.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BaseFollow {
    /// The base's yaw minus the EE's heading (rad).
    yaw_offset_rad: f64,
    /// The EE's floor position in the base frame (m).
    base_from_ee_xy_m: Vector2<f64>,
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
// The stage's inputs, each one of the law's symbols: a struct would only rename them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn base_follows_ee(
    follow: &mut Option<BaseFollow>,
    limits: &Limits,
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
    let f = *follow.get_or_insert_with(|| BaseFollow {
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
    let (m_adm, d_adm) = (limits.m_adm, limits.d_adm);
    VecB::from_fn(|i, _| {
        let damping = 2.0 * (stiffness[i] * m_adm[i]).sqrt();
        a_d[i]
            + (d_adm[i] * v_d[i] + stiffness[i] * error[i] + damping * (v_d[i] - qd[i])) / m_adm[i]
    })
}

/// The base's next commanded velocity (world frame) and the twist to send (base frame, led for
/// the velocity lag): the law's base acceleration `a` (world, with the drift) through the base's
/// acceleration norm, speed and yaw limits; zero while holding.
pub(crate) fn base_command(
    limits: &Limits,
    base_velocity: &Vector3<f64>,
    a: Vector3<f64>,
    yaw: f64,
    holding: bool,
) -> (Vector3<f64>, [f64; 3]) {
    let dt = limits.dt_s;
    let rot = Matrix2::new(yaw.cos(), -yaw.sin(), yaw.sin(), yaw.cos());
    let mut v_next = base_velocity + a * dt;
    // Base: acceleration (its norm, as the base's own controller limits it), speed, yaw rate.
    let dv = Vector2::new(v_next.x - base_velocity.x, v_next.y - base_velocity.y);
    let amax = limits.base_accel * dt;
    let dv = if dv.norm() > amax {
        dv * (amax / dv.norm())
    } else {
        dv
    };
    let v_xy = Vector2::new(base_velocity.x, base_velocity.y) + dv;
    let n = v_xy.norm();
    let v_xy = if n > limits.base_speed {
        v_xy * (limits.base_speed / n)
    } else {
        v_xy
    };
    v_next.x = v_xy.x;
    v_next.y = v_xy.y;
    let ymax = limits.yaw_accel * dt;
    v_next.z = (base_velocity.z + (v_next.z - base_velocity.z).clamp(-ymax, ymax))
        .clamp(-limits.yaw_rate, limits.yaw_rate);
    if holding {
        v_next = Vector3::zeros();
    }
    // The base's velocity loop lags the command (first order, `base_lag_s`): lead the command
    // by the planned acceleration so that the base's velocity follows `v_next`, within the
    // speed and yaw-rate limits.
    let mut v_cmd = v_next + (v_next - base_velocity) * (limits.base_lag_s / dt);
    let n_cmd = Vector2::new(v_cmd.x, v_cmd.y).norm();
    if n_cmd > limits.base_speed {
        v_cmd.x *= limits.base_speed / n_cmd;
        v_cmd.y *= limits.base_speed / n_cmd;
    }
    v_cmd.z = v_cmd.z.clamp(-limits.yaw_rate, limits.yaw_rate);
    if holding {
        v_cmd = Vector3::zeros();
    }
    let body = rot.transpose() * Vector2::new(v_cmd.x, v_cmd.y);
    (v_next, [body.x, body.y, v_cmd.z])
}
