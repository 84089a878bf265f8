//! `mocaman run`: a task end to end in the simulator.

use mocaman_runtime::{RunOptions, SimRun};
use mocaman_sim::Scenario;
use std::path::{Path, PathBuf};

/// The scenario next to a task: `tasks/co_carry.ron` -> `tasks/co_carry.scenario.ron`.
pub fn default_scenario(task: &Path) -> PathBuf {
    let stem = task
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    task.with_file_name(format!("{stem}.scenario.ron"))
}

/// Run and return the summary text.
pub fn run(
    task: &Path,
    scenario: Option<&Path>,
    no_stiffness_raise: bool,
) -> Result<String, String> {
    let scen_path = scenario
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_scenario(task));
    let mut scen = Scenario::load(&scen_path).map_err(|e| e.to_string())?;
    scen.no_stiffness_raise |= no_stiffness_raise;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut run = SimRun::new(task, scen, &RunOptions::moca(&root)).map_err(|e| e.to_string())?;
    let trace = std::env::var("MOCAMAN_TRACE_FROM")
        .ok()
        .and_then(|v| v.parse::<f64>().ok());
    while !run.done() {
        let t = run.step();
        if let Some(t0) = trace {
            let ts = t.now_ns as f64 * 1e-9;
            if ts >= t0 && ts < t0 + 1.0 && t.now_ns % 50_000_000 == 0 {
                eprintln!(
                    "{ts:.2} ee {:.3?} des {:.3?} qd {:.2?} tau {:.1?} {:?} {:?}",
                    t.world_from_ee.trans.as_slice(),
                    t.world_from_ee_desired.trans.as_slice(),
                    &t.qd,
                    t.arm_torque_nm,
                    t.active,
                    t.solve
                );
            }
        }
    }
    Ok(run.summary().text())
}
