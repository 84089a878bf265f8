//! The extended active-set path: the safety QP (`qp.rs`) solved exactly, allocation-free and in a
//! bounded number of linear solves, when cones bind, when many limits bind together, or when the
//! task or a joint row must be relaxed (its exact penalty reached).
//!
//! The QP in the reduced variables `x` (10): minimise `1/2 x^T P x + q^T x + rho sum |t_i x - b_i|
//! + sum c_k max(g_k x - h_k, 0)` subject to the hard linear rows `g_k x <= h_k` (`c_k` infinite:
//! torque, torque rate, yaw) and the cones `|| h_c + G_c x || <= r_c` (the base's acceleration and
//! speed, the EE's speed; the EE cone's slack costs `10 rho`). This is the QP of `qp.rs` with its
//! slacks eliminated (an L1 slack is the exact penalty `max(., 0)` of its row).
//!
//! Working set: each task row held (`t_i x = b_i`, multiplier `|mu_i| <= rho`) or relaxed (its
//! multiplier fixed at `sign * rho`, a linear cost); each linear row free, held (`mu >= 0`, at most
//! `c_k`) or relaxed (multiplier fixed at `c_k`); each cone free, held on its surface, or (the EE
//! cone, whose slack costs `10 rho`) on its slack: its multiplier fixed at that cap, the point
//! beyond the surface (`eta |y| = cap`), the exact penalty `cap max(|y| - r, 0)` reached. A held
//! cone with multiplier `lambda = eta r` enters the stationarity condition as
//! `eta G^T (h + G x)` (on the surface `y / |y| = y / r`), so for fixed `eta` the working set is an
//! equality-constrained QP with Hessian `P + sum eta_c G_c^T G_c`, solved in closed form (Cholesky
//! of `H` and of `E H^-1 E^T`, on the stack); the `eta` that puts every held cone on its surface
//! is found by Newton's method on `1/r_c - 1/|y_c(eta)|` (the secular equation of trust-region
//! methods, nearly linear in `eta`); when the base's two cones are held together and their
//! multipliers do not yet put both on their surface, the corner is taken in closed form instead
//! (`corner.rs`: Newton from where they stand diverges there). Rows and cones enter and leave as
//! in a primal-dual active-set method, warm-started from the previous tick's working set.
//!
//! Exactness: the answer is returned only when every optimality condition of the full QP holds at
//! it (every hard row and cone met, every held cone on its surface, every multiplier within its
//! sign and its cap, every relaxed row on its violated side): the problem is strictly convex in
//! `x`, so that point is its unique optimum. Otherwise `None` (the budget of [`MAX_SOLVES`] linear
//! solves spent, a dependent set with nothing to give way, Newton's method on the cones'
//! multipliers failing; every site counted by its [`GiveUp`] reason), and clarabel solves.

use crate::linalg::{chol_factor_n_by, chol_solve_n, gauss_solve};
mod certify;
mod corner;
mod eq;
mod problem;
use certify::certify;
use corner::{Corner, pin_corner};
use eq::{Factors, eq_solve};
use problem::*;
pub(crate) use problem::{Answer, Cone, MAX_SOLVES, N_LIN, Problem, WorkingSet};
#[cfg(feature = "diagnostics")]
pub(crate) use problem::{FAILURES, GiveUp};

/// The working set solved with every held cone on its surface and every cone on its slack at its
/// cap (Newton on the cones' `eta`), or `Err((c, state))` when cone `c` must change state: on its
/// surface with a multiplier that would be negative (it leaves the set), or on its slack while
/// the solution falls inside it (back to its surface). `None`: a singular system or the budget
/// spent.
fn solve_with_cones(
    p: &Problem,
    ws: &mut WorkingSet,
    solves: &mut u32,
) -> Option<Result<(EqSolution, Factors), (usize, ConeState)>> {
    let mut idx = [0usize; N_CONES];
    let mut m = 0;
    for c in 0..N_CONES {
        if ws.cone[c] != ConeState::Free {
            idx[m] = c;
            m += 1;
        }
    }
    // Two held cones meeting at a corner get their multipliers there once (`corner.rs`).
    let mut corner_tried = false;
    for _ in 0..MAX_NEWTON {
        if *solves >= MAX_SOLVES {
            return fail(GiveUp::Budget);
        }
        *solves += 1;
        let (sol, fac) = eq_solve(p, ws, &ws.eta, &[])?;
        if m == 0 {
            return Some(Ok((sol, fac)));
        }
        // psi_c = 1/r_c - 1/|y_c| on the surface, eta_c/cap_c - 1/|y_c| on the slack (both
        // nearly linear in eta), and their Jacobian in eta.
        let mut psi = [0.0; N_CONES];
        let mut ys = [([0.0; 3], 0.0); N_CONES];
        let mut done = true;
        for a in 0..m {
            let c = &p.cones[idx[a]];
            let (y, n) = cone_y(c, &sol.x);
            ys[a] = (y, n);
            if n <= 0.0 {
                return fail(GiveUp::ZeroCone);
            }
            let eta = ws.eta[idx[a]];
            if ws.cone[idx[a]] == ConeState::Surface {
                psi[a] = 1.0 / c.r - 1.0 / n;
                if (n - c.r).abs() > TOL * c.r.max(1e-12) {
                    done = false;
                }
                // A cone held at eta = 0 that the solution leaves inside: it is not binding.
                if eta <= 0.0 && n < c.r {
                    return Some(Err((idx[a], ConeState::Free)));
                }
            } else {
                psi[a] = eta / c.cap - 1.0 / n;
                if (eta * n - c.cap).abs() > TOL * c.cap {
                    done = false;
                }
            }
        }
        if done {
            // A cone on its slack that the solution leaves inside: its multiplier is below its
            // cap, so it is held on its surface instead.
            for a in 0..m {
                let c = &p.cones[idx[a]];
                if ws.cone[idx[a]] == ConeState::Slack && ys[a].1 < c.r * (1.0 - TOL) {
                    return Some(Err((idx[a], ConeState::Surface)));
                }
            }
        }
        // Done, or a held row's multiplier already beyond its bound as the cones pull (the
        // cone cannot be met with these rows held: that row gives way first, in `iterate`).
        // (The same test as `iterate`'s, so that a row stopping Newton is one it moves.)
        let beyond = (0..sol.n_rows).any(|k| beyond_bound(p, sol.rows[k], sol.mu[k]).0 > TOL);
        // Or a cone on its surface pulled past its cap (onto its slack, in `iterate`).
        let past_cap = (0..m).any(|a| {
            let c = &p.cones[idx[a]];
            ws.cone[idx[a]] == ConeState::Surface && ws.eta[idx[a]] * c.r > c.cap * (1.0 + TOL)
        });
        if done || beyond || past_cap {
            return Some(Ok((sol, fac)));
        }
        if !corner_tried {
            corner_tried = true;
            match pin_corner(p, ws, &sol.x, solves) {
                Corner::Pinned => continue,
                Corner::Leave(c) => return Some(Err((c, ConeState::Free))),
                Corner::None => {}
            }
        }
        let mut jac = [[0.0; N_CONES]; N_CONES];
        for b in 0..m {
            let cb = &p.cones[idx[b]];
            let dx = -fac.z(&cone_gty(cb, &ys[b].0));
            for a in 0..m {
                let ca = &p.cones[idx[a]];
                let (ya, na) = (&ys[a].0, ys[a].1);
                let dn: f64 = (0..ca.dim).map(|i| ya[i] * dot(&ca.g[i], &dx)).sum::<f64>() / na;
                jac[a][b] = dn / (na * na);
                if a == b && ws.cone[idx[a]] == ConeState::Slack {
                    jac[a][b] += 1.0 / ca.cap;
                }
            }
        }
        let mut step = [0.0; N_CONES];
        for a in 0..m {
            step[a] = -psi[a];
        }
        if !gauss_solve(&mut jac, &mut step, m) {
            return fail(GiveUp::NewtonSingular);
        }
        for a in 0..m {
            let e = &mut ws.eta[idx[a]];
            *e = (*e + step[a]).max(0.0);
        }
    }
    fail(GiveUp::NewtonNotConverged)
}

/// How far the multiplier `mu` of held row `i` is beyond its bound (relative; at most zero
/// within it), and the state the row takes when it is: a task row's `+-rho` (relaxed), a limit's
/// zero (free) or cap (relaxed).
fn beyond_bound(p: &Problem, i: usize, mu: f64) -> (f64, Row) {
    if i < N_TASK {
        ((mu.abs() - p.rho) / p.rho, Row::Relaxed(mu.signum()))
    } else {
        let cap = p.cap[i - N_TASK];
        if mu < 0.0 {
            // The certificate's test (`certify`): below zero by more than TOL (1 + |mu|).
            (-mu / (1.0 + mu.abs()), Row::Free)
        } else {
            ((mu - cap) / cap, Row::Relaxed(1.0))
        }
    }
}

/// Solve `p` from the working set `ws` (updated: the warm start of the next tick). `None` when
/// the answer cannot be certified within the budget.
pub(crate) fn solve(p: &Problem, ws: &mut WorkingSet) -> Option<Answer> {
    let mut solves = 0u32;
    let mut warm = true;
    loop {
        let result = iterate(p, ws, &mut solves);
        match result {
            Some(a) => return Some(a),
            None if warm && solves < MAX_SOLVES => {
                // The previous tick's set did not lead to the optimum: start cold.
                warm = false;
                *ws = WorkingSet::default();
            }
            None => {
                *ws = WorkingSet::default();
                return None;
            }
        }
    }
}

/// A hash of the working set's states (not the cones' multipliers), to see it come back.
fn fingerprint(ws: &WorkingSet) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let code = |r: &Row| match r {
        Row::Free => 0u64,
        Row::Held => 1,
        Row::Relaxed(s) if *s > 0.0 => 2,
        Row::Relaxed(_) => 3,
    };
    for v in ws
        .task
        .iter()
        .chain(ws.lin.iter())
        .map(code)
        .chain(ws.cone.iter().map(|c| *c as u64))
    {
        h = (h ^ v).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn iterate(p: &Problem, ws: &mut WorkingSet, solves: &mut u32) -> Option<Answer> {
    // Once a working set comes back (the full steps cycle), the rows are taken in the order of
    // their index, not of their violation (Bland's rule), which breaks such cycles in practice.
    let mut seen = [0u64; 16];
    let mut bland = false;
    while *solves < MAX_SOLVES {
        let f = fingerprint(ws);
        if seen.contains(&f) {
            bland = true;
        }
        seen[*solves as usize % seen.len()] = f;
        let pick = |v: f64, w: f64| if bland { false } else { v > w };
        let (sol, fac) = match solve_with_cones(p, ws, solves)? {
            Ok(solved) => solved,
            Err((c, ConeState::Surface)) => {
                // Off its slack: its multiplier leaves the cap.
                ws.cone[c] = ConeState::Surface;
                ws.eta[c] = p.cones[c].cap / p.cones[c].r;
                continue;
            }
            Err((c, state)) => {
                ws.cone[c] = state;
                ws.eta[c] = 0.0;
                continue;
            }
        };
        let x = sol.x;
        // 1. Multipliers outside their sign or cap: the worst one changes state.
        let mut worst: Option<(usize, f64, Row)> = None; // (eq row, badness, new state)
        for k in 0..sol.n_rows {
            let i = sol.rows[k];
            let (bad, new) = beyond_bound(p, i, sol.mu[k]);
            if bad > TOL && worst.is_none_or(|(_, w, _)| pick(bad, w)) {
                worst = Some((i, bad, new));
            }
        }
        // A cone on its surface whose multiplier passed its cap: onto its slack.
        let mut over_cap: Option<(usize, f64)> = None;
        for (c, cone) in p.cones.iter().enumerate() {
            if ws.cone[c] == ConeState::Surface {
                let bad = (ws.eta[c] * cone.r - cone.cap) / cone.cap;
                if bad > TOL && over_cap.is_none_or(|(_, w)| pick(bad, w)) {
                    over_cap = Some((c, bad));
                }
            }
        }
        match (worst, over_cap) {
            (Some((i, bad, new)), over) if over.is_none_or(|(_, w)| !pick(w, bad)) => {
                if i < N_TASK {
                    ws.task[i] = new;
                } else {
                    ws.lin[i - N_TASK] = new;
                }
                continue;
            }
            (_, Some((c, _))) => {
                ws.cone[c] = ConeState::Slack;
                continue;
            }
            _ => {}
        }
        // 2. The relaxed row most on its wrong side goes back to held (making room for it).
        let mut wrong: Option<(usize, f64)> = None; // eq row index
        for i in 0..N_TASK {
            if let Row::Relaxed(s) = ws.task[i] {
                let v = -s * (dot(&p.task[i], &x) - p.b[i]) / (1.0 + p.b[i].abs());
                if v > TOL && wrong.is_none_or(|(_, w)| pick(v, w)) {
                    wrong = Some((i, v));
                }
            }
        }
        for k in 0..N_LIN {
            if let Row::Relaxed(_) = ws.lin[k] {
                let v = -(dot(&p.g[k], &x) - p.h[k]) / (1.0 + p.h[k].abs());
                if v > TOL && wrong.is_none_or(|(_, w)| pick(v, w)) {
                    wrong = Some((N_TASK + k, v));
                }
            }
        }
        if let Some((i, _)) = wrong {
            let row = V10::from_column_slice(eq_row(p, i).0);
            // Its multiplier leaves its bound: a task row's from sign rho towards -sign rho, a
            // limit's from its cap towards zero.
            let (dir, range, own) = if i < N_TASK {
                let Row::Relaxed(sign) = ws.task[i] else {
                    return None;
                };
                (-sign, 2.0 * p.rho, Row::Relaxed(-sign))
            } else {
                (-1.0, p.cap[i - N_TASK], Row::Free)
            };
            let state = match make_room(p, ws, &sol, &fac, &row, dir, range, own)? {
                Entry::Hold => Row::Held,
                Entry::Own(state) => state,
            };
            if i < N_TASK {
                ws.task[i] = state;
            } else {
                ws.lin[i - N_TASK] = state;
            }
            continue;
        }
        // 3. The most violated free row or cone joins the set.
        let mut most: Option<(usize, f64)> = None; // index: linear k, or N_LIN + cone
        for k in 0..N_LIN {
            if ws.lin[k] != Row::Free {
                continue;
            }
            let v = (dot(&p.g[k], &x) - p.h[k]) / (1.0 + p.h[k].abs());
            if v > TOL && most.is_none_or(|(_, w)| pick(v, w)) {
                most = Some((k, v));
            }
        }
        for (c, cone) in p.cones.iter().enumerate() {
            if ws.cone[c] != ConeState::Free {
                continue;
            }
            let v = (cone_y(cone, &x).1 - cone.r) / cone.r.max(1e-12);
            if v > TOL && most.is_none_or(|(_, w)| pick(v, w)) {
                most = Some((N_LIN + c, v));
            }
        }
        match most {
            Some((k, _)) if k < N_LIN => {
                let row = V10::from_column_slice(&p.g[k]);
                ws.lin[k] =
                    match make_room(p, ws, &sol, &fac, &row, 1.0, p.cap[k], Row::Relaxed(1.0))? {
                        Entry::Hold => Row::Held,
                        Entry::Own(state) => state,
                    };
            }
            Some((k, _)) => {
                // The cone linearised at x: its row is G^T y / |y|. When its own multiplier
                // reaches its cap first (the EE cone's slack), it enters on its slack.
                let c = k - N_LIN;
                let cone = &p.cones[c];
                let (y, n) = cone_y(cone, &x);
                let row = cone_gty(cone, &y) / n;
                match make_room(p, ws, &sol, &fac, &row, 1.0, cone.cap, Row::Relaxed(1.0))? {
                    Entry::Hold => {
                        ws.cone[c] = ConeState::Surface;
                        ws.eta[c] = 0.0;
                    }
                    Entry::Own(_) => {
                        ws.cone[c] = ConeState::Slack;
                        ws.eta[c] = cone.cap / n;
                    }
                }
            }
            None => return certify(p, ws, &sol, *solves),
        }
    }
    fail(GiveUp::Budget)
}

/// How a row joins the working set ([`make_room`]).
enum Entry {
    /// Held (an equality).
    Hold,
    /// Its own multiplier reaches the end of its range first: this state instead.
    Own(Row),
}

/// Before the row `a` joins the working set, its multiplier moving from where it is in the
/// direction `dir` (+1: up from zero, a violated row; -1: down from its cap, a relaxed row on its
/// feasible side) over at most `range`: when `a` depends on the held rows (in the metric `H`, or
/// the set is full), the dual step of Goldfarb and Idnani: along `a = E^T r` the held multipliers
/// move as `mu - s dir r` (x unchanged) until the first reaches its bound, a task row `+-rho`
/// (relaxed), a limit's zero (free) or its cap (relaxed), and that row changes state; or the
/// entering row's own multiplier reaches the end of its `range` first (`Entry::Own`, with the
/// state `own`). `None` when nothing can give way (dependent hard limits).
#[allow(clippy::too_many_arguments)]
fn make_room(
    p: &Problem,
    ws: &mut WorkingSet,
    sol: &EqSolution,
    fac: &Factors,
    a: &V10,
    dir: f64,
    range: f64,
    own: Row,
) -> Option<Entry> {
    // The held rows and the held cones, linearised at x (the row G^T y / |y|, multiplier
    // lambda = eta r): at most MAX_EQ + N_CONES rows.
    const M: usize = MAX_EQ + N_CONES;
    let mut rows = [V10::zeros(); M];
    let mut mus = [0.0; M];
    let mut ids = [0usize; M]; // eq row index, or N_TASK + N_LIN + cone
    let mut n = 0;
    for k in 0..fac.n_rows {
        rows[n] = fac.e[k];
        mus[n] = sol.mu[k];
        ids[n] = sol.rows[k];
        n += 1;
    }
    for (c, cone) in p.cones.iter().enumerate() {
        // A cone on its slack keeps its multiplier at its cap (as a relaxed row): not a row here.
        if ws.cone[c] == ConeState::Surface {
            let (y, norm) = cone_y(cone, &sol.x);
            rows[n] = cone_gty(cone, &y) / norm.max(1e-300);
            mus[n] = ws.eta[c] * cone.r;
            ids[n] = N_TASK + N_LIN + c;
            n += 1;
        }
    }
    let w = fac.chol.solve(a);
    let aw = a.dot(&w);
    let mut yk = [V10::zeros(); M];
    for k in 0..n {
        yk[k] = fac.chol.solve(&rows[k]);
    }
    let mut kk = [[0.0; M]; M];
    for i in 0..n {
        for j in 0..=i {
            kk[i][j] = rows[i].dot(&yk[j]);
        }
    }
    let mut ew = [0.0; M];
    for k in 0..n {
        ew[k] = rows[k].dot(&w);
    }
    let mut r = ew;
    let independent_set = chol_factor_n_by::<M>(&mut kk, n, true);
    let schur = if independent_set {
        chol_solve_n::<M>(&kk, &mut r, n);
        aw - (0..n).map(|k| ew[k] * r[k]).sum::<f64>()
    } else {
        0.0
    };
    if !independent_set {
        return fail(GiveUp::NoRoom);
    }
    if n < MAX_EQ && schur > 1e-9 * aw {
        return Some(Entry::Hold);
    }
    let mut first: Option<(usize, f64, Row)> = None;
    for k in 0..n {
        let (i, mu, rk) = (ids[k], mus[k], dir * r[k]);
        if rk.abs() < 1e-12 * (1.0 + mu.abs()) {
            continue;
        }
        let hit = if i < N_TASK {
            if rk > 0.0 {
                Some(((mu + p.rho) / rk, Row::Relaxed(-1.0)))
            } else {
                Some(((p.rho - mu) / -rk, Row::Relaxed(1.0)))
            }
        } else if rk > 0.0 {
            // A limit's or a cone's multiplier down to zero: it leaves.
            Some((mu / rk, Row::Free))
        } else if i < N_TASK + N_LIN {
            let cap = p.cap[i - N_TASK];
            cap.is_finite()
                .then(|| ((cap - mu) / -rk, Row::Relaxed(1.0)))
        } else {
            None
        };
        if let Some((t, new)) = hit
            && first.is_none_or(|(_, best, _)| t < best)
        {
            first = Some((i, t.max(0.0), new));
        }
    }
    match first {
        Some((_, t, _)) if range <= t => Some(Entry::Own(own)),
        Some((i, _, new)) => {
            if i < N_TASK {
                ws.task[i] = new;
            } else if i < N_TASK + N_LIN {
                ws.lin[i - N_TASK] = new;
            } else {
                ws.cone[i - N_TASK - N_LIN] = ConeState::Free;
                ws.eta[i - N_TASK - N_LIN] = 0.0;
            }
            Some(Entry::Hold)
        }
        None if range.is_finite() => Some(Entry::Own(own)),
        None => fail(GiveUp::NothingGivesWay),
    }
}
