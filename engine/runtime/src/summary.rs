//! The end-of-run summary: success, each phase (the root's children) with its start, duration and
//! the gesture that started it, the interaction force per phase, clamp events, supervisor
//! interventions, and the limits that were active.

use std::fmt::Write;

/// Mean, standard deviation and peak (largest |value|) of one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisStats {
    /// Samples.
    pub n: u64,
    sum: f64,
    sum_sq: f64,
    /// Largest |value|.
    pub peak: f64,
}

impl AxisStats {
    /// Add a sample.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.peak = self.peak.max(x.abs());
    }
    /// Mean.
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum / self.n as f64
        }
    }
    /// Standard deviation (population).
    pub fn std(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let m = self.mean();
        (self.sum_sq / self.n as f64 - m * m).max(0.0).sqrt()
    }
}

/// One phase: a child of the root.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseSummary {
    /// The child's name.
    pub name: String,
    /// Start (s).
    pub start_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// The last gesture delivered at or before its start, within 1 s.
    pub gesture: Option<String>,
    /// The measured interaction force (FT sensor, compensated, world axes) x, y, z (N).
    pub force: [AxisStats; 3],
    /// The status it ended with.
    pub outcome: String,
}

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// The task's name.
    pub task: String,
    /// The tree's final status (`SUCCESS`, `FAILURE`, or `RUNNING` when the run hit its duration).
    pub status: String,
    /// The reason of a failure.
    pub reason: Option<String>,
    /// Simulated time (s); on the robot, the robot's time.
    pub sim_time_s: f64,
    /// The clock the times are on: empty for the simulator's (`simulated time`), else its name
    /// (`robot time`).
    pub clock: &'static str,
    /// Phases in order.
    pub phases: Vec<PhaseSummary>,
    /// Clamp events: (time s, what).
    pub clamp_events: Vec<(f64, String)>,
    /// Supervisor events and refusals: (time s, what).
    pub supervisor: Vec<(f64, String)>,
    /// Ticks with each limit active: torque, joint, base accel, base speed, EE speed, task relaxed.
    pub limits: [u64; 6],
    /// Controller fallbacks.
    pub fallbacks: u64,
    /// Controller ticks per solver path: closed form, active set, extended active set (cones),
    /// clarabel.
    pub solver_paths: [u64; 4],
    /// The worker's force (ground truth, what the worker feels) while holding an object, per axis.
    pub human_force_holding: [AxisStats; 3],
    /// The clamp was still closed at the end of the run or was opened by the worker, never pulled off.
    pub clamp_held: bool,
    /// While an object is held and conjoined: the magnitude of the worker's force with MOCA-MAN
    /// (ground truth at the clamp) and of the force the worker would need alone to move the object
    /// along the same wrist path (`m (a - g)`), N.
    pub force_with_robot: AxisStats,
    /// See above.
    pub force_alone: AxisStats,
    /// The carry's quality (conjoined with base priority), if the run carried.
    pub carry: Option<crate::carry::CarryMetrics>,
    /// The task's properties the run watched (`mocaman_props`), by name.
    pub properties: Vec<String>,
    /// Those violated, in the set's order.
    pub property_violations: Vec<crate::monitor::Violation>,
}

impl RunSummary {
    /// Why a task that succeeded still failed its run: the properties it violated (`None` when it
    /// violated none).
    pub fn violated(&self) -> Option<String> {
        let names: Vec<&str> = self
            .property_violations
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        (!names.is_empty()).then(|| {
            format!(
                "task `{}` succeeded but violated {}: {}",
                self.task,
                if names.len() == 1 {
                    "a property"
                } else {
                    "properties"
                },
                names.join(", ")
            )
        })
    }

    /// Human-readable text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let why = self
            .reason
            .as_ref()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default();
        let clock = if self.clock.is_empty() {
            "simulated time"
        } else {
            self.clock
        };
        let _ = writeln!(
            s,
            "task `{}`: {}{why} after {:.2} s of {clock}",
            self.task, self.status, self.sim_time_s
        );
        let _ = writeln!(
            s,
            "phases (start, duration, started by; interaction force mean +- std (peak) per axis, N):"
        );
        for p in &self.phases {
            let g = p.gesture.as_deref().unwrap_or("-");
            let f = |a: &AxisStats| format!("{:+.2} +- {:.2} ({:.2})", a.mean(), a.std(), a.peak);
            let _ = writeln!(
                s,
                "  {:<24} {:>7.2} s {:>7.2} s  {:<10} x {}  y {}  z {}  [{}]",
                p.name,
                p.start_s,
                p.duration_s,
                g,
                f(&p.force[0]),
                f(&p.force[1]),
                f(&p.force[2]),
                p.outcome
            );
        }
        let _ = writeln!(
            s,
            "clamp: {}",
            if self.clamp_events.is_empty() {
                "no events".to_string()
            } else {
                self.clamp_events
                    .iter()
                    .map(|(t, e)| format!("{t:.2} s {e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        );
        let _ = writeln!(
            s,
            "supervisor: {}",
            if self.supervisor.is_empty() {
                "no events".to_string()
            } else {
                self.supervisor
                    .iter()
                    .map(|(t, e)| format!("{t:.2} s {e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        );
        let names = [
            "torque",
            "joint",
            "base accel",
            "base speed",
            "EE speed",
            "task relaxed",
        ];
        let lim: Vec<String> = names
            .iter()
            .zip(self.limits)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{k} {n} ticks"))
            .collect();
        let _ = writeln!(
            s,
            "active limits: {}; controller fallbacks: {}",
            if lim.is_empty() {
                "none".into()
            } else {
                lim.join(", ")
            },
            self.fallbacks
        );
        let [cf, active_set, extended, clarabel] = self.solver_paths;
        let _ = writeln!(
            s,
            "controller ticks by solver path: closed form {cf}, active set {active_set}, extended (cones) {extended}, clarabel {clarabel}"
        );
        if !self.properties.is_empty() {
            if self.property_violations.is_empty() {
                let _ = writeln!(
                    s,
                    "properties: {} watched at every step, none violated",
                    self.properties.len()
                );
            } else {
                let _ = writeln!(
                    s,
                    "properties: {} watched at every step, {} VIOLATED:",
                    self.properties.len(),
                    self.property_violations.len()
                );
                for v in &self.property_violations {
                    let _ = writeln!(
                        s,
                        "  {} first at {:.3} s ({} steps{}): {}",
                        v.name,
                        v.first_s,
                        v.count,
                        if v.held { "; the robot was held" } else { "" },
                        v.message
                    );
                }
            }
        }
        let h = &self.human_force_holding;
        if h[2].n > 0 {
            let _ = writeln!(
                s,
                "worker's force while the object is held: z {:+.2} +- {:.2} N (peak {:.2} N); clamp held: {}",
                h[2].mean(),
                h[2].std(),
                h[2].peak,
                self.clamp_held
            );
        }
        if self.force_alone.n > 0 {
            let (w, a) = (self.force_with_robot.mean(), self.force_alone.mean());
            let _ = writeln!(
                s,
                "effort while holding (|force| at the wrist): with MOCA-MAN {w:.2} N (peak {:.2} N), alone {a:.2} N (peak {:.2} N): {:.0} % less",
                self.force_with_robot.peak,
                self.force_alone.peak,
                if a > 0.0 { 100.0 * (1.0 - w / a) } else { 0.0 }
            );
        }
        if let Some(c) = &self.carry {
            let _ = writeln!(
                s,
                "carry (base priority, {:.1} s; sway = peak to peak after a 2 s moving average): base yaw against the EE {:.3} rad, EE in the arm base x {:.3} m y {:.3} m; peak force measured {:.2} N, on the worker {:.2} N; peak moment {:.3} N m",
                c.duration_s,
                c.yaw_sway_rad,
                c.ee_sway_m[0],
                c.ee_sway_m[1],
                c.peak_force_n,
                c.peak_worker_force_n,
                c.peak_moment_nm
            );
        }
        s.trim_end().to_string()
    }
}
