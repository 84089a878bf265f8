//! The extended path's exactness check (the module doc of `cone_set`): an answer leaves the
//! path only when every optimality condition of the full QP holds at it.

use super::problem::*;

/// Every optimality condition of the full QP at the working set's solution `sol` (module doc),
/// checked afresh; the answer when they hold.
pub(super) fn certify(
    p: &Problem,
    ws: &WorkingSet,
    sol: &EqSolution,
    solves: u32,
) -> Option<Answer> {
    let x = &sol.x;
    if !x.iter().all(|v| v.is_finite()) {
        return fail(GiveUp::Certification);
    }
    // Cones: held ones on the surface with a multiplier within the cap, the rest inside.
    let mut cone_held = false;
    for (c, cone) in p.cones.iter().enumerate() {
        let n = cone_y(cone, x).1;
        if ws.cone[c] {
            if (n - cone.r).abs() > 1e-7 * cone.r.max(1e-12)
                || ws.eta[c] < 0.0
                || ws.eta[c] * cone.r > cone.cap
            {
                return fail(GiveUp::Certification);
            }
            cone_held |= ws.eta[c] > 0.0;
        } else if n > cone.r * (1.0 + TOL) {
            return fail(GiveUp::Certification);
        }
    }
    // Linear rows: hard ones met, relaxed ones beyond their bound.
    for k in 0..N_LIN {
        let v = dot(&p.g[k], x) - p.h[k];
        let tol = 1e-7 * (1.0 + p.h[k].abs());
        match ws.lin[k] {
            Row::Relaxed(_) if v < -tol => return None,
            Row::Free | Row::Held if v > tol => return None,
            _ => {}
        }
    }
    // The held rows' multipliers: signs and caps.
    for k in 0..sol.n_rows {
        let (i, mu) = (sol.rows[k], sol.mu[k]);
        if i < N_TASK {
            if mu.abs() > p.rho * (1.0 + TOL) {
                return fail(GiveUp::Certification);
            }
        } else if mu < -TOL * (1.0 + mu.abs()) || mu > p.cap[i - N_TASK] * (1.0 + TOL) {
            return fail(GiveUp::Certification);
        }
    }
    // Relaxed task rows on their violated side.
    for i in 0..N_TASK {
        if let Row::Relaxed(s) = ws.task[i]
            && s * (dot(&p.task[i], x) - p.b[i]) < -1e-7 * (1.0 + p.b[i].abs())
        {
            return fail(GiveUp::Certification);
        }
    }
    Some(Answer {
        x: *x,
        solves,
        cone_held,
    })
}
