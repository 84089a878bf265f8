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

fn run(seq: &Sequence, mut dump: Option<&mut String>) -> Result<(), String> {
    let mut times = Vec::with_capacity(sequences::TICKS);
    let mut limited = Vec::with_capacity(sequences::TICKS);
    let mut as_times: Vec<f64> = Vec::new();
    // The step's time, from the timed closure to the recording one.
    let last_ns = std::cell::Cell::new(0.0);
    let counts = sequences::run(
        seq,
        None,
        |c, input| {
            let t0 = Instant::now();
            let cmd = c.step(std::hint::black_box(input));
            last_ns.set(t0.elapsed().as_nanos() as f64);
            cmd
        },
        |_, plant, c, cmd| {
            let last_ns = last_ns.get();
            times.push(last_ns);
            if cmd.active.any() {
                limited.push(last_ns);
            }
            if matches!(cmd.status, StepStatus::ActiveSet { .. }) {
                as_times.push(last_ns);
            }
            if let Some(out) = dump.as_deref_mut() {
                export_tick(out, &plant.q, &plant.qd, c, &cmd.active);
            }
        },
    )?;
    let stats = |v: &mut Vec<f64>| -> (f64, f64) {
        if v.is_empty() {
            return (0.0, 0.0);
        }
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[(v.len() * 999 / 1000).min(v.len() - 1)])
    };
    let (median, p999) = stats(&mut times);
    let (lim_median, lim_p999) = stats(&mut limited);
    let (as_median, as_p999) = stats(&mut as_times);
    let name = seq.name;
    let Counts {
        closed_form: closed,
        active_set,
        qp,
        fallback,
    } = counts;
    println!(
        "{{\"sequence\": \"{name}\", \"ticks\": {}, \"median_ns\": {median:.0}, \"p99_9_ns\": {p999:.0}, \"closed_form\": {closed}, \"qp\": {qp}, \"active_set\": {active_set}, \"fallback\": {fallback}, \"limited_ticks\": {}, \"limited_median_ns\": {lim_median:.0}, \"limited_p99_9_ns\": {lim_p999:.0}, \"active_set_median_ns\": {as_median:.0}, \"active_set_p99_9_ns\": {as_p999:.0}}}",
        times.len(),
        limited.len()
    );
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--dump") {
        // Export the active-limits sequence's QPs (solver forced on every tick) for the C++ reference.
        let seq = Sequence {
            name: "active_limits_forced",
            step_goal: true,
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
    for seq in &sequences::SEQUENCES {
        if let Err(e) = run(seq, None) {
            eprintln!("{}: {e}", seq.name);
        }
    }
}
