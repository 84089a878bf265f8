//! Benchmark: one full control step of the whole-body controller on the 10-DoF MOCA model (model
//! update, dynamics, weighted law, null space, limits, QP when needed), over realistic tick sequences.
//!
//! Sequences (each 4000 ticks, an ideal plant integrating the commanded accelerations):
//! - `no_limit`: a 0.1 m quintic EE motion over 2 s (autonomous preset): no limit binds, the closed
//!   form is the QP's optimum and the solver is skipped;
//! - `qp_no_limit`: the same ticks with the solver forced (the QP's own cost with nothing active);
//! - `active_limits`: a 0.3 m step of the goal (arm priority): torque rate and joint limits bind.
//!
//! Output: one JSON line per sequence with median and p99.9 (ns) over all ticks and over the ticks
//! with an active limit alone, and the count of ticks by status.

#![allow(clippy::needless_range_loop)] // index loops over joint vectors

use mocaman_control::{
    ControlInput, ControllerConfig, Goal, Preset, Reference, StepStatus, WholeBodyController,
};
use mocaman_robot::{Data, RobotConfig};
use mocaman_safety::MotionPermission;
use std::path::PathBuf;
use std::time::Instant;

const READY: [f64; 10] = [
    0.0,
    0.0,
    0.0,
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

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

fn run(name: &str, step_goal: bool, force_qp: bool) -> Result<(), String> {
    run_with(name, step_goal, force_qp, None)
}

fn run_with(
    name: &str,
    step_goal: bool,
    force_qp: bool,
    mut dump: Option<&mut String>,
) -> Result<(), String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg =
        RobotConfig::from_file(&root.join("robots/moca/moca.ron")).map_err(|e| e.to_string())?;
    let model = cfg
        .load_model(&root.join("robots/moca/moca.urdf"))
        .map_err(|e| e.to_string())?;
    let settings = ControllerConfig::from_file(&root.join("robots/moca/controller.ron"))
        .map_err(|e| e.to_string())?;
    let mut data = Data::new(&model);
    let ee = model
        .frame_id(&cfg.frames.end_effector)
        .map_err(|e| e.to_string())?;
    mocaman_robot::forward_kinematics(&model, &mut data, &READY);
    let start = mocaman_robot::update_frame_placement(&model, &mut data, ee);
    let mut c = WholeBodyController::new(model, &cfg, settings, 1e-3).map_err(|e| e.to_string())?;
    c.set_force_qp(force_qp);
    let (mut q, mut qd) = (READY, [0.0; 10]);
    let mut times = Vec::with_capacity(4000);
    let mut limited = Vec::with_capacity(4000);
    let (mut closed, mut qp, mut active_set, mut fallback) = (0, 0, 0, 0);
    let mut as_times: Vec<f64> = Vec::new();
    for k in 0..4000 {
        let t = (k as f64 * 1e-3 / 2.0).min(1.0);
        let mut goal = Goal {
            reference: Reference {
                world_from_ee: start,
                twist: [0.0; 6],
                accel: [0.0; 6],
            },
            preset: if step_goal {
                Preset::ArmPriority
            } else {
                Preset::Autonomous
            },
            weights: None,
            stiffness: None,
            stiffness_z_n_per_m: None,
        };
        if step_goal {
            goal.reference.world_from_ee.trans.x += 0.3;
        } else {
            let s = 10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5);
            let sd = (30.0 * t.powi(2) - 60.0 * t.powi(3) + 30.0 * t.powi(4)) / 2.0;
            goal.reference.world_from_ee.trans.x += 0.1 * s;
            goal.reference.twist[0] = if t < 1.0 { 0.1 * sd } else { 0.0 };
        }
        let input = ControlInput {
            q,
            qd,
            external_wrench: [0.0; 6],
            goal,
            permission: MotionPermission::Free,
        };
        let t0 = Instant::now();
        let cmd = c.step(std::hint::black_box(&input));
        let dt_ns = t0.elapsed().as_nanos() as f64;
        times.push(dt_ns);
        if cmd.active.any() {
            limited.push(dt_ns);
        }
        if let Some(out) = dump.as_deref_mut() {
            export_tick(out, &q, &qd, &c, &cmd.active);
        }
        match cmd.status {
            StepStatus::ClosedForm => closed += 1,
            StepStatus::Qp { .. } => qp += 1,
            StepStatus::ActiveSet { .. } => {
                active_set += 1;
                as_times.push(dt_ns);
            }
            StepStatus::Fallback(_) => fallback += 1,
        }
        // Ideal plant: the base follows its twist, the arm its planned acceleration.
        let (s, co) = q[2].sin_cos();
        let tw = cmd.base_twist;
        let v = [co * tw[0] - s * tw[1], s * tw[0] + co * tw[1], tw[2]];
        qd[..3].copy_from_slice(&v);
        for i in 3..10 {
            qd[i] += 1e-3 * cmd.qdd[i];
        }
        for i in 0..10 {
            q[i] += 1e-3 * qd[i];
        }
    }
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
        let mut out = String::new();
        if let Err(e) = run_with("active_limits_forced", true, true, Some(&mut out)) {
            eprintln!("{e}");
        }
        if let Some(path) = args.get(i + 1)
            && let Err(e) = std::fs::write(path, out)
        {
            eprintln!("{path}: {e}");
        }
        return;
    }
    for (name, step_goal, force) in [
        ("no_limit", false, false),
        ("qp_no_limit", false, true),
        ("active_limits", true, false),
    ] {
        if let Err(e) = run(name, step_goal, force) {
            eprintln!("{name}: {e}");
        }
    }
}
