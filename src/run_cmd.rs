//! `mocaman run`: a task end to end in the simulator, recorded as a rosbag2 (MCAP) bag.

use mocaman_runtime::record::Recorder;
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

/// Run, record, and return the summary text.
pub fn run(
    task: &Path,
    scenario: Option<&Path>,
    out: Option<&Path>,
    no_stiffness_raise: bool,
) -> Result<String, String> {
    let scen_path = scenario
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_scenario(task));
    let mut scen = Scenario::load(&scen_path).map_err(|e| e.to_string())?;
    scen.no_stiffness_raise |= no_stiffness_raise;
    let seed = scen.seed;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut run = SimRun::new(task, scen, &RunOptions::moca(&root)).map_err(|e| e.to_string())?;
    let out_dir = match out {
        Some(o) => o.to_path_buf(),
        None => {
            let stem = task
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let flag = if no_stiffness_raise {
                "-no-stiffness-raise"
            } else {
                ""
            };
            let d = PathBuf::from("out").join(format!("{stem}-seed{seed}{flag}"));
            // The default folder is ours: replace an earlier recording there.
            if d.join("metadata.yaml").exists() {
                std::fs::remove_dir_all(&d)
                    .map_err(|e| format!("cannot replace `{}`: {e}", d.display()))?;
            }
            d
        }
    };
    let mut rec = Recorder::create(&out_dir)?;
    let mut series = mocaman_runtime::plot::Series::default();
    let mut last_phase = None;
    let mut last_gesture: Option<(f64, String)> = None;
    while !run.done() {
        let t = run.step();
        let ts = t.now_ns as f64 * 1e-9;
        if let Some(g) = t.gesture {
            last_gesture = Some((ts, g.name().to_string()));
        }
        if t.phase != last_phase {
            last_phase = t.phase;
            if let Some(p) = t.phase {
                let name = run.spec.nodes[0]
                    .children
                    .get(p)
                    .map(|c| run.spec.node(*c).name.clone())
                    .unwrap_or_default();
                let g = last_gesture
                    .as_ref()
                    .filter(|(tg, _)| ts - tg <= 1.0)
                    .map(|(_, g)| format!(" ({g})"))
                    .unwrap_or_default();
                series.marks.push((ts, format!("{name}{g}")));
            }
        }
        if t.now_ns.is_multiple_of(10_000_000) {
            series.push(&t);
            let mode = format!("{:?}", t.verdict.mode);
            let node = t
                .active_leaf
                .map(|n| run.spec.node(mocaman_tree::NodeId(n)).name.clone())
                .unwrap_or_default();
            rec.record(&t, &mode, &node)?;
        }
    }
    let dir = rec.finish()?;
    let title = format!(
        "{} ({}, seed {seed}{})",
        run.spec.name,
        scen_path.display(),
        if no_stiffness_raise {
            ", no stiffness raise"
        } else {
            ""
        }
    );
    series.write(&dir, &title)?;
    Ok(format!(
        "{}\nrecording: {} (rosbag2, MCAP)",
        run.summary().text(),
        dir.display()
    ))
}
