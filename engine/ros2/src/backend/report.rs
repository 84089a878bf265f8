//! What a run on the robot did ([`Report`]): how it ended, the start-up, the cycles and their
//! timing ([`Histogram`]), the commands published, the inputs' counters, the watchdog, the way
//! out, the recording, after the summary both backends print; and the status line of the
//! status topic ([`status_line`]).

use crate::inputs::{Counters, Reject};
use mocaman_runtime::RunSummary;
use mocaman_tree::Status;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Why the run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    /// The tree completed.
    TreeCompleted,
    /// Ctrl-C (the stop flag).
    Interrupted,
    /// `max_duration_s` passed.
    Duration,
}

/// A latency histogram with 1 us bins up to 20 ms (no allocation while recording).
#[derive(Clone, Debug)]
pub struct Histogram {
    bins: Vec<u32>,
    /// Samples above the last bin.
    pub over: u64,
    /// Samples.
    pub count: u64,
    /// Largest sample (us).
    pub max_us: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            bins: vec![0; 20_000],
            over: 0,
            count: 0,
            max_us: 0.0,
        }
    }
}

impl Histogram {
    /// Add a sample (ns).
    pub fn add(&mut self, ns: u64) {
        let us = ns / 1000;
        match self.bins.get_mut(us as usize) {
            Some(b) => *b += 1,
            None => self.over += 1,
        }
        self.count += 1;
        self.max_us = self.max_us.max(ns as f64 * 1e-3);
    }
    /// The `p` quantile (0..1) in us (the bin's upper edge); `None` when empty.
    pub fn quantile_us(&self, p: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let want = ((self.count as f64) * p).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (i, b) in self.bins.iter().enumerate() {
            seen += u64::from(*b);
            if seen >= want {
                return Some(i as f64 + 1.0);
            }
        }
        Some(self.max_us)
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Report {
    /// The task's name.
    pub task: String,
    /// The tree's status at the end, and the failure reason.
    pub status: Status,
    /// See above.
    pub reason: Option<String>,
    /// Why it ended.
    pub ended: Ended,
    /// The robot's time from the first cycle to the last (s).
    pub duration_s: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Timer periods with no cycle (the loop was late by a whole period or more).
    pub missed_cycles: u64,
    /// How late each cycle started against its deadline (trigger `Timer`).
    pub lateness: Histogram,
    /// The compute time of a cycle: from its start to the last command published.
    pub cycle_time: Histogram,
    /// From a wrench arriving (DDS reception) to the torque command of that cycle published.
    pub latency: Histogram,
    /// Commands published: arm torque, base twist, hand; and publications that failed.
    pub published: [u64; 3],
    /// See above.
    pub publish_errors: u64,
    /// Incoming messages accepted and rejected, by topic and reason.
    pub counters: Counters,
    /// QoS mismatches found on the subscriptions.
    pub qos_mismatches: Vec<String>,
    /// Input topics found with two writers.
    pub conflicts: Vec<String>,
    /// How the start-up went: what it waited for, and how long.
    pub startup: String,
    /// Times the watchdog found the control loop silent and stopped the base.
    pub watchdog_stops: u64,
    /// The longest wall time between two control cycles (ms), and when (the robot's time, s).
    pub longest_gap_ms: (f64, f64),
    /// The simulator's summary of the run (phases with their gesture and force, clamp and
    /// supervisor events, active limits, fallbacks; on the robot's clock: from the first cycle).
    pub summary: RunSummary,
    /// The control thread's scheduling (`SCHED_FIFO 80`, or `normal` and why).
    pub scheduling: String,
    /// The way out's release: the cycles it took, the largest torque step between two commands
    /// from the last cycle's command to the final zero (N m), and the rate limit per cycle (N m).
    pub release: (u32, f64, f64),
    /// The bag, and the ticks the recorder could not take (its ring was full).
    pub recording: Option<PathBuf>,
    /// See above.
    pub recording_dropped: u64,
}

impl Report {
    /// The report as text: the summary first (the simulator's text), then the robot's figures.
    pub fn text(&self) -> String {
        let r = self;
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
}

fn quantiles(h: &Histogram) -> String {
    match (h.quantile_us(0.5), h.quantile_us(0.99)) {
        (Some(m), Some(p)) => format!(
            "median {m:.0} us, p99 {p:.0} us, max {:.0} us ({} samples)",
            h.max_us, h.count
        ),
        _ => "no samples".into(),
    }
}

/// The status line: `mode=... node=... tree=... fault=...`, the fault read from the mode (the
/// fault's kind in [`Mode::Fault`], else `-`).
///
/// [`Mode::Fault`]: mocaman_safety::Mode::Fault
pub fn status_line(mode: &mocaman_safety::Mode, node: &str, tree: Status) -> String {
    let fault = match mode {
        mocaman_safety::Mode::Fault(f) => format!("{f:?}"),
        _ => "-".into(),
    };
    format!(
        "mode={mode:?} node={} tree={} fault={fault}",
        if node.is_empty() { "-" } else { node },
        tree.name(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_histogram_gives_quantiles_without_allocating() {
        let mut h = Histogram::default();
        assert_eq!(h.quantile_us(0.5), None);
        for us in 1..=100u64 {
            h.add(us * 1000 - 1);
        }
        h.add(50_000_000);
        assert_eq!(h.count, 101);
        assert_eq!(h.over, 1);
        assert_eq!(h.quantile_us(0.5), Some(51.0));
        assert_eq!(h.quantile_us(0.99), Some(100.0));
        assert_eq!(h.max_us, 50_000.0);
    }

    #[test]
    fn the_status_line_names_mode_node_tree_and_fault() {
        use mocaman_safety::{FaultKind, Mode, Priority};
        assert_eq!(
            status_line(&Mode::Conjoined(Priority::Arm), "carry", Status::Running),
            "mode=Conjoined(Arm) node=carry tree=RUNNING fault=-"
        );
        // The fault is read from the mode: the final status of a faulted run names it too.
        assert_eq!(
            status_line(&Mode::Fault(FaultKind::FtStale), "", Status::Failure),
            "mode=Fault(FtStale) node=- tree=FAILURE fault=FtStale"
        );
    }
}
