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
        return fail(GiveUp::CertificateTask);
    }
    // Cones: held ones on the surface with a multiplier within the cap, ones on their slack
    // beyond the surface with the multiplier at the cap, the rest inside.
    let mut cone_held = false;
    for (c, cone) in p.cones.iter().enumerate() {
        let n = cone_y(cone, x).1;
        let eta = ws.eta[c];
        let met = match ws.cone[c] {
            ConeState::Surface => {
                cone_held |= eta > 0.0;
                (n - cone.r).abs() <= 1e-7 * cone.r.max(1e-12)
                    && eta >= 0.0
                    && eta * cone.r <= cone.cap
            }
            ConeState::Slack => {
                cone_held = true;
                n >= cone.r * (1.0 - 1e-7)
                    && eta > 0.0
                    && (eta * n - cone.cap).abs() <= 1e-7 * cone.cap
            }
            ConeState::Free => n <= cone.r * (1.0 + TOL),
        };
        if !met {
            return fail(GiveUp::CertificateCone);
        }
    }
    // Linear rows: hard ones met, relaxed ones beyond their bound.
    for k in 0..N_LIN {
        let v = dot(&p.g[k], x) - p.h[k];
        let tol = 1e-7 * (1.0 + p.h[k].abs());
        match ws.lin[k] {
            Row::Relaxed(_) if v < -tol => return fail(GiveUp::CertificateRow),
            Row::Free | Row::Held if v > tol => return fail(GiveUp::CertificateRow),
            _ => {}
        }
    }
    // The held rows' multipliers: signs and caps.
    for k in 0..sol.n_rows {
        let (i, mu) = (sol.rows[k], sol.mu[k]);
        if i < N_TASK {
            if mu.abs() > p.rho * (1.0 + TOL) {
                return fail(GiveUp::CertificateMultiplier);
            }
        } else if mu < -TOL * (1.0 + mu.abs()) || mu > p.cap[i - N_TASK] * (1.0 + TOL) {
            return fail(GiveUp::CertificateMultiplier);
        }
    }
    // Relaxed task rows on their violated side.
    for i in 0..N_TASK {
        if let Row::Relaxed(s) = ws.task[i]
            && s * (dot(&p.task[i], x) - p.b[i]) < -1e-7 * (1.0 + p.b[i].abs())
        {
            return fail(GiveUp::CertificateTask);
        }
    }
    Some(Answer {
        x: *x,
        solves,
        cone_held,
    })
}
