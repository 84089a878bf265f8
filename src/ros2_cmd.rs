//! `mocaman run TASK --backend ros2`: the task on the robot through ROS 2 (`mocaman-ros2`).

use mocaman_ros2::Ros2Config;
use mocaman_ros2::backend::{BackendOptions, Ended, run};
use mocaman_runtime::RunOptions;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Run on the robot. `Err` when setup fails or the tree does not succeed (the report is printed
/// first).
pub fn run_ros2(
    task: &Path,
    config: Option<&Path>,
    out: Option<&Path>,
    duration_s: Option<f64>,
    no_stiffness_raise: bool,
) -> Result<String, crate::output::Failed> {
    let cfg = match config {
        Some(p) => Ros2Config::load(p).map_err(|e| e.to_string())?,
        None => Ros2Config::default(),
    };
    let domain = cfg
        .domain(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
        .map_err(|e| e.to_string())?;
    if let Some(d) = duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(format!("--duration-s {d}: must be a positive number of seconds").into());
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let stem = task
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let record = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{stem}-ros2")));
    if out.is_none() && record.join("metadata.yaml").exists() {
        std::fs::remove_dir_all(&record)
            .map_err(|e| format!("cannot replace `{}`: {e}", record.display()))?;
    }
    let opts = BackendOptions {
        task: task.to_path_buf(),
        robot: RunOptions::moca(&root),
        config: cfg,
        domain,
        record: Some(record),
        max_duration_s: duration_s,
        no_stiffness_raise,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let report = run(&opts, stop).map_err(|e| e.to_string())?;
    let t = report.text();
    let violated = report.summary.violated();
    if report.status == mocaman_tree::Status::Success {
        let Some(message) = violated else {
            return Ok(t);
        };
        return Err(crate::output::Failed::Error {
            report: Some(t),
            message,
        });
    }
    Err(crate::output::Failed::Error {
        report: Some(t),
        message: match report.ended {
            Ended::Interrupted => {
                "interrupted (Ctrl-C): the robot was left commanded to stop (zero twist, zero torque reached within the rate limit)"
                    .into()
            }
            _ => format!("task `{}` ended {}", report.task, report.status.name()),
        },
    })
}
