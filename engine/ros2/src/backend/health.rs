//! The control loop's health snapshots ([`Health`], one per second of the robot's clock), taken
//! on the control thread without allocating and handed to the diagnostics thread.

use super::report::Report;
use crate::config::Ros2Config;
use crate::diagnostics::{Health, InputHealth};
use crate::link::{INPUT_ROLES, Link};
use mocaman_runtime::software::Measurements;
use mocaman_safety::Mode;
use mocaman_tree::Status;

/// The health's window on the control thread: the cycles since the last snapshot, their compute
/// time summed and the largest; the next snapshot's time (each second of the robot's clock from
/// the first cycle). Plain counters: no allocation.
pub(crate) struct HealthWindow {
    t0_ns: u64,
    pub(crate) next_ns: u64,
    cycles: u64,
    sum_ns: u64,
    max_ns: u64,
    pub(crate) dropped: u64,
}

impl HealthWindow {
    pub(crate) fn new(t0_ns: u64) -> Self {
        Self {
            t0_ns,
            next_ns: t0_ns + 1_000_000_000,
            cycles: 0,
            sum_ns: 0,
            max_ns: 0,
            dropped: 0,
        }
    }

    pub(crate) fn cycle(&mut self, compute_ns: u64) {
        self.cycles += 1;
        self.sum_ns += compute_ns;
        self.max_ns = self.max_ns.max(compute_ns);
    }

    /// The snapshot at cycle `m` (`missed`: the timer's missed periods; `status`: the supervisor's
    /// mode, the tree's status and leaf), the window restarted, the next snapshot a second later.
    pub(crate) fn snapshot(
        &mut self,
        m: &Measurements,
        report: &Report,
        missed: u64,
        link: &Link,
        cfg: &Ros2Config,
        status: (&Mode, Status, Option<u16>),
    ) -> Health {
        let l = &link.latest;
        let s = &cfg.staleness;
        let age = |stamp: Option<u64>, max_s: f64| match stamp {
            Some(t) => {
                let a = m.now_ns.saturating_sub(t);
                (Some(a), a as f64 * 1e-9 > max_s)
            }
            None => (None, true),
        };
        let fresh = [
            age(l.arm.map(|a| a.stamp_ns), s.joint_states_s),
            age(l.base.map(|b| b.stamp_ns), s.odometry_s),
            age(l.wrench.map(|w| w.0), s.wrench_s),
            (None, false),
            (None, false),
            age(l.human_pose.map(|p| p.0), s.human_pose_s),
        ];
        let inputs = std::array::from_fn(|i| InputHealth {
            age_ns: fresh[i].0,
            stale: fresh[i].1,
            ..InputHealth::counted(&link.counters, INPUT_ROLES[i])
        });
        let h = Health {
            now_ns: m.now_ns,
            t_s: m.now_ns.saturating_sub(self.t0_ns) as f64 * 1e-9,
            cycles: report.cycles,
            window_cycles: self.cycles,
            window_cycle_time_sum_ns: self.sum_ns,
            window_cycle_time_max_ns: self.max_ns,
            missed_cycles: missed,
            publish_errors: report.publish_errors,
            recording_dropped: report.recording_dropped,
            health_dropped: self.dropped,
            inputs,
            conflicts: link.conflicts.len() as u32,
            mode: *status.0,
            tree: status.1,
            active_leaf: status.2,
        };
        self.next_ns = m.now_ns + 1_000_000_000;
        self.cycles = 0;
        self.sum_ns = 0;
        self.max_ns = 0;
        h
    }
}
