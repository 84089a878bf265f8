//! `mocaman run TASK --backend ros2`: the task on the robot through ROS 2 (`mocaman-ros2`).

use mocaman_ros2::backend::{BackendOptions, Ended, Histogram, Report, run};
use mocaman_ros2::{Reject, Ros2Config};
use mocaman_runtime::RunOptions;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn quantiles(h: &Histogram) -> String {
    match (h.quantile_us(0.5), h.quantile_us(0.99)) {
        (Some(m), Some(p)) => format!(
            "median {m:.0} us, p99 {p:.0} us, max {:.0} us ({} samples)",
            h.max_us, h.count
        ),
        _ => "no samples".into(),
    }
}

/// The report as text.
pub fn text(r: &Report) -> String {
    let mut s = String::new();
    // The simulator's summary first (the same text), then the robot's own figures.
    s.push_str(r.summary.text().trim_end());
    s.push('\n');
    let _ = writeln!(
        s,
        "on the robot (ROS 2): {}",
        match r.ended {
            Ended::TreeCompleted => "the tree completed",
            Ended::Interrupted => "interrupted: Ctrl-C",
            Ended::Duration => "--duration-s reached",
        }
    );
    let _ = writeln!(s, "start-up: {}", r.startup);
    let _ = writeln!(
        s,
        "control ({}): {} cycles, {} missed; cycle time {}",
        r.scheduling,
        r.cycles,
        r.missed_cycles,
        quantiles(&r.cycle_time)
    );
    if r.lateness.count > 0 {
        let _ = writeln!(s, "start lateness: {}", quantiles(&r.lateness));
    }
    let _ = writeln!(
        s,
        "latency, wrench received to torque published: {}",
        quantiles(&r.latency)
    );
    let _ = writeln!(
        s,
        "published: {} torque, {} twist, {} hand; {} publish errors; watchdog stops: {} (longest silence between cycles {:.1} ms, at {:.3} s)",
        r.published[0],
        r.published[1],
        r.published[2],
        r.publish_errors,
        r.watchdog_stops,
        r.longest_gap_ms.0,
        r.longest_gap_ms.1
    );
    for (topic, c) in &r.counters.topics {
        let rejected: Vec<String> = Reject::ALL
            .iter()
            .filter_map(|k| c.rejected.get(k).map(|n| format!("{k:?} {n}")))
            .collect();
        let _ = writeln!(
            s,
            "  {topic}: {} accepted{}{}",
            c.accepted,
            if rejected.is_empty() {
                String::new()
            } else {
                format!(", rejected {}", rejected.join(", "))
            },
            if c.lost > 0 {
                format!(", lost {} (sequence gaps)", c.lost)
            } else {
                String::new()
            }
        );
    }
    for m in &r.qos_mismatches {
        let _ = writeln!(s, "QoS mismatch: {m}");
    }
    for m in &r.conflicts {
        let _ = writeln!(s, "two writers: {m}");
    }
    let _ = writeln!(
        s,
        "way out: zero twist, the arm's torque ramped to zero in {} cycles, largest step {:.3} N m (limit {:.3} N m per cycle)",
        r.release.0, r.release.1, r.release.2
    );
    if let Some(d) = &r.recording {
        let _ = write!(
            s,
            "recording: {} (rosbag2, MCAP; {} ticks dropped)",
            d.display(),
            r.recording_dropped
        );
    }
    s.trim_end().to_string()
}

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
    let domain = cfg.domain(std::env::var("ROS_DOMAIN_ID").ok().as_deref())?;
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
    let report = run(&opts, stop)?;
    let t = text(&report);
    if report.status == mocaman_tree::Status::Success {
        return Ok(t);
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
