//! Hooks for tests and benchmarks, compiled only with the `diagnostics` feature (the control
//! crate's own tests, the workspace's benchmarks): never part of the robot's build.
//!
//! - [`WholeBodyController::set_force_qp`]: always call clarabel (skip the closed form and the
//!   active-set path);
//! - [`WholeBodyController::set_cross_check`] and [`WholeBodyController::active_set_error`]:
//!   solve every active-set tick with clarabel too and keep the largest difference;
//! - [`WholeBodyController::qp_dense`] and [`WholeBodyController::qp_solution`]: the last QP, to
//!   export it to another solver (`benches/control_step.rs`, `benches/pinocchio/`);
//! - [`WholeBodyController::reference_solve`]: the last QP tick solved again by clarabel at
//!   tolerances of 1e-12, with both answers' cost and infeasibility ([`ReferenceAnswer`]);
//! - [`WholeBodyController::closed_form_torque`]: the law with every limit lifted, for one call;
//! - [`record_inputs`] and [`take_recorded_inputs`]: every controller's inputs, tick by tick, so
//!   that a benchmark replays the ticks of a simulated run (`benches/control_step.rs`).

use crate::command::{ActiveLimits, ControlInput, StepStatus};
use crate::controller::WholeBodyController;
use crate::qp::{DenseQp, Solution};
use crate::weighted::{NA, NV};

/// The reference's answer to the last QP tick, beside the step's own
/// ([`WholeBodyController::reference_solve`]).
#[derive(Clone, Copy, Debug)]
pub struct ReferenceAnswer {
    /// The reference's accelerations (10).
    pub x: [f64; NV],
    /// The limits active at the reference's answer.
    pub active: ActiveLimits,
    /// The reference's QP cost and infeasibility.
    pub cost: f64,
    /// See above.
    pub violation: f64,
    /// The step's own answer's QP cost and infeasibility.
    pub own_cost: f64,
    /// See above.
    pub own_violation: f64,
}

impl WholeBodyController {
    /// Cross-check every active-set solve against clarabel (allocates); the largest difference
    /// seen is in [`WholeBodyController::active_set_error`].
    pub fn set_cross_check(&mut self, on: bool) {
        self.diag.cross_check = on.then_some(0.0);
    }

    /// The largest relative difference between the active-set path and clarabel since
    /// [`WholeBodyController::set_cross_check`], if checking.
    pub fn active_set_error(&self) -> Option<f64> {
        self.diag.cross_check
    }

    /// Set the base's commanded velocity (world frame, m/s, m/s, rad/s): the state the base's
    /// speed limit starts from.
    pub fn set_base_velocity(&mut self, v: [f64; 3]) {
        self.state.base_velocity = nalgebra::Vector3::new(v[0], v[1], v[2]);
    }

    /// Skip the closed-form and active-set paths and always call clarabel.
    pub fn set_force_qp(&mut self, on: bool) {
        self.diag.force_qp = on;
    }

    /// The QP data of the last QP tick, dense, with its row blocks.
    pub fn qp_dense(&self) -> DenseQp {
        self.qp.dense()
    }

    /// The last QP solution `z` (30: x, task slacks, joint slacks, EE slack).
    pub fn qp_solution(&self) -> &[f64] {
        self.qp.solution()
    }

    /// The last QP tick's data solved again by clarabel, the reference, at tight tolerances
    /// (1e-12; the step's own answer is left as it was): clarabel's `x`, the limits it reaches,
    /// and both answers' costs and infeasibilities ([`DenseQp::cost_and_violation`]). `None`
    /// before a QP tick or when clarabel fails. Allocates.
    pub fn reference_solve(&mut self) -> Option<ReferenceAnswer> {
        let (lim, b) = self.diag.last_qp?;
        let z = self.qp.reference_solve()?;
        let sol = Solution::of(&z);
        let mut x = [0.0; NV];
        x.copy_from_slice(sol.x.as_slice());
        let dense = self.qp.dense();
        let (cost, violation) = dense.cost_and_violation(&z);
        let (own_cost, own_violation) = dense.cost_and_violation(self.qp.solution());
        Some(ReferenceAnswer {
            x,
            active: crate::controller::active_of(&sol, &lim, &b),
            cost,
            violation,
            own_cost,
            own_violation,
        })
    }

    /// The last QP tick's data solved again by clarabel as the controller runs it (for timing it
    /// beside the fast paths on the same problem): whether it solved.
    pub fn clarabel_again(&mut self) -> bool {
        self.qp.clarabel_again()
    }

    /// After an active-set solve (`fast`), solve the same data with clarabel and keep the
    /// difference, when cross-checking.
    pub(crate) fn cross_check(&mut self, fast: bool) {
        if fast
            && let Some(worst) = self.diag.cross_check
            && let Some(e) = self.qp.cross_check()
        {
            self.diag.cross_check = Some(worst.max(e));
        }
    }

    /// The closed-form law alone for the same inputs, without limits or state changes: the torque
    /// `tau = M qdd + c` it would command (N m, all 10 rows, base rows `M_adm qdd_v`) and `qdd`.
    /// For tests of the QP against the law.
    pub fn closed_form_torque(&mut self, input: &ControlInput) -> Option<([f64; NA], [f64; NV])> {
        let (state, gains, diag) = (self.state, self.gains, self.diag);
        self.diag.force_qp = false;
        // Relax every limit by using a copy of the limits that cannot bind.
        let limits = self.limits.clone();
        let cap = self.config.ee_speed_cap_m_per_s;
        let l = &mut self.limits;
        l.tau_max = [1e12; NA];
        l.tau_step = 1e12;
        l.qd_max = [1e12; NA];
        l.qdd_max = [1e12; NA];
        l.q_min = [-1e12; NA];
        l.q_max = [1e12; NA];
        l.base_speed = 1e12;
        l.base_accel = 1e12;
        l.yaw_rate = 1e12;
        l.yaw_accel = 1e12;
        self.config.ee_speed_cap_m_per_s = 1e12;
        let c = self.step(input);
        self.limits = limits;
        self.config.ee_speed_cap_m_per_s = cap;
        (self.state, self.gains, self.diag) = (state, gains, diag);
        (c.status == StepStatus::ClosedForm).then_some((c.arm_torque_nm, c.qdd))
    }
}

/// How often the extended path gave up, by reason, since the last call.
pub fn cone_set_failures() -> Vec<(&'static str, u32)> {
    crate::cone_set::GiveUp::ALL
        .iter()
        .map(|&why| {
            (
                why.name(),
                crate::cone_set::FAILURES[why as usize]
                    .swap(0, std::sync::atomic::Ordering::Relaxed),
            )
        })
        .collect()
}

impl DenseQp {
    /// The QP's cost `1/2 z^T P z + q^T z` at `z`, and how far `z` is from feasible: the largest
    /// of `|b - A z|` on the equality rows, `-(b - A z)` on the nonnegative rows and
    /// `|s[1..]| - s[0]` on the cones (0 when feasible). An answer's quality independent of the
    /// solver that produced it: of two feasible points, the optimum costs least.
    pub fn cost_and_violation(&self, z: &[f64]) -> (f64, f64) {
        let n = self.n_vars;
        let mut cost = 0.0;
        for r in 0..n {
            let pz: f64 = (0..n).map(|c| self.p[r * n + c] * z[c]).sum();
            cost += 0.5 * z[r] * pz + self.q[r] * z[r];
        }
        let s: Vec<f64> = (0..self.b.len())
            .map(|r| self.b[r] - (0..n).map(|c| self.a[r * n + c] * z[c]).sum::<f64>())
            .collect();
        let mut worst: f64 = 0.0;
        for r in self.equalities.clone() {
            worst = worst.max(s[r].abs());
        }
        for r in self.nonnegative.clone() {
            worst = worst.max(-s[r]);
        }
        for &(r0, rows) in &self.cones {
            let tail = s[r0 + 1..r0 + rows]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt();
            worst = worst.max(tail - s[r0]);
        }
        (cost, worst)
    }
}
