//! Composite rigid-body algorithm: the joint-space inertia matrix `M(q)`.
//!
//! Featherstone 2008, Table 6.2: composite inertias accumulated from the leaves, each column
//! `M[j, i] = S_j^T (X_j_i I^c_i S_i)` for every ancestor j of i.

use crate::data::Data;
use crate::forward_kinematics::place_joint;
use crate::model::Model;
use nalgebra::DMatrix;

/// `M(q)` (nv x nv; kg m^2, kg m or kg by joint kinds), symmetric positive definite, in
/// `data.mass_matrix`, which is returned. Also updates the joint placements.
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    let n = model.joints.len();
    for i in 1..n {
        place_joint(model, data, i, q[i - 1]);
        data.ycrb[i] = model.bodies[i];
    }
    for i in (1..n).rev() {
        let ji = &model.joints[i];
        let mut f = data.ycrb[i].mul_motion(&ji.motion_subspace());
        let mut k = i;
        loop {
            let jk = &model.joints[k];
            let m = jk.project_force(&f);
            data.mass_matrix[(k - 1, i - 1)] = m;
            data.mass_matrix[(i - 1, k - 1)] = m;
            if jk.parent == 0 {
                break;
            }
            f = data.parent_from_joint[k].act_force(&f);
            k = jk.parent;
        }
        if ji.parent > 0 {
            let moved = data.parent_from_joint[i].act_inertia(&data.ycrb[i]);
            data.ycrb[ji.parent] = data.ycrb[ji.parent].add(&moved);
        }
    }
    &data.mass_matrix
}
