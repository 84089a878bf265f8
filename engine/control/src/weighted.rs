//! The weighted dynamically consistent pseudo-inverse and null-space projector (paper eq. 3-4, in the
//! precise form of docs/spec.md §Controller).
//!
//! With `W = diag(w) > 0` and the metric `A = W^(1/2) M W^(1/2)`:
//! `Lambda = (J M^-1 J^T)^-1`, `Lambda_W = (J A^-1 J^T)^-1`, `Jbar_W = A^-1 J^T Lambda_W`.
//! A task wrench F maps to `qdd = Jbar_W Lambda^-1 F`, `tau = M qdd`; `qdd` is the A-weighted
//! least-norm acceleration with `J qdd = Lambda^-1 F`, so weights redistribute motion among joints
//! without changing the task acceleration. The projector `N = I - M Jbar_W J M^-1` satisfies
//! `J M^-1 N tau0 = 0` for every `tau0`.

use nalgebra::{Matrix6, SMatrix, SVector};

/// Generalised coordinates of MOCA: 3 base + 7 arm.
pub const NV: usize = 10;
/// Base coordinates (x, y, yaw).
pub const NB: usize = 3;
/// Arm joints.
pub const NA: usize = 7;

/// 10 x 10.
pub type MatN = SMatrix<f64, NV, NV>;
/// 6 x 10 (a task Jacobian).
pub type Mat6N = SMatrix<f64, 6, NV>;
/// 10 x 6.
pub type MatN6 = SMatrix<f64, NV, 6>;
/// A generalised vector.
pub type VecN = SVector<f64, NV>;

/// The weighted inverse and what it is built from, for one (M, J, W).
#[derive(Clone, Copy, Debug)]
pub struct WeightedInverse {
    /// `M^-1`.
    pub m_inv: MatN,
    /// `A^-1 = W^-1/2 M^-1 W^-1/2`.
    pub a_inv: MatN,
    /// `Lambda^-1 = J M^-1 J^T` (the task's inverse inertia).
    pub lambda_inv: Matrix6<f64>,
    /// `Lambda = (J M^-1 J^T)^-1` (kg, kg m, kg m^2 blocks).
    pub lambda: Matrix6<f64>,
    /// `Lambda_W = (J A^-1 J^T)^-1`.
    pub lambda_w: Matrix6<f64>,
    /// `Jbar_W = A^-1 J^T Lambda_W` (10 x 6): `J Jbar_W = I`.
    pub jbar_w: MatN6,
}

/// Build the weighted inverse for inertia `m` (SPD), Jacobian `j` (rank 6) and weights `w` (> 0).
/// `None` when M or a task inertia is not positive definite (a singular Jacobian).
pub fn weighted_inverse(m: &MatN, j: &Mat6N, w: &VecN) -> Option<WeightedInverse> {
    let m_inv = m.cholesky()?.inverse();
    let s = w.map(|x| 1.0 / x.sqrt());
    let a_inv = MatN::from_fn(|r, c| s[r] * m_inv[(r, c)] * s[c]);
    let lambda_inv = j * m_inv * j.transpose();
    let lambda = lambda_inv.cholesky()?.inverse();
    let lambda_w = (j * a_inv * j.transpose()).cholesky()?.inverse();
    let jbar_w = a_inv * j.transpose() * lambda_w;
    Some(WeightedInverse {
        m_inv,
        a_inv,
        lambda_inv,
        lambda,
        lambda_w,
        jbar_w,
    })
}

impl WeightedInverse {
    /// The same (M, J) with other weights `w` (> 0): reuses `M^-1` and `Lambda`, so it costs a
    /// 6 x 6 Cholesky instead of the 10 x 10 one. `None` when the weighted task inertia is not
    /// positive definite.
    pub fn reweighted(&self, j: &Mat6N, w: &VecN) -> Option<WeightedInverse> {
        let s = w.map(|x| 1.0 / x.sqrt());
        let a_inv = MatN::from_fn(|r, c| s[r] * self.m_inv[(r, c)] * s[c]);
        let lambda_w = (j * a_inv * j.transpose()).cholesky()?.inverse();
        let jbar_w = a_inv * j.transpose() * lambda_w;
        Some(WeightedInverse {
            a_inv,
            lambda_w,
            jbar_w,
            ..*self
        })
    }

    /// Joint torques `tau = M Jbar_W Lambda^-1 F` of a task wrench F.
    pub fn task_torque(&self, m: &MatN, f: &SVector<f64, 6>) -> VecN {
        m * (self.jbar_w * (self.lambda_inv * f))
    }

    /// The dynamically consistent null-space projector `N = I - M Jbar_W J M^-1`.
    pub fn null_space_projector(&self, m: &MatN, j: &Mat6N) -> MatN {
        MatN::identity() - m * self.jbar_w * j * self.m_inv
    }

    /// The closed-form acceleration of the law: `Jbar_W b + (I - Jbar_W J) M^-1 Gamma_n`, i.e.
    /// `Jbar_W b + M^-1 N Gamma_n`, for a task acceleration `b` and a null-space torque `Gamma_n`.
    pub fn closed_form(&self, j: &Mat6N, b: &SVector<f64, 6>, gamma_n: &VecN) -> VecN {
        let x0 = self.m_inv * gamma_n;
        self.jbar_w * b + x0 - self.jbar_w * (j * x0)
    }
}
