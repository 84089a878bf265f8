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
//!            -a_max <= R^T (x_xy + d_xy) <= a_max    base acceleration, body frame (2 x 2)
//!            lo_yaw <= x_yaw <= hi_yaw               yaw acceleration and rate (2)
//!            || v_xy + dt (x_xy + d_xy) || <= v_max  base speed (second-order cone, 3)
//!            || J_lin (qd0 + dt (x + d)) || <= v_cap + u, u >= 0   EE speed (second-order cone, 4)
//! ```
//!
//! With no limit active, the optimum is `x0 + A^-1 J^T Lambda_W (b - J x0)`, the closed-form law
//! (`x0 = M^-1 Gamma_n`); the L1 slack is an exact penalty (rho above the task multipliers), so the
//! task holds exactly whenever the limits allow it and degrades to the least violation otherwise:
//! the task first, the posture second. The joint box has its own exact penalty, `rho_j = 10 rho` (larger factors make the solver
//! misjudge the problem as unbounded at some poses, a scaling effect):
//! torque and torque rate are the robot's hard limits, and from a state beyond a position limit the
//! box may ask for more than the torque rate can give in one tick; the slack then drives the joint
//! back as fast as the torque rate allows instead of making the QP infeasible. The EE speed cap has
//! the same exact penalty, for the same reason (a state already above the cap). Only the torque,
//! torque-rate and base limits are hard: the robot's own limits.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Number of variables.
pub const N_VARS: usize = 30;
/// The EE-speed slack variable.
pub const VAR_EE_SLACK: usize = 29;
/// First joint-slack variable.
pub const VAR_JOINT_SLACK: usize = 22;
/// Rows of each block.
pub const ROW_TASK: usize = 0;
/// Slack sign rows.
pub const ROW_SLACK: usize = 6;
/// Torque upper rows (7), then lower (7).
pub const ROW_TAU: usize = 18;
/// Joint box upper rows (7), then lower (7).
pub const ROW_JOINT: usize = 32;
/// Base body-frame acceleration rows: upper (2), lower (2).
pub const ROW_BASE_ACC: usize = 46;
/// Yaw rows: upper, lower.
pub const ROW_YAW: usize = 50;
/// Joint slack sign rows (7).
pub const ROW_JOINT_SLACK: usize = 52;
/// EE slack sign row.
pub const ROW_EE_SLACK: usize = 59;
/// Base speed cone (3 rows).
pub const ROW_BASE_SOC: usize = 60;
/// EE speed cone (4 rows).
pub const ROW_EE_SOC: usize = 63;
/// Number of rows.
pub const N_ROWS: usize = 67;
const N_NONNEG: usize = ROW_BASE_SOC - ROW_SLACK;

/// A CSC matrix with a fixed pattern and an index table to write values by (row, column).
struct Pattern {
    matrix: CscMatrix<f64>,
    index: Vec<Option<usize>>,
    rows: usize,
}

impl Pattern {
    fn new(rows: usize, cols: usize, entries: &[(usize, usize)]) -> Self {
        let mut by_col: Vec<Vec<usize>> = vec![Vec::new(); cols];
        for &(r, c) in entries {
            by_col[c].push(r);
        }
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut index = vec![None; rows * cols];
        for (c, rs) in by_col.iter_mut().enumerate() {
            rs.sort_unstable();
            rs.dedup();
            for &r in rs.iter() {
                index[c * rows + r] = Some(rowval.len());
                rowval.push(r);
            }
            colptr.push(rowval.len());
        }
        let nz = rowval.len();
        Self {
            matrix: CscMatrix::new(rows, cols, colptr, rowval, vec![0.0; nz]),
            index,
            rows,
        }
    }
    #[inline]
    fn set(&mut self, r: usize, c: usize, v: f64) {
        if let Some(i) = self.index[c * self.rows + r] {
            self.matrix.nzval[i] = v;
        }
    }
}

/// The QP's data, written by the controller each tick.
pub struct TaskQp {
    solver: Option<DefaultSolver<f64>>,
    cones: [SupportedConeT<f64>; 4],
    p: Pattern,
    a: Pattern,
    /// Linear cost (22).
    pub q: Vec<f64>,
    /// Right-hand side (59).
    pub b: Vec<f64>,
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
            for c in 0..2 {
                a_entries.push((ROW_BASE_ACC + r, c));
                a_entries.push((ROW_BASE_ACC + 2 + r, c));
            }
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
        a.set(ROW_EE_SOC, VAR_EE_SLACK, -1.0);
        a.set(ROW_EE_SLACK, VAR_EE_SLACK, -1.0);
        let mut p = p;
        for i in 0..10 {
            p.set(i, i, 1.0);
        }
        let q = vec![0.0; N_VARS];
        let mut b = vec![0.0; N_ROWS];
        b[ROW_BASE_SOC] = 1.0;
        b[ROW_EE_SOC] = 1.0;
        let cones = [
            SupportedConeT::ZeroConeT(6),
            SupportedConeT::NonnegativeConeT(N_NONNEG),
            SupportedConeT::SecondOrderConeT(3),
            SupportedConeT::SecondOrderConeT(4),
        ];
        // The structure is checked now; the solver that is kept is built from the first real data.
        DefaultSolver::new(&p.matrix, &q, &a.matrix, &b, &cones, settings()).ok()?;
        Some(Self {
            solver: None,
            cones,
            p,
            a,
            q,
            b,
        })
    }

    /// Write the metric `A` (upper triangle of the 10 x 10 block).
    pub fn set_metric(&mut self, metric: &crate::weighted::MatN) {
        for c in 0..10 {
            for r in 0..=c {
                self.p.set(r, c, metric[(r, c)]);
            }
        }
    }

    /// Write a constraint-matrix entry (the pattern decides whether it exists).
    #[inline]
    pub fn set_a(&mut self, r: usize, c: usize, v: f64) {
        self.a.set(r, c, v);
    }

    /// Solve with the data written since the last solve.
    /// The first call builds the solver from this data (its equilibration then fits real values, a
    /// one-time allocation at the first solve); later calls update the values in place.
    pub fn solve(&mut self) -> QpOutcome {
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
        self.solver
            .as_ref()
            .map(|s| s.solution.x.as_slice())
            .unwrap_or(&[])
    }

    /// The problem data as dense row-major matrices, for exporting it to another solver (allocates):
    /// `(P (full, symmetric), q, A, b)` with `A z + s = b`, `s` in the cones of the module doc.
    pub fn dense(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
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
        (p, self.q.clone(), dense_of(&self.a, N_VARS), self.b.clone())
    }

    /// Iterations of the last solve.
    pub fn iterations(&self) -> u32 {
        self.solver
            .as_ref()
            .map(|s| s.solution.iterations)
            .unwrap_or(0)
    }
}
