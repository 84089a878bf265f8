//! What a run's summary counts of the robot's software, cycle by cycle, whatever the world: the
//! supervisor's events and refusals, the tares, the clamp switch, the phases with the gesture that
//! started each and the interaction force in it, the active limits and the controller's
//! fallbacks. The simulator (`mocaman-simrun`) and the ROS 2 backend both feed it, so their
//! summaries are the same; the simulator adds its ground truth (the worker's force, a clamp
//! pulled off, the carry's metrics).

use crate::software::{Acted, Sensed, TareOutcome};
use crate::summary::{AxisStats, PhaseSummary, RunSummary};
use mocaman_control::StepStatus;
use mocaman_tree::Status;

/// The run's statistics so far.
#[derive(Clone, Debug)]
pub struct RunTracker {
    summary: RunSummary,
    phase_open: Option<(usize, f64)>,
    last_gesture: Option<(f64, String)>,
    last_refused: Option<mocaman_safety::Refusal>,
    last_switch: bool,
    tare_refused: bool,
}

impl RunTracker {
    /// For task `task` (its summary `RUNNING`, the clamp held).
    pub fn new(task: String) -> Self {
        Self {
            summary: RunSummary {
                task,
                status: "RUNNING".into(),
                clamp_held: true,
                ..RunSummary::default()
            },
            phase_open: None,
            last_gesture: None,
            last_refused: None,
            last_switch: false,
            tare_refused: false,
        }
    }

    /// What the control loop sensed at `t_s`: the gesture events, the tares, the supervisor's
    /// events and refusals.
    pub fn sensed(&mut self, t_s: f64, sensed: &Sensed) {
        if let Some(g) = sensed.gesture_event {
            self.last_gesture = Some((t_s, g.name().to_string()));
        }
        let sup = &mut self.summary.supervisor;
        match sensed.tare {
            Some(TareOutcome::Refused { force_n, moment_nm }) if !self.tare_refused => {
                self.tare_refused = true;
                sup.push((
                    t_s,
                    format!("tare refused ({force_n:.1} N, {moment_nm:.2} N m from the start-up bias: the worker pulls; conjoined mode waits)"),
                ));
            }
            Some(TareOutcome::Taken { force_n, .. }) => {
                self.tare_refused = false;
                sup.push((t_s, format!("tare ({force_n:.2} N from the start-up bias)")));
            }
            _ => {}
        }
        let v = sensed.verdict;
        if let Some(e) = v.event {
            sup.push((t_s, format!("{e:?}")));
        }
        if let Some(r) = v.refused
            && self.last_refused != Some(r)
        {
            sup.push((t_s, format!("refused {r:?}")));
        }
        self.last_refused = v.refused;
    }

    /// The clamp's switch as the sensors report it at `t_s`; its changes are clamp events, unless
    /// `pulled_off` (the simulator reports that instead).
    pub fn switch(&mut self, t_s: f64, closed: bool, pulled_off: bool) {
        if closed != self.last_switch {
            self.last_switch = closed;
            if !pulled_off {
                self.summary.clamp_events.push((
                    t_s,
                    if closed {
                        "closed".into()
                    } else {
                        "opened".into()
                    },
                ));
            }
        }
    }

    /// What the controller commanded: the limits active, a fallback.
    pub fn acted(&mut self, acted: &Acted) {
        let a = acted.command.active;
        for (i, on) in a.flags().into_iter().enumerate() {
            self.summary.limits[i] += u64::from(on);
        }
        let path = match acted.command.status {
            StepStatus::ClosedForm => Some(0),
            StepStatus::ActiveSet { .. } => Some(1),
            StepStatus::Extended { .. } => Some(2),
            StepStatus::Qp { .. } => Some(3),
            StepStatus::Fallback(_) => {
                self.summary.fallbacks += 1;
                None
            }
        };
        if let Some(i) = path {
            self.summary.solver_paths[i] += 1;
        }
    }

    /// The phase running at `t_s` (the root child, if any) and the interaction force measured
    /// (world axes, N). `name_of` names a root child, `outcome_of` gives its status now.
    pub fn phase(
        &mut self,
        t_s: f64,
        phase: Option<usize>,
        force_world_n: &[f64; 3],
        name_of: impl Fn(usize) -> Option<String>,
        outcome_of: impl Fn(usize) -> Option<Status>,
    ) {
        let open = self.phase_open.map(|p| p.0);
        if open != phase {
            if let Some((i, _)) = self.phase_open {
                let outcome = outcome_of(i).map(Status::name).unwrap_or("?");
                if let Some(p) = self.summary.phases.last_mut() {
                    p.outcome = if outcome == "RUNNING" || outcome == "IDLE" {
                        "SUCCESS".into()
                    } else {
                        outcome.into()
                    };
                }
            }
            if let Some(i) = phase {
                let gesture = self
                    .last_gesture
                    .as_ref()
                    .filter(|(t, _)| t_s - t <= 1.0)
                    .map(|(_, g)| g.clone());
                self.summary.phases.push(PhaseSummary {
                    name: name_of(i).unwrap_or_default(),
                    start_s: t_s,
                    duration_s: 0.0,
                    gesture,
                    force: [AxisStats::default(); 3],
                    outcome: "RUNNING".into(),
                });
            }
            self.phase_open = phase.map(|i| (i, t_s));
        }
        if let (Some(_), Some(p)) = (phase, self.summary.phases.last_mut()) {
            p.duration_s = t_s - p.start_s;
            for i in 0..3 {
                p.force[i].add(force_world_n[i]);
            }
        }
    }

    /// The summary so far, for the world's own additions (the simulator's ground truth).
    pub fn summary_mut(&mut self) -> &mut RunSummary {
        &mut self.summary
    }

    /// The summary of a run whose tree is `status` (and `reason`) after `time_s`; `outcome_of`
    /// gives a root child's status now.
    pub fn summary(
        &self,
        status: Status,
        reason: Option<String>,
        time_s: f64,
        outcome_of: impl Fn(usize) -> Option<Status>,
    ) -> RunSummary {
        let mut s = self.summary.clone();
        s.status = status.name().to_string();
        s.reason = reason;
        s.sim_time_s = time_s;
        if let (Some(p), Some((i, _))) = (s.phases.last_mut(), self.phase_open) {
            let st = outcome_of(i).map(Status::name).unwrap_or("?");
            p.outcome = if status == Status::Running {
                "RUNNING".into()
            } else {
                st.into()
            };
        }
        if let (Some(p), true) = (
            s.phases.last_mut(),
            status != Status::Running && self.phase_open.is_none(),
        ) && p.outcome == "RUNNING"
        {
            p.outcome = status.name().into();
        }
        s
    }
}
