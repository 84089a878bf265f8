//! `mocaman run`: a task end to end in the simulator, recorded as a rosbag2 (MCAP) bag.

use mocaman_runtime::RunOptions;
use mocaman_runtime::record::Recorder;
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use std::path::{Path, PathBuf};

/// The scenario next to a task: `tasks/co_carry.ron` -> `tasks/co_carry.scenario.ron`.
pub fn default_scenario(task: &Path) -> PathBuf {
    let stem = task
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    task.with_file_name(format!("{stem}.scenario.ron"))
}

/// Run, record, and return the summary text; a task that does not succeed (it fails, is still
/// running when the scenario ends, or Ctrl-C stops it) is an error (exit 2) after the summary,
/// as on the ROS 2 backend, so that a script or CI job running a task sees its failure.
pub fn run(
    task: &Path,
    scenario: Option<&Path>,
    out: Option<&Path>,
    no_stiffness_raise: bool,
) -> Result<String, crate::output::Failed> {
    let (text, ended) = run_task(task, scenario, out, no_stiffness_raise)?;
    match ended {
        None => Ok(text),
        Some(message) => Err(crate::output::Failed::Error {
            report: Some(text),
            message,
        }),
    }
}

/// The run: the summary text, and why it did not succeed (`None` when the tree succeeded).
fn run_task(
    task: &Path,
    scenario: Option<&Path>,
    out: Option<&Path>,
    no_stiffness_raise: bool,
) -> Result<(String, Option<String>), String> {
    let scen_path = scenario
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_scenario(task));
    let label = scen_path.display().to_string();
    let scen_text =
        mocaman_tree::source::read_text(&scen_path, mocaman_sim::scenario::MAX_SCENARIO_BYTES)
            .map_err(|e| format!("cannot read `{label}`: {e}"))?;
    let mut scen = Scenario::parse(&label, &scen_text).map_err(|e| e.to_string())?;
    scen.no_stiffness_raise |= no_stiffness_raise;
    let seed = scen.seed;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let opts = RunOptions::moca(&root);
    // The start against the robot: the arm's joint limits from its description.
    let (_, model, _) = mocaman_runtime::read_robot(&opts).map_err(|e| e.to_string())?;
    let arm: Vec<(String, f64, f64)> = model
        .joints
        .iter()
        .skip(1 + 3) // the universe, then the base's x, y, yaw
        .map(|j| (j.name.clone(), j.limits.lower, j.limits.upper))
        .collect();
    scen.check_robot(&label, &scen_text, &arm)
        .map_err(|e| e.to_string())?;
    let mut run = SimRun::new(task, scen, &opts).map_err(|e| e.to_string())?;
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
    let mut rec = Recorder::create(&out_dir).map_err(|e| e.to_string())?;
    // What replay needs: the task, the scenario as run, the flags.
    std::fs::write(out_dir.join("scenario.ron"), &scen_text)
        .map_err(|e| format!("cannot write the run's scenario: {e}"))?;
    let task_abs = std::fs::canonicalize(task).unwrap_or_else(|_| task.to_path_buf());
    let run_ron = format!(
        "// What `mocaman replay` re-runs: written by `mocaman run`.\nRunInputs(task: {:?}, no_stiffness_raise: {no_stiffness_raise}, version: {:?})\n",
        task_abs.display().to_string(),
        env!("CARGO_PKG_VERSION")
    );
    std::fs::write(out_dir.join("run.ron"), run_ron)
        .map_err(|e| format!("cannot write run.ron: {e}"))?;
    // A progress bar in simulated seconds (indicatif draws nothing when stderr is not a terminal).
    let duration_s = run.world.scenario.duration_s;
    let bar = indicatif::ProgressBar::new((duration_s * 10.0) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} simulating {msg} [{bar:40}] {pos}/{len} (0.1 s of robot time)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(run.spec().name.clone());
    // Ctrl-C ends the loop; the recording and the plots are then closed as for a normal end.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    let mut series = mocaman_simrun::plot::Series::default();
    let mut last_phase = None;
    let mut last_gesture: Option<(f64, String)> = None;
    while !run.done() && !stop.load(std::sync::atomic::Ordering::SeqCst) {
        let t = run.step();
        let ts = t.now_ns as f64 * 1e-9;
        if let Some(g) = t.gesture {
            last_gesture = Some((ts, g.name().to_string()));
        }
        if t.phase != last_phase {
            last_phase = t.phase;
            if let Some(p) = t.phase {
                let name = run.spec().nodes[0]
                    .children
                    .get(p)
                    .map(|c| run.spec().node(*c).name.clone())
                    .unwrap_or_default();
                let g = last_gesture
                    .as_ref()
                    .filter(|(tg, _)| ts - tg <= 1.0)
                    .map(|(_, g)| format!(" ({g})"))
                    .unwrap_or_default();
                series.marks.push((ts, format!("{name}{g}")));
            }
        }
        // A property violated for the first time at this step: on `/mocaman/properties`.
        for v in run.monitor.first_violated_at(t.now_ns) {
            rec.property_violation(
                t.now_ns,
                &format!("{} at {:.3} s: {}", v.name, v.first_s, v.message),
            )
            .map_err(|e| e.to_string())?;
        }
        if t.now_ns.is_multiple_of(100_000_000) {
            bar.set_position(t.now_ns / 100_000_000);
        }
        if t.now_ns.is_multiple_of(10_000_000) {
            series.push(&t);
            let mode = format!("{:?}", t.verdict.mode);
            let node = t
                .active_leaf
                .map(|n| run.spec().node(mocaman_tree::NodeId(n)).name.clone())
                .unwrap_or_default();
            rec.record(&t, &mode, &node).map_err(|e| e.to_string())?;
        }
    }
    bar.finish_and_clear();
    let dir = rec.finish().map_err(|e| e.to_string())?;
    let title = format!(
        "{} ({}, seed {seed}{})",
        run.spec().name,
        scen_path.display(),
        if no_stiffness_raise {
            ", no stiffness raise"
        } else {
            ""
        }
    );
    series.write(&dir, &title).map_err(|e| e.to_string())?;
    let stopped = stop.load(std::sync::atomic::Ordering::SeqCst);
    let interrupted = if stopped {
        "\ninterrupted (Ctrl-C): the run, the recording and the plots end there"
    } else {
        ""
    };
    let summary = run.summary();
    let ended = if stopped {
        Some("interrupted (Ctrl-C) before the task completed".to_string())
    } else if summary.status != "SUCCESS" {
        Some(match summary.status.as_str() {
            "RUNNING" => format!(
                "task `{}` was still running when the scenario ended ({} s)",
                summary.task, duration_s
            ),
            other => format!("task `{}` ended {other}", summary.task),
        })
    } else {
        summary.violated()
    };
    Ok((
        format!(
            "{}{interrupted}\nrecording: {} (rosbag2, MCAP)",
            summary.text(),
            dir.display()
        ),
        ended,
    ))
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RunInputs {
    task: String,
    no_stiffness_raise: bool,
    version: String,
}

/// `mocaman replay DIR`: re-run a recording's inputs (its task, its copy of the scenario, its
/// flags) through the same code into `DIR/replay/`, and compare the new recording with the old one
/// byte for byte.
pub fn replay(dir: &Path) -> Result<String, String> {
    let inputs_path = dir.join("run.ron");
    let text = std::fs::read_to_string(&inputs_path).map_err(|e| {
        format!(
            "`{}`: {e} (is `{}` a `mocaman run` folder?)",
            inputs_path.display(),
            dir.display()
        )
    })?;
    let inputs: RunInputs =
        ron::from_str(&text).map_err(|e| crate::tree_cmds::ron_error(&inputs_path, &e))?;
    let original = find_mcap(dir)?;
    let out = dir.join("replay");
    if out.exists() {
        std::fs::remove_dir_all(&out)
            .map_err(|e| format!("cannot clear `{}`: {e}", out.display()))?;
    }
    // A recording of a run that failed replays too: the comparison is what counts here.
    let (summary, _) = run_task(
        Path::new(&inputs.task),
        Some(&dir.join("scenario.ron")),
        Some(&out),
        inputs.no_stiffness_raise,
    )?;
    let replayed = find_mcap(&out)?;
    let (a, b) = (read_all(&original)?, read_all(&replayed)?);
    let version = if inputs.version == env!("CARGO_PKG_VERSION") {
        String::new()
    } else {
        format!(
            " (recorded by mocaman {}, replayed by {})",
            inputs.version,
            env!("CARGO_PKG_VERSION")
        )
    };
    if a == b {
        Ok(format!(
            "{summary}\nreplay: identical to the recording ({} bytes){version}",
            a.len()
        ))
    } else {
        let at = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x != y)
            .unwrap_or(a.len().min(b.len()));
        Err(format!(
            "replay differs from the recording at byte {at} of the concatenated MCAP files ({} vs {} bytes in {} and {} files){version}",
            a.len(),
            b.len(),
            original.len(),
            replayed.len()
        ))
    }
}

/// The bag's MCAP files in split order (`NAME_0.mcap`, `NAME_1.mcap`, ...).
fn find_mcap(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("`{}`: {e}", dir.display()))?;
    let mut files: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .map(|p| {
            let index = p
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.rsplit('_').next())
                .and_then(|n| n.parse().ok())
                .unwrap_or(u64::MAX);
            (index, p)
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("no MCAP file in `{}`", dir.display()));
    }
    Ok(files.into_iter().map(|(_, p)| p).collect())
}

fn read_all(files: &[PathBuf]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    for f in files {
        out.extend(std::fs::read(f).map_err(|e| format!("`{}`: {e}", f.display()))?);
    }
    Ok(out)
}
