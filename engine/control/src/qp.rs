//! The safety-limit QP, solved by clarabel: structure built once, values updated in place.
//!
//! Variables `z = [x (10); s+ (6); s- (6); t (7); u]`, x the law's generalised acceleration, s the
//! task slack, t the joint-limit slack, u the EE-speed slack.
//!
//! ```text
//! minimise   1/2 (x - x0)^T A (x - x0) + rho 1^T (s+ + s-) + rho_j (1^T t + u)
//! subject to J x - s+ + s- = b                       task (6)
//!            s+, s- >= 0                             (12)
//!            lo_tau - c_r <= M_r x_r <= hi_tau - c_r torque and torque rate, merged (2 x 7)
//!            lo_j - t <= x_r <= hi_j + t, t >= 0     joint position (braking), velocity, acceleration (3 x 7)
//!            lo_yaw <= x_yaw <= hi_yaw               yaw acceleration and rate (2)
//!            || x_xy + d_xy || <= a_max               base acceleration (second-order cone, 3):
//!                                                    the norm the base's controller limits
//!            || v_xy + dt (x_xy + d_xy) || <= v_max  base speed (second-order cone, 3)
//!            || J_lin (qd0 + dt (x + d)) || <= v_cap + u, u >= 0   EE speed (second-order cone, 4)
//! ```
//!
//! With no limit active, the optimum is `x0 + A^-1 J^T Lambda_W (b - J x0)`, the closed-form law
//! (`x0 = x_plan`, the plan: docs/controller.md, the law, step 8); the L1 slack is an exact penalty (rho above the task multipliers), so the
//! task holds exactly whenever the limits allow it and degrades to the least violation otherwise:
//! the task first, the posture second. The joint box has its own exact penalty, `rho_j = 10 rho` (larger factors make the solver
//! misjudge the problem as unbounded at some poses, a scaling effect):
//! torque and torque rate are the robot's hard limits, and from a state beyond a position limit the
//! box may ask for more than the torque rate can give in one tick; the slack then drives the joint
//! back as fast as the torque rate allows instead of making the QP infeasible. The EE speed cap has
//! the same exact penalty, for the same reason (a state already above the cap). Only the torque,
//! torque-rate and base limits are hard: the robot's own limits.

use crate::cone_set::{self, Cone, Problem, WorkingSet};
use crate::limits::TickLimits;
use crate::linalg::{Pattern, cholesky_solve};
use crate::weighted::{Mat6N, MatN, NA, NB, NV, VecN};
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Number of variables.
const N_VARS: usize = 30;
/// The EE-speed slack variable.
const VAR_EE_SLACK: usize = 29;
/// First joint-slack variable.
const VAR_JOINT_SLACK: usize = 22;
/// Rows of each block.
const ROW_TASK: usize = 0;
/// Slack sign rows.
const ROW_SLACK: usize = 6;
/// Torque upper rows (7), then lower (7).
const ROW_TAU: usize = 18;
/// Joint box upper rows (7), then lower (7).
const ROW_JOINT: usize = 32;
/// Yaw rows: upper, lower.
const ROW_YAW: usize = 46;
/// Joint slack sign rows (7).
const ROW_JOINT_SLACK: usize = 48;
/// EE slack sign row.
const ROW_EE_SLACK: usize = 55;
/// Base acceleration cone (3 rows).
const ROW_BASE_ACC_SOC: usize = 56;
/// Base speed cone (3 rows).
const ROW_BASE_SOC: usize = 59;
/// EE speed cone (4 rows).
const ROW_EE_SOC: usize = 62;
/// Number of rows.
const N_ROWS: usize = 66;
/// The second-order cones: (first row, rows).
const SOCS: [(usize, usize); 3] = [(ROW_BASE_ACC_SOC, 3), (ROW_BASE_SOC, 3), (ROW_EE_SOC, 4)];
const N_NONNEG: usize = ROW_BASE_ACC_SOC - ROW_SLACK;

/// The QP of a tick as dense row-major matrices (`TaskQp::dense`), with its row blocks: the
/// layout a solver of another kind needs, and nothing the controller writes by.
#[cfg(feature = "diagnostics")]
#[derive(Clone, Debug)]
pub struct DenseQp {
    /// Variables (columns).
    pub n_vars: usize,
    /// The cost's `P` (full, symmetric) and `q`.
    pub p: Vec<f64>,
    /// See above.
    pub q: Vec<f64>,
    /// The rows `A z + s = b`.
    pub a: Vec<f64>,
    /// See above.
    pub b: Vec<f64>,
    /// The rows with `s = 0`.
    pub equalities: std::ops::Range<usize>,
    /// The rows with `s >= 0`.
    pub nonnegative: std::ops::Range<usize>,
    /// The second-order cones: (first row, rows), `s[0] >= |s[1..]|`.
    pub cones: [(usize, usize); 3],
}

/// The largest task penalty: near a singularity `Lambda_W`, and so the task multipliers, grow
/// without bound and a huge `rho` makes the solver misread the problem as unbounded; there the
/// task is relaxed rather than met at any cost.
const RHO_MAX: f64 = 1e7;

/// The task of one tick in the law's terms (docs/controller.md, "The QP").
pub(crate) struct Task<'a> {
    /// The whole-body inertia `M` (with the base's virtual admittance).
    pub m: &'a MatN,
    /// The correction weights: the metric is `A = S M S`, `S = W_C^(1/2)`.
    pub w_c: &'a VecN,
    /// The point the cost pulls towards (the plan).
    pub x0: &'a VecN,
    /// The task rows `J x = b`.
    pub j: &'a Mat6N,
    /// See above.
    pub b: &'a nalgebra::Vector6<f64>,
    /// The task multipliers of the unconstrained law, `Lambda_C (b - J x0)`: they set the exact
    /// penalty `rho`.
    pub nu: &'a nalgebra::Vector6<f64>,
}

/// What a solve gives the controller: `x` and the size of each slack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Solution {
    /// The generalised acceleration.
    pub x: VecN,
    /// The task slack's L1 norm.
    pub task_slack: f64,
    /// The joint slacks' L1 norm.
    pub joint_slack: f64,
    /// The EE-speed slack.
    pub ee_slack: f64,
}

impl Solution {
    /// From a solution vector `z` (30).
    pub(crate) fn of(sol: &[f64]) -> Self {
        if sol.len() < N_VARS {
            return Self {
                x: VecN::zeros(),
                task_slack: 0.0,
                joint_slack: 0.0,
                ee_slack: 0.0,
            };
        }
        Solution {
            x: VecN::from_column_slice(&sol[..NV]),
            task_slack: sol[NV..VAR_JOINT_SLACK].iter().map(|v| v.abs()).sum(),
            joint_slack: sol[VAR_JOINT_SLACK..VAR_EE_SLACK]
                .iter()
                .map(|v| v.abs())
                .sum(),
            ee_slack: sol[VAR_EE_SLACK].abs(),
        }
    }
}

/// Most linear limits the active-set path keeps active at once (beyond it: clarabel).
const MAX_ACTIVE: usize = 10;
/// Rows of the equality systems of the active-set path: the task and the active limits.
const MAX_EQ: usize = 6 + MAX_ACTIVE;
/// The linear limit rows (torque, joint box, yaw): `ROW_TAU..ROW_JOINT_SLACK`.
const N_LIN: usize = ROW_JOINT_SLACK - ROW_TAU;

/// The QP's data, written by the controller each tick.
pub struct TaskQp {
    /// The active-set path's solution, when the last solve took it.
    fast: Option<[f64; N_VARS]>,
    fast_iterations: u32,
    /// The extended path's working set, the warm start of the next tick.
    working_set: WorkingSet,
    solver: Option<DefaultSolver<f64>>,
    cones: [SupportedConeT<f64>; 5],
    p: Pattern,
    a: Pattern,
    /// Linear cost (30).
    q: Vec<f64>,
    /// Right-hand side (66).
    b: Vec<f64>,
}

/// The outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpOutcome {
    /// Solved (or almost: reduced accuracy), the solution is in `x`.
    Solved,
    /// The solver failed or the limits are infeasible.
    Failed(SolverStatus),
}

fn settings() -> DefaultSettings<f64> {
    // Facts from the design: presolve off to update in place, keep structural zeros, no output,
    // iterative refinement off (halves the time; accuracy stays far below the 1e-6 we need).
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .iterative_refinement_enable(false)
        .max_iter(100)
        // Equilibration is computed once, from the data the solver is built with, and reused by every
        // update: the solver is therefore built from the first real tick's data (see `solve`).
        .equilibrate_enable(true)
        .build()
        .unwrap_or_default()
}

impl TaskQp {
    /// Build the structure once. `None` if clarabel refuses it (a programming error, tested).
    pub fn new() -> Option<Self> {
        let mut p_entries = Vec::new();
        for c in 0..10 {
            for r in 0..=c {
                p_entries.push((r, c));
            }
        }
        let p = Pattern::new(N_VARS, N_VARS, &p_entries);
        let mut a_entries = Vec::new();
        for r in 0..6 {
            for c in 0..10 {
                a_entries.push((ROW_TASK + r, c));
            }
            a_entries.push((ROW_TASK + r, 10 + r));
            a_entries.push((ROW_TASK + r, 16 + r));
        }
        for k in 0..12 {
            a_entries.push((ROW_SLACK + k, 10 + k));
        }
        for i in 0..7 {
            for c in 0..7 {
                a_entries.push((ROW_TAU + i, 3 + c));
                a_entries.push((ROW_TAU + 7 + i, 3 + c));
            }
            a_entries.push((ROW_JOINT + i, 3 + i));
            a_entries.push((ROW_JOINT + 7 + i, 3 + i));
            a_entries.push((ROW_JOINT + i, VAR_JOINT_SLACK + i));
            a_entries.push((ROW_JOINT + 7 + i, VAR_JOINT_SLACK + i));
            a_entries.push((ROW_JOINT_SLACK + i, VAR_JOINT_SLACK + i));
        }
        for r in 0..2 {
            a_entries.push((ROW_BASE_ACC_SOC + 1 + r, r));
            a_entries.push((ROW_BASE_SOC + 1 + r, r));
        }
        a_entries.push((ROW_YAW, 2));
        a_entries.push((ROW_YAW + 1, 2));
        for r in 0..3 {
            for c in 0..10 {
                a_entries.push((ROW_EE_SOC + 1 + r, c));
            }
        }
        a_entries.push((ROW_EE_SOC, VAR_EE_SLACK));
        a_entries.push((ROW_EE_SLACK, VAR_EE_SLACK));
        let mut a = Pattern::new(N_ROWS, N_VARS, &a_entries);
        // Constant entries: slack columns.
        for r in 0..6 {
            a.set(ROW_TASK + r, 10 + r, -1.0);
            a.set(ROW_TASK + r, 16 + r, 1.0);
        }
        for k in 0..12 {
            a.set(ROW_SLACK + k, 10 + k, -1.0);
        }
        for i in 0..7 {
            a.set(ROW_JOINT + i, 3 + i, 1.0);
            a.set(ROW_JOINT + 7 + i, 3 + i, -1.0);
            a.set(ROW_JOINT + i, VAR_JOINT_SLACK + i, -1.0);
            a.set(ROW_JOINT + 7 + i, VAR_JOINT_SLACK + i, -1.0);
            a.set(ROW_JOINT_SLACK + i, VAR_JOINT_SLACK + i, -1.0);
        }
        a.set(ROW_YAW, 2, 1.0);
        a.set(ROW_YAW + 1, 2, -1.0);
        for r in 0..2 {
            a.set(ROW_BASE_ACC_SOC + 1 + r, r, -1.0);
        }
        a.set(ROW_EE_SOC, VAR_EE_SLACK, -1.0);
        a.set(ROW_EE_SLACK, VAR_EE_SLACK, -1.0);
        let mut p = p;
        for i in 0..10 {
            p.set(i, i, 1.0);
        }
        let q = vec![0.0; N_VARS];
        let mut b = vec![0.0; N_ROWS];
        for (r0, _) in SOCS {
            b[r0] = 1.0;
        }
        let cones = [
            SupportedConeT::ZeroConeT(6),
            SupportedConeT::NonnegativeConeT(N_NONNEG),
            SupportedConeT::SecondOrderConeT(SOCS[0].1),
            SupportedConeT::SecondOrderConeT(SOCS[1].1),
            SupportedConeT::SecondOrderConeT(SOCS[2].1),
        ];
        // The structure is checked now; the solver that is kept is built from the first real data.
        DefaultSolver::new(&p.matrix, &q, &a.matrix, &b, &cones, settings()).ok()?;
        Some(Self {
            fast: None,
            fast_iterations: 0,
            working_set: WorkingSet::default(),
            solver: None,
            cones,
            p,
            a,
            q,
            b,
        })
    }

    /// Write this tick's problem: the cost from `task`, the rows from `task` and `lim`. Returns
    /// the exact penalty `rho` of the task slack (the joint and EE slacks cost `10 rho`): above
    /// the task multipliers (by a factor 1000: with limits active they can far exceed the
    /// unconstrained ones), at most [`RHO_MAX`].
    pub(crate) fn fill(&mut self, task: &Task, lim: &TickLimits) -> f64 {
        let (m, j, b, x0) = (task.m, task.j, task.b, task.x0);
        let s = task.w_c.map(f64::sqrt);
        let metric = MatN::from_fn(|r, c| s[r] * m[(r, c)] * s[c]);
        let rho = (1e3 * (task.nu.amax() + 1.0) + 1e3).min(RHO_MAX);
        let dt = lim.dt;
        let (j_lin, m_r, d) = (&lim.j_lin, &lim.m_r, &lim.d);
        self.set_metric(&metric);
        let ax0 = metric * x0;
        for i in 0..NV {
            self.q[i] = -ax0[i];
        }
        for i in NV..VAR_JOINT_SLACK {
            self.q[i] = rho;
        }
        for i in VAR_JOINT_SLACK..self.q.len() {
            self.q[i] = 10.0 * rho;
        }
        for r in 0..6 {
            for c in 0..NV {
                self.a.set(ROW_TASK + r, c, j[(r, c)]);
                if r < 3 {
                    self.a.set(ROW_EE_SOC + 1 + r, c, -dt * j_lin[(r, c)]);
                }
            }
            self.b[ROW_TASK + r] = b[r];
        }
        for i in 0..NA {
            for c in 0..NA {
                self.a.set(ROW_TAU + i, NB + c, m_r[(i, c)]);
                self.a.set(ROW_TAU + NA + i, NB + c, -m_r[(i, c)]);
            }
            // tau_cmd = M_r x + c_r - gf g within [lo, hi].
            let off = lim.c_r[i] - lim.gf * lim.g_r[i];
            self.b[ROW_TAU + i] = lim.tau_hi[i] - off;
            self.b[ROW_TAU + NA + i] = -(lim.tau_lo[i] - off);
            self.b[ROW_JOINT + i] = lim.j_hi[i];
            self.b[ROW_JOINT + NA + i] = -lim.j_lo[i];
        }
        for r2 in 0..2 {
            self.b[ROW_BASE_ACC_SOC + 1 + r2] = d[r2];
            self.a.set(ROW_BASE_SOC + 1 + r2, r2, -dt);
            self.b[ROW_BASE_SOC + 1 + r2] = lim.base_velocity[r2] + dt * d[r2];
        }
        self.b[ROW_BASE_ACC_SOC] = lim.base_accel;
        self.b[ROW_YAW] = lim.yaw_hi;
        self.b[ROW_YAW + 1] = -lim.yaw_lo;
        self.b[ROW_BASE_SOC] = lim.base_speed;
        self.b[ROW_EE_SOC] = lim.ee_speed_cap;
        let v_ee0 = j_lin * (lim.qd0 + d * dt);
        for r3 in 0..3 {
            self.b[ROW_EE_SOC + 1 + r3] = v_ee0[r3];
        }
        rho
    }

    /// The last solve's `x` and slacks.
    pub(crate) fn read(&self) -> Solution {
        Solution::of(self.solution())
    }

    /// Write the metric `A` (upper triangle of the 10 x 10 block).
    fn set_metric(&mut self, metric: &MatN) {
        for c in 0..10 {
            for r in 0..=c {
                self.p.set(r, c, metric[(r, c)]);
            }
        }
    }

    /// Solve with the data written since the last solve.
    /// The first call builds the solver from this data (its equilibration then fits real values, a
    /// one-time allocation at the first solve); later calls update the values in place.
    pub fn solve(&mut self) -> QpOutcome {
        self.fast = None;
        let solver = match self.solver.as_mut() {
            Some(solver) => {
                let updated = solver
                    .update_P(&self.p.matrix.nzval)
                    .and_then(|_| solver.update_A(&self.a.matrix.nzval))
                    .and_then(|_| solver.update_q(&self.q))
                    .and_then(|_| solver.update_b(&self.b));
                if updated.is_err() {
                    return QpOutcome::Failed(SolverStatus::Unsolved);
                }
                solver
            }
            None => {
                let Ok(solver) = DefaultSolver::new(
                    &self.p.matrix,
                    &self.q,
                    &self.a.matrix,
                    &self.b,
                    &self.cones,
                    settings(),
                ) else {
                    return QpOutcome::Failed(SolverStatus::Unsolved);
                };
                self.solver.insert(solver)
            }
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpOutcome::Solved,
            s => QpOutcome::Failed(s),
        }
    }

    /// The last solution (30).
    pub fn solution(&self) -> &[f64] {
        if let Some(x) = &self.fast {
            return x;
        }
        self.solver
            .as_ref()
            .map(|s| s.solution.x.as_slice())
            .unwrap_or(&[])
    }

    /// The same QP solved exactly when only a few linear limits bind: a primal-dual active-set
    /// iteration on the task equality and the linear limits (torque, joint box, yaw), with every
    /// slack at zero, the cones left out; then the full QP's
    /// optimality conditions are checked: every limit met, the cones strictly inside (their
    /// multipliers zero), the active limits' multipliers non-negative, the task's below `rho` and
    /// the joint rows' below their slack's `10 rho` (so zero slack is optimal for the exact
    /// penalties). Those conditions hold only at the unique optimum (the problem is strictly
    /// convex in `x`, and zero slack is then optimal), so a `Some` is the QP's solution; `None` when
    /// the iteration does not settle within its bounds, or a condition fails: then call
    /// [`TaskQp::solve`]. `rho` is the task slack's price written into `q`. Allocates nothing.
    pub fn solve_active_set(&mut self, rho: f64) -> Option<u32> {
        use nalgebra::{SMatrix, SVector};
        self.fast = None;
        // Dense P (10 x 10), x0 = -P^-1 q, the task rows and the linear limit rows.
        let mut p = SMatrix::<f64, 10, 10>::zeros();
        for c in 0..10 {
            for r in 0..=c {
                let v = self.p.get(r, c);
                p[(r, c)] = v;
                p[(c, r)] = v;
            }
        }
        let chol = p.cholesky()?;
        let p_inv = chol.inverse();
        let q = SVector::<f64, 10>::from_fn(|i, _| self.q[i]);
        let x0 = -(p_inv * q);
        let a_at = |r: usize, c: usize| -> f64 { self.a.get(r, c) };
        let mut g = [[0.0f64; 10]; N_LIN];
        let mut h = [0.0f64; N_LIN];
        for (k, row) in g.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = a_at(ROW_TAU + k, c);
            }
            h[k] = self.b[ROW_TAU + k];
        }
        let mut task = [[0.0f64; 10]; 6];
        for (r, row) in task.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = a_at(ROW_TASK + r, c);
            }
        }
        let mut active = [0usize; MAX_ACTIVE];
        let mut n_active = 0usize;
        let mut mu = [0.0f64; MAX_EQ];
        for it in 1..=3 * MAX_ACTIVE as u32 {
            // The equality-constrained QP with E = [task; active rows]: mu = K^-1 (E x0 - e),
            // K = E P^-1 E^T, x = x0 - P^-1 E^T mu.
            let m = 6 + n_active;
            let row = |i: usize| -> ([f64; 10], f64) {
                if i < 6 {
                    (task[i], self.b[ROW_TASK + i])
                } else {
                    (g[active[i - 6]], h[active[i - 6]])
                }
            };
            let mut y = [[0.0f64; 10]; MAX_EQ]; // P^-1 E^T, by row of E
            let mut rhs = [0.0f64; MAX_EQ];
            for (i, yi) in y.iter_mut().enumerate().take(m) {
                let (e, ei) = row(i);
                let ev = SVector::<f64, 10>::from_column_slice(&e);
                let v = p_inv * ev;
                yi.copy_from_slice(v.as_slice());
                rhs[i] = ev.dot(&x0) - ei;
            }
            let mut k = [[0.0f64; MAX_EQ]; MAX_EQ];
            for i in 0..m {
                let (ei, _) = row(i);
                for j in 0..m {
                    k[i][j] = (0..10).map(|c| ei[c] * y[j][c]).sum();
                }
            }
            if !cholesky_solve(&mut k, &mut rhs, m) {
                return None;
            }
            mu[..m].copy_from_slice(&rhs[..m]);
            let mut x = x0;
            for i in 0..m {
                for c in 0..10 {
                    x[c] -= y[i][c] * mu[i];
                }
            }
            // Drop the active limit with the most negative multiplier.
            let worst = (0..n_active)
                .filter(|&a| mu[6 + a] < -1e-12 * (1.0 + mu[6 + a].abs()))
                .min_by(|&a, &b| mu[6 + a].total_cmp(&mu[6 + b]));
            if let Some(a) = worst {
                active.copy_within(a + 1..n_active, a);
                n_active -= 1;
                continue;
            }
            // Add the most violated limit.
            let mut most: Option<(usize, f64)> = None;
            for (kk, gk) in g.iter().enumerate() {
                if active[..n_active].contains(&kk) {
                    continue;
                }
                let v: f64 = (0..10).map(|c| gk[c] * x[c]).sum::<f64>() - h[kk];
                if v > 1e-9 * (1.0 + h[kk].abs()) && most.is_none_or(|(_, w)| v > w) {
                    most = Some((kk, v));
                }
            }
            match most {
                Some((kk, _)) => {
                    // More rows than variables: the task cannot hold exactly (the QP relaxes it).
                    if n_active == MAX_ACTIVE || 6 + n_active + 1 > 10 {
                        return None;
                    }
                    active[n_active] = kk;
                    n_active += 1;
                }
                None => {
                    // Optimality of the full QP.
                    if mu[..6].iter().any(|v| v.abs() >= rho) {
                        return None;
                    }
                    for a in 0..n_active {
                        let r = ROW_TAU + active[a];
                        if (ROW_JOINT..ROW_YAW).contains(&r) && mu[6 + a] >= 10.0 * rho {
                            return None;
                        }
                    }
                    // The cones strictly inside: s = b - A z, ||s[1..]|| < s[0].
                    for (r0, n) in SOCS {
                        let s0 = self.b[r0];
                        let mut norm2 = 0.0;
                        for r in r0 + 1..r0 + n {
                            let ax: f64 = (0..10).map(|c| a_at(r, c) * x[c]).sum();
                            norm2 += (self.b[r] - ax).powi(2);
                        }
                        if norm2.sqrt() >= s0 * (1.0 - 1e-9) {
                            return None;
                        }
                    }
                    if !x.iter().all(|v| v.is_finite()) {
                        return None;
                    }
                    let mut z = [0.0; N_VARS];
                    z[..10].copy_from_slice(x.as_slice());
                    self.fast = Some(z);
                    self.fast_iterations = it;
                    return Some(it);
                }
            }
        }
        None
    }

    /// The entry of `A` at (row, column), zero outside the pattern.
    fn a_at(&self, r: usize, c: usize) -> f64 {
        self.a.get(r, c)
    }

    /// The QP in the reduced variables `x` (`cone_set/`): the slacks eliminated as the exact
    /// penalties they are (task `rho`, joint box and EE cone `10 rho`).
    fn reduced(&self, rho: f64) -> Problem {
        let mut pm = nalgebra::SMatrix::<f64, 10, 10>::zeros();
        for c in 0..10 {
            for r in 0..=c {
                let v = self.p.get(r, c);
                pm[(r, c)] = v;
                pm[(c, r)] = v;
            }
        }
        let row = |r: usize| -> [f64; 10] { std::array::from_fn(|c| self.a_at(r, c)) };
        let mut cap = [f64::INFINITY; cone_set::N_LIN];
        for (k, v) in cap.iter_mut().enumerate() {
            if (ROW_JOINT..ROW_YAW).contains(&(ROW_TAU + k)) {
                *v = 10.0 * rho;
            }
        }
        let cone = |i: usize| -> Cone {
            let (r0, n) = SOCS[i];
            let dim = n - 1;
            let mut g = [[0.0; 10]; 3];
            let mut h = [0.0; 3];
            for k in 0..dim {
                // s = b - A z: y = b[r] - A[r] x.
                g[k] = row(r0 + 1 + k).map(|v| -v);
                h[k] = self.b[r0 + 1 + k];
            }
            Cone {
                g,
                h,
                dim,
                r: self.b[r0],
                cap: if r0 == ROW_EE_SOC {
                    10.0 * rho
                } else {
                    f64::INFINITY
                },
            }
        };
        Problem {
            p: pm,
            q: nalgebra::SVector::<f64, 10>::from_fn(|i, _| self.q[i]),
            task: std::array::from_fn(|i| row(ROW_TASK + i)),
            b: std::array::from_fn(|i| self.b[ROW_TASK + i]),
            rho,
            g: std::array::from_fn(|k| row(ROW_TAU + k)),
            h: std::array::from_fn(|k| self.b[ROW_TAU + k]),
            cap,
            cones: [cone(0), cone(1), cone(2)],
        }
    }

    /// The extended active-set path (`cone_set/`): the same QP solved exactly with the cones,
    /// many limits at once and the relaxed task or joint rows, in at most
    /// [`cone_set::MAX_SOLVES`] linear solves, warm-started from the previous tick's working set.
    /// `Some((solves, a cone held))` when its answer is certified optimal (then in
    /// [`TaskQp::solution`], the slacks filled in), `None`: call [`TaskQp::solve`]. Allocates
    /// nothing.
    pub fn solve_cone_set(&mut self, rho: f64) -> Option<(u32, bool)> {
        self.fast = None;
        let prob = self.reduced(rho);
        let answer = cone_set::solve(&prob, &mut self.working_set)?;
        let x = answer.x;
        let mut z = [0.0; N_VARS];
        z[..10].copy_from_slice(x.as_slice());
        for i in 0..6 {
            let r: f64 = (0..10).map(|c| prob.task[i][c] * x[c]).sum::<f64>() - prob.b[i];
            z[10 + i] = r.max(0.0);
            z[16 + i] = (-r).max(0.0);
        }
        for i in 0..NA {
            let over = |k: usize| (0..10).map(|c| prob.g[k][c] * x[c]).sum::<f64>() - prob.h[k];
            let (up, down) = (ROW_JOINT - ROW_TAU + i, ROW_JOINT - ROW_TAU + NA + i);
            z[VAR_JOINT_SLACK + i] = over(up).max(over(down)).max(0.0);
        }
        // The EE cone's slack: how far beyond its radius the answer is (zero inside).
        let ee = &prob.cones[2];
        let ee_norm = (0..ee.dim)
            .map(|k| ee.h[k] + (0..10).map(|c| ee.g[k][c] * x[c]).sum::<f64>())
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        z[VAR_EE_SLACK] = (ee_norm - ee.r).max(0.0);
        self.fast = Some(z);
        self.fast_iterations = answer.solves;
        Some((answer.solves, answer.cone_held))
    }

    /// After clarabel answered a tick the extended path gave up on: the extended path's working
    /// set taken from clarabel's answer (its active rows and cones, the cones' multipliers), so
    /// that the next tick starts near its optimum instead of from nothing. Allocates nothing.
    pub fn warm_start_from_solver(&mut self, rho: f64) {
        let Some(solver) = self.solver.as_ref() else {
            return;
        };
        let (x, z) = (&solver.solution.x, &solver.solution.z);
        if x.len() < 10 || z.len() < N_ROWS {
            return;
        }
        let x = nalgebra::SVector::<f64, 10>::from_fn(|i, _| x[i]);
        let lambda = SOCS.map(|(r0, _)| z[r0]);
        self.working_set = WorkingSet::at(&self.reduced(rho), &x, &lambda);
    }

    /// The problem data as dense row-major matrices, for exporting it to another solver
    /// (allocates): `A z + s = b` with `s` in the cones of the module doc.
    #[cfg(feature = "diagnostics")]
    pub fn dense(&self) -> DenseQp {
        let dense_of = |pat: &Pattern, cols: usize| {
            let m = &pat.matrix;
            let mut out = vec![0.0; pat.rows * cols];
            for c in 0..cols {
                for k in m.colptr[c]..m.colptr[c + 1] {
                    out[m.rowval[k] * cols + c] = m.nzval[k];
                }
            }
            out
        };
        let mut p = dense_of(&self.p, N_VARS);
        for r in 0..N_VARS {
            for c in 0..r {
                p[r * N_VARS + c] = p[c * N_VARS + r];
            }
        }
        DenseQp {
            n_vars: N_VARS,
            p,
            q: self.q.clone(),
            a: dense_of(&self.a, N_VARS),
            b: self.b.clone(),
            equalities: ROW_TASK..ROW_SLACK,
            nonnegative: ROW_SLACK..ROW_BASE_ACC_SOC,
            cones: SOCS,
        }
    }

    /// When the last solve took the active-set path: solve the same data with clarabel too and
    /// return the largest difference of the accelerations `x` (relative to `max(|x|, 1)`); the
    /// active-set solution stays the one in [`TaskQp::solution`]. For tests (allocates).
    #[cfg(feature = "diagnostics")]
    pub fn cross_check(&mut self) -> Option<f64> {
        let fast = self.fast?;
        let Some(slow) = self.reference_solve() else {
            return Some(f64::INFINITY);
        };
        Some(
            (0..10)
                .map(|i| (fast[i] - slow[i]).abs() / slow[i].abs().max(1.0))
                .fold(0.0, f64::max),
        )
    }

    /// Solve the data of the last solve again with clarabel, the reference, and return its
    /// solution (30); the last solve's own answer stays the one in [`TaskQp::solution`]. For
    /// tests and benchmarks (allocates).
    #[cfg(feature = "diagnostics")]
    pub fn reference_solve(&mut self) -> Option<Vec<f64>> {
        // A solver of its own, at tight tolerances (the controller's is tuned for speed).
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(400)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .tol_ktratio(1e-10)
            .build()
            .ok()?;
        let mut solver = DefaultSolver::new(
            &self.p.matrix,
            &self.q,
            &self.a.matrix,
            &self.b,
            &self.cones,
            settings,
        )
        .ok()?;
        solver.solve();
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        )
        .then(|| solver.solution.x.clone())
    }

    /// Clarabel as the controller runs it, on the data of the last solve (its time is the
    /// benchmark's reference); the last solve's own answer stays. Allocates nothing but
    /// clarabel's own.
    #[cfg(feature = "diagnostics")]
    pub fn clarabel_again(&mut self) -> bool {
        let (fast, it) = (self.fast, self.fast_iterations);
        let solved = self.solve() == QpOutcome::Solved;
        self.fast = fast;
        self.fast_iterations = it;
        solved
    }

    /// Iterations of the last solve.
    pub fn iterations(&self) -> u32 {
        if self.fast.is_some() {
            return self.fast_iterations;
        }
        self.solver
            .as_ref()
            .map(|s| s.solution.iterations)
            .unwrap_or(0)
    }
}
