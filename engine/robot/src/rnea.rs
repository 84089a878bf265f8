//! Recursive Newton-Euler algorithm: inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)`, and its
//! two special cases, the nonlinear effects (qdd = 0) and the generalised gravity (qd = qdd = 0).
//!
//! Featherstone 2008, Table 5.1, with gravity entered as a base acceleration `a_0 = -g`.

use crate::data::Data;
use crate::forward_kinematics::place_joint;
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::DVector;

/// Inverse dynamics for `q` (rad or m), `qd` (rad/s or m/s), `qdd` (rad/s^2 or m/s^2), each of length
/// nv; the joint torques/forces (N m or N) land in `data.tau`, which is returned.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    pass(model, data, q, Some(qd), Some(qdd), true);
    &data.tau
}

/// Nonlinear effects `C(q, qd) qd + g(q)` (N m or N), in `data.tau`.
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'a DVector<f64> {
    pass(model, data, q, Some(qd), None, true);
    &data.tau
}

/// Generalised gravity `g(q)` (N m or N), in `data.tau`.
pub fn generalized_gravity<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DVector<f64> {
    pass(model, data, q, None, None, true);
    &data.tau
}

fn pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
) {
    let n = model.joints.len();
    data.v[0] = Motion::zero();
    data.a_gf[0] = Motion {
        lin: if gravity {
            -model.gravity
        } else {
            nalgebra::Vector3::zeros()
        },
        ang: nalgebra::Vector3::zeros(),
    };
    for i in 1..n {
        let j = &model.joints[i];
        let li = place_joint(model, data, i, q[i - 1]);
        let s = j.motion_subspace();
        let mut a = li.act_inv_motion(&data.a_gf[j.parent]);
        let v = match qd {
            Some(qd) => {
                let vj = s.scale(qd[i - 1]);
                let v = li.act_inv_motion(&data.v[j.parent]).add(&vj);
                a = a.add(&v.cross_motion(&vj));
                v
            }
            None => Motion::zero(),
        };
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[i - 1]));
        }
        let body = &model.bodies[i];
        let h = body.mul_motion(&v);
        data.f[i] = body.mul_motion(&a).add(&v.cross_force(&h));
        data.v[i] = v;
        data.a_gf[i] = a;
    }
    for i in (1..n).rev() {
        let j = &model.joints[i];
        data.tau[i - 1] = j.project_force(&data.f[i]);
        if j.parent > 0 {
            let fp = data.parent_from_joint[i].act_force(&data.f[i]);
            data.f[j.parent] = data.f[j.parent].add(&fp);
        }
    }
}
