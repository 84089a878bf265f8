//! Benchmark: one full control step of the whole-body controller on the 10-DoF MOCA model (model
//! update, dynamics, weighted law, null space, limits, QP when needed), over realistic tick sequences.
//!
//! Sequences (benches/control_step/sequences.rs; each 4000 ticks on the plant robots/moca/moca.ron
//! describes: the base's velocity lags its command by `velocity_lag_s`, as in the simulator, and
//! the arm integrates the commanded accelerations; tests/control_step_sequences.rs pins the ticks
//! per solver path of each):
//! - `no_limit`: a 0.1 m quintic EE motion over 2 s (autonomous preset): no limit binds, the closed
//!   form is the QP's optimum and the solver is skipped;
//! - `qp_no_limit`: the same ticks with the solver forced (the QP's own cost with nothing active);
//! - `active_limits`: a 0.3 m step of the goal (arm priority): torque rate and joint limits bind.
//!
//! Output: one JSON line per sequence with median and p99.9 (ns) over all ticks and over the ticks
//! with an active limit alone, and the count of ticks by status.

#![allow(clippy::needless_range_loop)] // index loops over joint vectors

#[path = "control_step/sequences.rs"]
mod sequences;

use mocaman_control::{StepStatus, WholeBodyController};
use sequences::{Counts, Sequence};
use std::time::Instant;

/// Rows of our QP converted for a QP-only solver: equalities `A_eq z = b_eq` and `C z <= u`; the
/// second-order cones `|y| <= r` become `|y_i| <= r / sqrt(k)` (k components), linear in z.
fn export_tick(
    out: &mut String,
    q: &[f64; 10],
    qd: &[f64; 10],
    c: &WholeBodyController,
    active: &mocaman_control::ActiveLimits,
) {
    use std::fmt::Write;
    let qp = c.qp_dense();
    let n_vars = qp.n_vars;
    let (p, g, a, b) = (qp.p, qp.q, qp.a, qp.b);
    let row = |r: usize| &a[r * n_vars..(r + 1) * n_vars];
    let mut c_rows: Vec<(Vec<f64>, f64)> =
        qp.nonnegative.map(|r| (row(r).to_vec(), b[r])).collect();
    for (start, rows) in qp.cones {
        let k = rows - 1;
        let s = (k as f64).sqrt();
        let (a0, b0) = (row(start), b[start]);
        for i in 1..=k {
            let (ai, bi) = (row(start + i), b[start + i]);
            // b_i - a_i z <= (b0 - a0 z)/s  and  -(b_i - a_i z) <= (b0 - a0 z)/s.
            c_rows.push((
                (0..n_vars).map(|j| -ai[j] + a0[j] / s).collect(),
                b0 / s - bi,
            ));
            c_rows.push((
                (0..n_vars).map(|j| ai[j] + a0[j] / s).collect(),
                b0 / s + bi,
            ));
        }
    }
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.17e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(out, "tick {} {}", join(q), join(qd));
    let _ = writeln!(out, "H {}", join(&p));
    let _ = writeln!(out, "g {}", join(&g));
    let _ = writeln!(out, "A {}", join(&a[..qp.equalities.end * n_vars]));
    let _ = writeln!(out, "b {}", join(&b[..qp.equalities.end]));
    let cm: Vec<f64> = c_rows.iter().flat_map(|(r, _)| r.iter().copied()).collect();
    let cu: Vec<f64> = c_rows.iter().map(|(_, u)| *u).collect();
    let _ = writeln!(out, "C {} {}", c_rows.len(), join(&cm));
    let _ = writeln!(out, "u {}", join(&cu));
    // Our solution, and whether a cone binds (the polytope differs from the cone only then).
    let cone = u8::from(active.base_speed || active.ee_speed || active.base_accel);
    let _ = writeln!(out, "x {cone} {}", join(c.qp_solution()));
}

/// What one sequence's ticks measured.
#[derive(Default)]
struct Stats {
    times: Vec<f64>,
    limited: Vec<f64>,
    active_set: Vec<f64>,
    extended: Vec<f64>,
    /// On the fast paths' ticks: the largest relative excess of their QP cost over the
    /// reference's (0: never above it), and their largest infeasibility.
    worst_cost_gap: f64,
    /// See above.
    worst_violation: f64,
    /// The linear solves of each extended-path tick.
    extended_solves: Vec<f64>,
    /// Clarabel alone (the solve, not the step) on the same data as each limited tick.
    clarabel: Vec<f64>,
    /// On the ticks the fast paths answered: the largest relative difference of x from the
    /// reference (clarabel at 1e-12), and the ticks whose active limits differ from its.
    worst_diff: f64,
    active_differ: usize,
    /// Of those ticks: how many differ from the reference by more than clarabel's accuracy
    /// (1e-5 relative), how many of these the fast answer dominates (its cost and its
    /// infeasibility no larger: the reference is the less accurate one there), and the largest
    /// difference on the ticks it does not dominate.
    differ_1e5: usize,
    /// See above.
    differ_1e5_ours_better: usize,
    /// See above.
    worst_diff_not_dominated: f64,
    /// The largest relative cost excess over the reference on the ticks differing by more than
    /// 1e-5 (how flat the QP is where the answers differ).
    worst_cost_gap_over_1e5: f64,
    /// Ticks clarabel (as the controller runs it) did not solve.
    clarabel_failed: usize,
    /// On the ticks clarabel answered: the largest relative difference from the reference.
    clarabel_diff: f64,
    counts: Counts,
    /// Ticks on which each limit was active: torque, joint, base acceleration, base speed, EE
    /// speed, task relaxed.
    limits: [usize; 6],
}

impl Stats {
    fn tick(
        &mut self,
        c: &mut WholeBodyController,
        cmd: &mocaman_control::Command,
        ns: f64,
        reference: bool,
    ) {
        self.times.push(ns);
        self.counts.add(&cmd.status);
        let a = cmd.active;
        for (i, on) in a.flags().into_iter().enumerate() {
            self.limits[i] += usize::from(on);
        }
        match cmd.status {
            StepStatus::ActiveSet { .. } => self.active_set.push(ns),
            StepStatus::Extended { solves } => {
                self.extended.push(ns);
                self.extended_solves.push(f64::from(solves));
            }
            _ => {}
        }
        if !a.any() {
            return;
        }
        self.limited.push(ns);
        if !reference || matches!(cmd.status, StepStatus::ClosedForm | StepStatus::Fallback(_)) {
            return;
        }
        // Clarabel as the controller runs it, timed on the same data; then the reference (tight
        // tolerances) for the answer.
        let t0 = Instant::now();
        let solved = c.clarabel_again();
        self.clarabel.push(t0.elapsed().as_nanos() as f64);
        self.clarabel_failed += usize::from(!solved);
        let fast = matches!(
            cmd.status,
            StepStatus::ActiveSet { .. } | StepStatus::Extended { .. }
        );
        match c.reference_solve() {
            Some(mocaman_control::ReferenceAnswer {
                x,
                active,
                cost,
                own_cost,
                own_violation,
                violation,
                ..
            }) => {
                let d = (0..10)
                    .map(|i| (x[i] - cmd.qdd[i]).abs() / x[i].abs().max(1.0))
                    .fold(0.0, f64::max);
                if fast {
                    self.worst_diff = self.worst_diff.max(d);
                    let dominates = own_cost <= cost && own_violation <= violation.max(1e-9);
                    let gap = (own_cost - cost) / cost.abs().max(1.0);
                    if d > 1e-5 {
                        self.worst_cost_gap_over_1e5 = self.worst_cost_gap_over_1e5.max(gap);
                        self.differ_1e5 += 1;
                        self.differ_1e5_ours_better += usize::from(dominates);
                    }
                    if !dominates {
                        self.worst_diff_not_dominated = self.worst_diff_not_dominated.max(d);
                    }
                    self.worst_cost_gap = self.worst_cost_gap.max(gap);
                    self.worst_violation = self.worst_violation.max(own_violation);
                    self.active_differ += usize::from(active != cmd.active);
                } else {
                    self.clarabel_diff = self.clarabel_diff.max(d);
                }
            }
            None if fast => self.worst_diff = f64::INFINITY,
            None => self.clarabel_diff = f64::INFINITY,
        }
    }

    fn print(mut self, name: &str) {
        let stats = |v: &mut Vec<f64>| -> (f64, f64, f64) {
            if v.is_empty() {
                return (0.0, 0.0, 0.0);
            }
            v.sort_by(f64::total_cmp);
            let n = v.len();
            (v[n / 2], v[(n * 999 / 1000).min(n - 1)], v[n - 1])
        };
        let (median, p999, _) = stats(&mut self.times);
        let (lm, lp, lmax) = stats(&mut self.limited);
        let (am, ap, _) = stats(&mut self.active_set);
        let (em, ep, emax) = stats(&mut self.extended);
        let (sm, sp, smax) = stats(&mut self.extended_solves);
        let (cm, cp, cmax) = stats(&mut self.clarabel);
        let Counts {
            closed_form,
            active_set,
            extended,
            qp,
            fallback,
        } = self.counts;
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        println!(
            "{{\"sequence\": \"{name}\", \"ticks\": {}, \"median_ns\": {median:.0}, \"p99_9_ns\": {p999:.0}, \"closed_form\": {closed_form}, \"active_set\": {active_set}, \"extended\": {extended}, \"qp\": {qp}, \"fallback\": {fallback}, \"limits_torque_joint_baseacc_basespeed_ee_relaxed\": {:?}, \"limited_ticks\": {}, \"limited_median_ns\": {lm:.0}, \"limited_p99_9_ns\": {lp:.0}, \"limited_max_ns\": {lmax:.0}, \"active_set_median_ns\": {am:.0}, \"active_set_p99_9_ns\": {ap:.0}, \"extended_median_ns\": {em:.0}, \"extended_p99_9_ns\": {ep:.0}, \"extended_max_ns\": {emax:.0}, \"extended_solves_median_p99_9_max\": [{sm}, {sp}, {smax}], \"clarabel_same_ticks\": {}, \"clarabel_median_ns\": {cm:.0}, \"clarabel_p99_9_ns\": {cp:.0}, \"clarabel_max_ns\": {cmax:.0}, \"ratio_limited_step_over_clarabel_solve_median\": {:.3}, \"ratio_p99_9\": {:.3}, \"ratio_max\": {:.3}, \"worst_rel_diff_vs_clarabel\": {:e}, \"active_limits_differ\": {}, \"ticks_over_1e-5_and_of_them_ours_dominates\": [{}, {}], \"worst_rel_diff_not_dominated\": {:e}, \"worst_cost_gap_where_over_1e-5\": {:e}, \"worst_cost_gap_vs_reference\": {:e}, \"worst_violation\": {:e}, \"clarabel_failed\": {}, \"clarabel_ticks_rel_diff_vs_reference\": {:e}, \"extended_gave_up_by_reason\": {:?}}}",
            self.times.len(),
            self.limits,
            self.limited.len(),
            self.clarabel.len(),
            ratio(lm, cm),
            ratio(lp, cp),
            ratio(lmax, cmax),
            self.worst_diff,
            self.active_differ,
            self.differ_1e5,
            self.differ_1e5_ours_better,
            self.worst_diff_not_dominated,
            self.worst_cost_gap_over_1e5,
            self.worst_cost_gap,
            self.worst_violation,
            self.clarabel_failed,
            self.clarabel_diff,
            mocaman_control::cone_set_failures()
                .iter()
                .map(|(why, n)| format!("{why}: {n}"))
                .collect::<Vec<_>>(),
        );
    }
}

fn run(seq: &Sequence, mut dump: Option<&mut String>) -> Result<(), String> {
    let mut stats = Stats::default();
    // The step's time, from the timed closure to the recording one.
    let last_ns = std::cell::Cell::new(0.0);
    let reference = !seq.force_qp && dump.is_none();
    sequences::run(
        seq,
        None,
        |c, input| {
            let t0 = Instant::now();
            let cmd = c.step(std::hint::black_box(input));
            last_ns.set(t0.elapsed().as_nanos() as f64);
            cmd
        },
        |_, plant, c, cmd| {
            if let Some(out) = dump.as_deref_mut() {
                export_tick(out, &plant.q, &plant.qd, c, &cmd.active);
            }
            stats.tick(c, cmd, last_ns.get(), reference);
        },
    )?;
    stats.print(seq.name);
    Ok(())
}

/// A shipped task's simulated run replayed: its controller's inputs recorded, then fed to a fresh
/// controller and timed; every command must equal the run's (the replay is the run).
fn replay(task: &str) -> Result<(), String> {
    let ticks = sequences::recorded(task)?;
    let mut c = sequences::controller()?;
    let mut stats = Stats::default();
    let mut differ = 0usize;
    for (input, recorded) in &ticks {
        let t0 = Instant::now();
        let cmd = c.step(std::hint::black_box(input));
        let ns = t0.elapsed().as_nanos() as f64;
        differ += usize::from(
            cmd.arm_torque_nm != recorded.arm_torque_nm || cmd.base_twist != recorded.base_twist,
        );
        stats.tick(&mut c, &cmd, ns, true);
    }
    if differ > 0 {
        eprintln!("{task}: the replay's command differs from the run's on {differ} ticks");
    }
    stats.print(&format!("recorded_{task}"));
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--dump") {
        // Export the active-limits sequence's QPs (solver forced on every tick) for the C++ reference.
        let seq = Sequence {
            name: "active_limits_forced",
            kind: sequences::Kind::Step,
            force_qp: true,
        };
        let mut out = String::new();
        if let Err(e) = run(&seq, Some(&mut out)) {
            eprintln!("{e}");
        }
        if let Some(path) = args.get(i + 1)
            && let Err(e) = std::fs::write(path, out)
        {
            eprintln!("{path}: {e}");
        }
        return;
    }
    // `cargo bench --bench control_step -- NAME...`: only the sequences named.
    let only: Vec<&String> = args
        .iter()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| name.contains(o.as_str()));
    for seq in &sequences::SEQUENCES {
        if wanted(seq.name)
            && let Err(e) = run(seq, None)
        {
            eprintln!("{}: {e}", seq.name);
        }
    }
    for task in sequences::RECORDED_TASKS {
        if wanted(&format!("recorded_{task}"))
            && let Err(e) = replay(task)
        {
            eprintln!("recorded_{task}: {e}");
        }
    }
}
