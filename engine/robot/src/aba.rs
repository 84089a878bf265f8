//! Articulated-body algorithm: forward dynamics `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` in O(n).
//!
//! Featherstone 2008, Table 7.1, with gravity entered as a base acceleration `a_0 = -g`.

use crate::data::Data;
use crate::forward_kinematics::place_joint;
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::{DVector, Vector3, Vector6};

fn motion6(m: &Motion) -> Vector6<f64> {
    m.to_vector()
}

/// Forward dynamics for `q`, `qd` and joint torques/forces `tau` (N m or N), each of length nv; the
/// accelerations (rad/s^2 or m/s^2) land in `data.qdd`, which is returned.
pub fn aba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> &'a DVector<f64> {
    let n = model.joints.len();
    data.v[0] = Motion::zero();
    // Pass 1: kinematics, bias terms, rigid-body inertias.
    for i in 1..n {
        let j = &model.joints[i];
        let li = place_joint(model, data, i, q[i - 1]);
        let vj = j.motion_subspace().scale(qd[i - 1]);
        let v = li.act_inv_motion(&data.v[j.parent]).add(&vj);
        data.v[i] = v;
        data.aba_c[i] = v.cross_motion(&vj);
        let body = &model.bodies[i];
        data.aba_ia[i] = body.to_matrix();
        let p = v.cross_force(&body.mul_motion(&v));
        data.aba_pa[i] = Vector6::new(p.lin.x, p.lin.y, p.lin.z, p.ang.x, p.ang.y, p.ang.z);
    }
    // Pass 2: articulated inertias from the leaves.
    for i in (1..n).rev() {
        let j = &model.joints[i];
        let s = motion6(&j.motion_subspace());
        let u = data.aba_ia[i] * s;
        let d = s.dot(&u);
        let uu = tau[i - 1] - s.dot(&data.aba_pa[i]);
        data.aba_u[i] = u;
        data.aba_d[i] = d;
        data.aba_uu[i] = uu;
        if j.parent > 0 {
            let ia = data.aba_ia[i] - u * (u.transpose() / d);
            let pa = data.aba_pa[i] + ia * motion6(&data.aba_c[i]) + u * (uu / d);
            let xf = data.parent_from_joint[i].force_matrix();
            let ia_parent = xf * ia * xf.transpose();
            data.aba_ia[j.parent] += ia_parent;
            let fp = data.parent_from_joint[i].act_force(&Force::from_vector(&pa));
            data.aba_pa[j.parent] +=
                Vector6::new(fp.lin.x, fp.lin.y, fp.lin.z, fp.ang.x, fp.ang.y, fp.ang.z);
        }
    }
    // Pass 3: accelerations from the root.
    data.a_gf[0] = Motion {
        lin: -model.gravity,
        ang: Vector3::zeros(),
    };
    for i in 1..n {
        let j = &model.joints[i];
        let ap = data.parent_from_joint[i]
            .act_inv_motion(&data.a_gf[j.parent])
            .add(&data.aba_c[i]);
        let qdd = (data.aba_uu[i] - data.aba_u[i].dot(&motion6(&ap))) / data.aba_d[i];
        data.qdd[i - 1] = qdd;
        data.a_gf[i] = ap.add(&j.motion_subspace().scale(qdd));
    }
    &data.qdd
}
