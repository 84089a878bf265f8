//! The extended path's problem (the QP of `qp.rs` in its reduced variables), its working set and
//! answer, the reasons it gives up, and the small vector helpers both the iteration (`mod.rs`) and
//! the certificate (`certify.rs`) use.

use nalgebra::{SMatrix, SVector};

pub(super) type V10 = SVector<f64, 10>;
pub(super) type M10 = SMatrix<f64, 10, 10>;

/// Task rows.
pub(crate) const N_TASK: usize = 6;
/// Linear limit rows (torque 14, joint box 14, yaw 2).
pub(crate) const N_LIN: usize = 30;
/// Cones.
pub(crate) const N_CONES: usize = 3;
/// Equality rows at most (the variables).
pub(super) const MAX_EQ: usize = 10;
/// The budget of linear solves (each a 10 x 10 Cholesky and at most a 10-row Schur complement)
/// per tick: the bound of the path's time.
pub(crate) const MAX_SOLVES: u32 = 60;
/// Newton steps on the cones' multipliers per working set.
pub(super) const MAX_NEWTON: u32 = 12;
/// Relative feasibility tolerance.
pub(super) const TOL: f64 = 1e-9;

/// Why the path gave up (a diagnostic, counted per reason, read by `cone_set_failures`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GiveUp {
    /// The working set's Hessian `H` is not positive definite.
    NotPositiveDefinite,
    /// More held rows than variables.
    TooManyHeld,
    /// The held rows are dependent.
    DependentHeld,
    /// The budget of [`MAX_SOLVES`] linear solves spent.
    Budget,
    /// A held cone's vector has zero length.
    ZeroCone,
    /// Newton's system on the cones' multipliers is singular.
    NewtonSingular,
    /// The certificate of optimality: a cone off its state (inside, on its surface, beyond it).
    CertificateCone,
    /// The certificate: a linear row on the wrong side for its state.
    CertificateRow,
    /// The certificate: a held row's multiplier outside its sign or cap.
    CertificateMultiplier,
    /// The certificate: a relaxed task row on its met side, or a non-finite answer.
    CertificateTask,
    /// No room for an entering row (a dependent set, `make_room`).
    NoRoom,
    /// Nothing can give way for an entering hard row (dependent hard limits, `make_room`).
    NothingGivesWay,
    /// Newton's method on the cones' multipliers did not converge in [`MAX_NEWTON`] steps.
    NewtonNotConverged,
}

#[cfg(feature = "diagnostics")]
impl GiveUp {
    /// Every reason, in the order of the counters.
    pub(crate) const ALL: [GiveUp; 13] = [
        GiveUp::NotPositiveDefinite,
        GiveUp::TooManyHeld,
        GiveUp::DependentHeld,
        GiveUp::Budget,
        GiveUp::ZeroCone,
        GiveUp::NewtonSingular,
        GiveUp::CertificateCone,
        GiveUp::CertificateRow,
        GiveUp::CertificateMultiplier,
        GiveUp::CertificateTask,
        GiveUp::NoRoom,
        GiveUp::NothingGivesWay,
        GiveUp::NewtonNotConverged,
    ];
    /// The reason's name, as the benchmark prints it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            GiveUp::NotPositiveDefinite => "H not positive definite",
            GiveUp::TooManyHeld => "more held rows than variables",
            GiveUp::DependentHeld => "dependent held rows",
            GiveUp::Budget => "budget of linear solves spent",
            GiveUp::ZeroCone => "cone vector of zero length",
            GiveUp::NewtonSingular => "Newton's system singular",
            GiveUp::CertificateCone => "certificate: a cone",
            GiveUp::CertificateRow => "certificate: a linear row",
            GiveUp::CertificateMultiplier => "certificate: a multiplier",
            GiveUp::CertificateTask => "certificate: a task row",
            GiveUp::NoRoom => "no room for an entering row",
            GiveUp::NothingGivesWay => "nothing gives way for a hard row",
            GiveUp::NewtonNotConverged => "Newton on the cones did not converge",
        }
    }
}

/// The count of each [`GiveUp`] since the last read (diagnostics only; relaxed atomics, no
/// allocation).
#[cfg(feature = "diagnostics")]
pub(crate) static FAILURES: [std::sync::atomic::AtomicU32; GiveUp::ALL.len()] =
    [const { std::sync::atomic::AtomicU32::new(0) }; GiveUp::ALL.len()];

/// The path gives up for `why` (counted with the diagnostics feature; the robot's build keeps no
/// global counter).
pub(super) fn fail<T>(why: GiveUp) -> Option<T> {
    #[cfg(feature = "diagnostics")]
    FAILURES[why as usize].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(feature = "diagnostics"))]
    let _ = why;
    None
}

/// A second-order cone `|| h + G x || <= r` (at most 3 components).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cone {
    /// `G` by row.
    pub g: [[f64; 10]; 3],
    /// See above.
    pub h: [f64; 3],
    /// Components.
    pub dim: usize,
    /// The radius.
    pub r: f64,
    /// The largest multiplier (the price of its slack; infinite for a hard cone).
    pub cap: f64,
}

/// The QP in the reduced variables (module doc).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Problem {
    /// The metric `P` (SPD) and the linear cost `q`.
    pub p: M10,
    /// See above.
    pub q: V10,
    /// The task rows `t_i x = b_i` and their penalty `rho`.
    pub task: [[f64; 10]; N_TASK],
    /// See above.
    pub b: [f64; N_TASK],
    /// See above.
    pub rho: f64,
    /// The linear rows `g_k x <= h_k` and their penalties (infinite: hard).
    pub g: [[f64; 10]; N_LIN],
    /// See above.
    pub h: [f64; N_LIN],
    /// See above.
    pub cap: [f64; N_LIN],
    /// The cones.
    pub cones: [Cone; N_CONES],
}

/// A row's state in the working set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Row {
    /// Not in the working set.
    Free,
    /// An equality.
    Held,
    /// Its multiplier fixed at `sign` times its cap.
    Relaxed(f64),
}

/// A cone's state in the working set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ConeState {
    /// Not in the working set (strictly inside, or not yet seen violated).
    Free,
    /// Held on its surface, `|y| = r`, its multiplier `eta r` in `[0, cap]`.
    Surface,
    /// Beyond its surface with its slack in use, `|y| >= r`: its multiplier is fixed at its cap
    /// (the exact penalty `cap (|y| - r)`, the EE cone's), `eta |y| = cap`.
    Slack,
}

/// The working set (kept from tick to tick: the warm start).
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorkingSet {
    pub(super) task: [Row; N_TASK],
    pub(super) lin: [Row; N_LIN],
    pub(super) cone: [ConeState; N_CONES],
    pub(super) eta: [f64; N_CONES],
}

impl Default for WorkingSet {
    fn default() -> Self {
        Self {
            task: [Row::Held; N_TASK],
            lin: [Row::Free; N_LIN],
            cone: [ConeState::Free; N_CONES],
            eta: [0.0; N_CONES],
        }
    }
}

impl WorkingSet {
    /// The working set at a point `x` another solver found optimal (clarabel, when the path gave
    /// up), the warm start of the next tick: the rows and cones on their bound (within `1e-7`
    /// relative) held, those beyond it relaxed (a task row, a joint row, the EE cone on its
    /// slack), the rest free; a held cone's `eta` from its multiplier `lambda` (clarabel's dual
    /// `z0` of the cone), `eta = lambda / r`. Only a start: the iteration and the certificate
    /// decide.
    pub(crate) fn at(p: &Problem, x: &V10, lambda: &[f64; N_CONES]) -> Self {
        const NEAR: f64 = 1e-7;
        let mut ws = Self::default();
        for i in 0..N_TASK {
            let r = dot(&p.task[i], x) - p.b[i];
            if r.abs() > NEAR * (1.0 + p.b[i].abs()) {
                ws.task[i] = Row::Relaxed(r.signum());
            }
        }
        for k in 0..N_LIN {
            let v = dot(&p.g[k], x) - p.h[k];
            let tol = NEAR * (1.0 + p.h[k].abs());
            ws.lin[k] = if v > tol && p.cap[k].is_finite() {
                Row::Relaxed(1.0)
            } else if v >= -tol {
                Row::Held
            } else {
                Row::Free
            };
        }
        for (c, cone) in p.cones.iter().enumerate() {
            let n = cone_y(cone, x).1;
            if cone.cap.is_finite() && n > cone.r * (1.0 + NEAR) {
                ws.cone[c] = ConeState::Slack;
                ws.eta[c] = cone.cap / n;
            } else if n >= cone.r * (1.0 - NEAR) && cone.r > 0.0 {
                ws.cone[c] = ConeState::Surface;
                ws.eta[c] = (lambda[c] / cone.r).max(0.0);
            }
        }
        ws
    }
}

/// The answer: `x`, the linear solves it took, whether a cone is held.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Answer {
    /// The optimum.
    pub x: V10,
    /// Linear solves.
    pub solves: u32,
    /// A cone on its surface, or beyond it on its slack, at the optimum.
    pub cone_held: bool,
}

/// One equality-constrained solve's result.
pub(super) struct EqSolution {
    pub(super) x: V10,
    /// Multipliers by equality row, in the order of `rows`.
    pub(super) mu: [f64; MAX_EQ],
    pub(super) rows: [usize; MAX_EQ],
    pub(super) n_rows: usize,
}

pub(super) fn dot(a: &[f64; 10], x: &V10) -> f64 {
    (0..10).map(|c| a[c] * x[c]).sum()
}

/// `y = h + G x` of a cone and its norm.
pub(super) fn cone_y(c: &Cone, x: &V10) -> ([f64; 3], f64) {
    let mut y = [0.0; 3];
    for i in 0..c.dim {
        y[i] = c.h[i] + dot(&c.g[i], x);
    }
    let n = y[..c.dim].iter().map(|v| v * v).sum::<f64>().sqrt();
    (y, n)
}

/// `G^T y` of a cone.
pub(super) fn cone_gty(c: &Cone, y: &[f64; 3]) -> V10 {
    let mut w = V10::zeros();
    for i in 0..c.dim {
        for k in 0..10 {
            w[k] += c.g[i][k] * y[i];
        }
    }
    w
}

/// Equality row `i` of the working set: task rows `0..6`, linear rows `6..`.
pub(super) fn eq_row(p: &Problem, i: usize) -> (&[f64; 10], f64) {
    if i < N_TASK {
        (&p.task[i], p.b[i])
    } else {
        (&p.g[i - N_TASK], p.h[i - N_TASK])
    }
}
