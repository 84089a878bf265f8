//! The extended path's linear solve: one working set at fixed cone multipliers `eta`, an
//! equality-constrained QP solved in closed form (Cholesky of `H` and of `E H^-1 E^T`, on the
//! stack), with its factors kept for Newton's derivatives and the dual steps (`mod.rs`), and
//! optional pin rows (the base cones' corner, `corner.rs`).

use super::problem::*;
use crate::linalg::{chol_factor_n, chol_solve_n};

/// The factors of one working set at fixed `eta`, for the solve and for Newton's derivatives.
pub(super) struct Factors {
    pub(super) chol: nalgebra::Cholesky<f64, nalgebra::Const<10>>,
    /// `H^-1 e_i` by equality row.
    y: [V10; MAX_EQ],
    /// The Cholesky factor of `E H^-1 E^T` (lower).
    l: [[f64; MAX_EQ]; MAX_EQ],
    /// The equality rows `E` (held rows, then pins).
    pub(super) e: [V10; MAX_EQ],
    pub(super) n_rows: usize,
}

impl Factors {
    /// `Z w = H^-1 w - H^-1 E^T (E H^-1 E^T)^-1 E H^-1 w`.
    pub(super) fn z(&self, w: &V10) -> V10 {
        let hw = self.chol.solve(w);
        let mut r = [0.0; MAX_EQ];
        for k in 0..self.n_rows {
            r[k] = self.e[k].dot(&hw);
        }
        chol_solve_n::<MAX_EQ>(&self.l, &mut r, self.n_rows);
        let mut out = hw;
        for k in 0..self.n_rows {
            out -= self.y[k] * r[k];
        }
        out
    }
}

/// The first index of a pin row in [`EqSolution::rows`] (after the task, linear and cone ids).
pub(super) const PIN: usize = N_TASK + N_LIN + N_CONES;

/// Solve the working set at `eta`, with the rows `pins` (`a x = b`) held too (after the working
/// set's rows, their indices `PIN..`).
pub(super) fn eq_solve(
    p: &Problem,
    ws: &WorkingSet,
    eta: &[f64; N_CONES],
    pins: &[([f64; 10], f64)],
) -> Option<(EqSolution, Factors)> {
    let mut h = p.p;
    let mut f = p.q;
    for (i, row) in ws.task.iter().enumerate() {
        if let Row::Relaxed(s) = row {
            for c in 0..10 {
                f[c] += s * p.rho * p.task[i][c];
            }
        }
    }
    for (k, row) in ws.lin.iter().enumerate() {
        if let Row::Relaxed(s) = row {
            for c in 0..10 {
                f[c] += s * p.cap[k] * p.g[k][c];
            }
        }
    }
    for (ci, cone) in p.cones.iter().enumerate() {
        if ws.cone[ci] == ConeState::Free {
            continue;
        }
        let e = eta[ci];
        for i in 0..cone.dim {
            let gi = &cone.g[i];
            for r in 0..10 {
                f[r] += e * gi[r] * cone.h[i];
                for c in 0..10 {
                    h[(r, c)] += e * gi[r] * gi[c];
                }
            }
        }
    }
    let Some(chol) = h.cholesky() else {
        return give_up(pins, GiveUp::NotPositiveDefinite);
    };
    let x_u = -chol.solve(&f);
    let mut rows = [0usize; MAX_EQ];
    let mut n_rows = 0;
    for (i, row) in ws.task.iter().enumerate() {
        if *row == Row::Held {
            rows[n_rows] = i;
            n_rows += 1;
        }
    }
    for (k, row) in ws.lin.iter().enumerate() {
        if *row == Row::Held {
            if n_rows == MAX_EQ {
                return give_up(pins, GiveUp::TooManyHeld);
            }
            rows[n_rows] = N_TASK + k;
            n_rows += 1;
        }
    }
    if n_rows + pins.len() > MAX_EQ {
        return give_up(pins, GiveUp::TooManyHeld);
    }
    for j in 0..pins.len() {
        rows[n_rows] = PIN + j;
        n_rows += 1;
    }
    let mut e = [V10::zeros(); MAX_EQ];
    let mut y = [V10::zeros(); MAX_EQ];
    let mut rhs = [0.0; MAX_EQ];
    for k in 0..n_rows {
        let (ek, bk) = match rows[k].checked_sub(PIN) {
            Some(j) => (&pins[j].0, pins[j].1),
            None => eq_row(p, rows[k]),
        };
        e[k] = V10::from_column_slice(ek);
        y[k] = chol.solve(&e[k]);
        rhs[k] = e[k].dot(&x_u) - bk;
    }
    let mut l = [[0.0; MAX_EQ]; MAX_EQ];
    for a in 0..n_rows {
        for b in 0..=a {
            l[a][b] = e[a].dot(&y[b]);
        }
    }
    // (Independence relative to the largest row, unlike `make_room`'s row-relative test: the
    // row-relative one here changes no count of the stress sequences.)
    if !chol_factor_n::<MAX_EQ>(&mut l, n_rows) {
        return give_up(pins, GiveUp::DependentHeld);
    }
    chol_solve_n::<MAX_EQ>(&l, &mut rhs, n_rows);
    let mut x = x_u;
    for k in 0..n_rows {
        x -= y[k] * rhs[k];
    }
    let sol = EqSolution {
        x,
        mu: rhs,
        rows,
        n_rows,
    };
    Some((
        sol,
        Factors {
            chol,
            y,
            l,
            e,
            n_rows,
        },
    ))
}

/// A solve that cannot be done: counted as the path giving up, except for a pinned solve (the
/// corner's, `corner.rs`), after which the path goes on.
fn give_up<T>(pins: &[([f64; 10], f64)], why: GiveUp) -> Option<T> {
    if pins.is_empty() { fail(why) } else { None }
}
