//! `mocaman verify FILE...|DIR`: the static checks and the model checker on each task, with a
//! trace for every violated property, replayed in the simulator (`mocaman_simrun::replay`) into
//! a scenario that `mocaman run` reproduces.

use crate::run_cmd::default_scenario;
use crate::tree_cmds::load;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_verify::checks::{self, Severity};
use mocaman_verify::{Model, explore, trace};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The base of a counterexample scenario when the task has none next to it: the worker stands
/// 0.6 m in front of MOCA, no objects.
const DEFAULT_SCENARIO: &str = "Scenario(seed: 1, duration_s: 60.0, human: (path: [(t_s: 0.0, xyz_m: (1.10, 0.25, 0.96), rpy_rad: (3.14159, 0.0, -0.7854))]))";

/// The task files named, with each directory replaced by its `*.ron` task files (not scenarios,
/// scripts or subdirectories such as `subtrees/`).
pub fn task_files(args: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|e| format!("{}: {e}", a.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    p.is_file()
                        && n.ends_with(".ron")
                        && !n.ends_with(".scenario.ron")
                        && !n.ends_with(".script.ron")
                })
                .collect();
            v.sort();
            out.extend(v);
        } else {
            out.push(a.clone());
        }
    }
    if out.is_empty() {
        return Err("no task files found".into());
    }
    Ok(out)
}

/// What `--simulate` asks for.
pub struct Simulate {
    /// Perturbed scenarios per task (0: none).
    pub runs: usize,
    /// The scenario perturbed (default: the task's own).
    pub scenario: Option<PathBuf>,
    /// The perturbations' seed.
    pub seed: u64,
}

/// Replay the counterexample `cex` of the task `task` in the simulator, on a world made from
/// `base`, and write the scenario that reproduces it into `out_dir`; the lines that say so.
fn write_replay(
    task: &Path,
    model: &Model,
    cex: &mocaman_verify::Counterexample,
    base: &mocaman_sim::Scenario,
    out_dir: &Path,
) -> Result<String, String> {
    let name = model.name(cex.property);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let opts = mocaman_runtime::RunOptions::moca(&root);
    let steps = trace::driven(model, cex);
    let r = mocaman_simrun::replay::replay(task, base, &steps, name, &opts).map_err(|e| {
        format!(
            "{}: replaying the counterexample of {name}: {e}",
            task.display()
        )
    })?;
    let stem = task.file_stem().and_then(|s| s.to_str()).unwrap_or("task");
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{stem}.{name}.scenario.ron"));
    let reported: Vec<&str> = r.reported.iter().map(|(p, _)| p.as_str()).collect();
    let verdict = if cex.property.is_reachability() {
        "the run the trace leads to (no monitor decides a reachability property)".to_string()
    } else if reported.contains(&name) {
        format!("the monitor reports `{name}`")
    } else if reported.is_empty() {
        format!("the monitor reports nothing: `{name}` was not reproduced")
    } else if let Some((h, _)) = r.reported.iter().find(|(_, held)| *held) {
        format!(
            "the monitor reports {}, not `{name}`: `{h}` is marked `on_violation: hold` and held the robot before the model's trace got there (the model does not hold)",
            reported.join(", ")
        )
    } else {
        format!(
            "the monitor reports {}, not `{name}`: not reproduced",
            reported.join(", ")
        )
    };
    let unmatched = if r.unmatched.is_empty() {
        String::new()
    } else {
        format!(
            "; the simulator's tree did not reach the model's state before step(s) {}",
            r.unmatched
                .iter()
                .map(|i| (i + 1).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let head = format!(
        "// Counterexample of `{name}` for the tree `{}`: {}.\n// Replayed in the simulator by `mocaman verify` ({verdict}{unmatched}); reproduce with `mocaman run TASK --scenario THIS_FILE`.\n",
        model.spec.name, cex.detail
    );
    let body = ron::ser::to_string_pretty(&r.scenario, ron::ser::PrettyConfig::default())
        .map_err(|e| e.to_string())?;
    std::fs::write(&path, format!("{head}{body}\n"))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(format!(
        "  in the simulator: {verdict}{unmatched}\n  as a scenario: {} (mocaman run {} --scenario {})",
        path.display(),
        task.display(),
        path.display()
    ))
}

/// Verify the tasks; Ok when every property of every task holds.
pub fn verify(
    args: &[PathBuf],
    out_dir: &Path,
    max_states: usize,
    include_dirs: &[PathBuf],
    deny_warnings: bool,
    sim: &Simulate,
) -> Result<String, String> {
    let params = SupervisorParams::new(&SupervisorConfig::default())?;
    let mut text = String::new();
    let mut failed = 0usize;
    for f in task_files(args)? {
        let spec = load(&f, include_dirs)?;
        let findings = checks::run(&spec);
        let _ = writeln!(
            text,
            "{}: tree `{}` ({} nodes)",
            f.display(),
            spec.name,
            spec.nodes.len()
        );
        let static_errors = findings
            .iter()
            .filter(|x| x.severity == Severity::Error || deny_warnings)
            .count();
        for x in &findings {
            let _ = writeln!(text, "  {}", x.render(&spec).replace('\n', "\n  "));
        }
        let model = Model::new(&spec, params.clone())?;
        let report = explore(&model, max_states);
        let _ = writeln!(
            text,
            "  model: {} states, {} transitions, {} steps computed in {:.2} s ({:.0} states/s){}",
            report.states,
            report.transitions,
            report.steps_computed,
            report.seconds,
            report.states as f64 / report.seconds.max(1e-9),
            if report.truncated {
                format!(" -- stopped at --max-states {max_states}: not exhaustive")
            } else {
                String::new()
            }
        );
        for p in model.properties() {
            let verdict = if model.monitored_only(p) {
                "monitored only (reads a signal of a run)"
            } else if report.truncated && p.is_reachability() {
                "not decided (search truncated)"
            } else if report.holds(p) {
                "holds"
            } else {
                "VIOLATED"
            };
            let _ = writeln!(text, "  {:<38} {verdict}", model.name(p));
        }
        let scen_base = mocaman_sim::Scenario::load(&default_scenario(&f))
            .or_else(|_| {
                mocaman_sim::Scenario::parse("(default counterexample scenario)", DEFAULT_SCENARIO)
            })
            .ok();
        for cex in &report.violations {
            let _ = writeln!(
                text,
                "\n  counterexample: {} ({}): {}\n{}",
                model.name(cex.property),
                model.doc(cex.property),
                cex.detail,
                trace::render(&model, cex)
            );
            if let Some(base) = &scen_base {
                let _ = writeln!(text, "{}", write_replay(&f, &model, cex, base, out_dir)?);
            }
        }
        let mut simulated_violations = 0;
        if sim.runs > 0 {
            let scen = sim.scenario.clone().unwrap_or_else(|| default_scenario(&f));
            let (t, n) = crate::simulate_cmd::search(&f, &scen, sim.runs, sim.seed, out_dir)?;
            text.push_str(&t);
            simulated_violations = n;
        }
        if !report.violations.is_empty()
            || static_errors > 0
            || report.truncated
            || simulated_violations > 0
        {
            failed += 1;
        }
        text.push('\n');
    }
    if failed == 0 {
        let _ = write!(text, "verified: every property holds");
        if deny_warnings {
            let _ = write!(text, ", no warnings");
        }
        Ok(text)
    } else {
        Err(format!("{text}{failed} task(s) failed verification"))
    }
}
