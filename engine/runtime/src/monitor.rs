//! The task's properties watched in every run, at the control rate: the same evaluator the model
//! checker runs (`mocaman_props::PropertySet`), over what the software sees in each 1 ms cycle.
//! Nothing is allocated per cycle: the memory and the scratch are sized when the run starts, and
//! a violation keeps its first step's values in a buffer made then.

use crate::software::{Measurements, Sensed, TreeOutput};
use mocaman_behaviours::HandCommand;
use mocaman_behaviours::goal::HAND_CLOSED;
use mocaman_props::{Frame, HandIs, OnViolation, PropState, PropertySet, RequestIs, Signals, Why};
use mocaman_safety::{SupervisorParams, SupervisorState};
use mocaman_tree::{Blackboard, TreeSpec, TreeState};

/// One property's record over a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Steps at which it was violated.
    pub count: u64,
    /// The first violation: its time (ns) and why.
    pub first: Option<(u64, Why)>,
    /// The values of the first violating step (the evaluator's scratch), for its message.
    first_values: Vec<bool>,
}

/// A property violated in a run, as the summary reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// The property's name.
    pub name: String,
    /// When it was first violated (s).
    pub first_s: f64,
    /// At how many 1 ms steps.
    pub count: u64,
    /// The first violation's message (why, and what its propositions were).
    pub message: String,
    /// The runtime held the robot because of it.
    pub held: bool,
}

/// The run-time monitor.
pub struct PropertyMonitor {
    set: PropertySet,
    state: PropState,
    values: Vec<bool>,
    records: Vec<Record>,
    hold: bool,
    finished: bool,
    /// The run's time 0 on the measurements' clock (ns): what the violations' times count from.
    origin_ns: u64,
}

/// `why` with its times counted from `origin_ns` (the model's [`mocaman_props::NONE`] kept).
fn from_origin(why: Why, origin_ns: u64) -> Why {
    let shift = |t: u64| {
        if t == mocaman_props::NONE {
            t
        } else {
            t.saturating_sub(origin_ns)
        }
    };
    match why {
        Why::Late { since_ns } => Why::Late {
            since_ns: shift(since_ns),
        },
        Why::TooShort { until_ns } => Why::TooShort {
            until_ns: shift(until_ns),
        },
        Why::NotBeforeEnd { since_ns } => Why::NotBeforeEnd {
            since_ns: shift(since_ns),
        },
        w => w,
    }
}

impl PropertyMonitor {
    /// The monitor of the compiled `set`.
    pub fn new(set: PropertySet) -> Self {
        let n = set.len();
        let values = set.scratch();
        Self {
            state: set.initial(),
            records: (0..n)
                .map(|_| Record {
                    count: 0,
                    first: None,
                    first_values: values.clone(),
                })
                .collect(),
            values,
            set,
            hold: false,
            finished: false,
            origin_ns: 0,
        }
    }

    /// Count the violations' times (their first step, the times in their messages) from
    /// `origin_ns` on the measurements' clock: the ROS 2 backend's first sample, so that they are
    /// the run's time like the rest of its summary. Default 0 (the simulator's clock starts
    /// with the run).
    pub fn set_origin(&mut self, origin_ns: u64) {
        self.origin_ns = origin_ns;
    }

    /// Whether the property `name` has been violated (nothing is allocated).
    pub fn violated(&self, name: &str) -> bool {
        self.set
            .defs()
            .iter()
            .zip(&self.records)
            .any(|(d, r)| d.name == name && r.first.is_some())
    }

    /// The properties.
    pub fn set(&self) -> &PropertySet {
        &self.set
    }

    /// A property marked `on_violation: hold` has been violated: the supervisor is to hold.
    pub fn hold_requested(&self) -> bool {
        self.hold
    }

    /// Watch one cycle: the measurements, what `sense` made of them, the tree after its latest
    /// tick (`finished`: it has just completed). Returns true when this cycle made a property
    /// marked `on_violation: hold` fire for the first time.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        params: &SupervisorParams,
        spec: &TreeSpec,
        tree: &TreeState,
        bb: &Blackboard,
        m: &Measurements,
        s: &Sensed,
        out: &TreeOutput,
        finished: bool,
    ) -> bool {
        if self.finished {
            return false;
        }
        self.finished = finished;
        let now = m.now_ns;
        let w = &s.wrench_sensor;
        let close = out.goal.hand == HandCommand::Close;
        let hand = if m.hand_closure >= HAND_CLOSED {
            HandIs::Closed
        } else if m.hand_closure <= 1.0 - HAND_CLOSED {
            HandIs::Open
        } else if close {
            HandIs::Closing
        } else {
            HandIs::Opening
        };
        let frame = Frame {
            now_ns: now,
            tree,
            keys: bb,
            mode: s.verdict.mode,
            request: RequestIs::from(out.goal.mode),
            clamp_closed: m.switch_closed,
            hand,
            hand_close_commanded: close,
            holding: hand == HandIs::Closed,
            gesture: s.gesture_event,
            motion: s.verdict.motion,
            force_over: SupervisorState::over_limit(params, w).is_some(),
            contended: mocaman_props::commanders(spec, tree).iter().any(|n| *n > 1),
            signals: Some(Signals {
                force_n: (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt(),
                ee_speed_m_per_s: s.ee_speed_m_per_s,
                base_speed_m_per_s: (m.qd[0] * m.qd[0] + m.qd[1] * m.qd[1]).sqrt(),
            }),
            finished,
        };
        let records = &mut self.records;
        let set = &self.set;
        let mut new_hold = false;
        let hold = &mut self.hold;
        set.step(&mut self.state, &frame, &mut self.values, |k, why, v| {
            if let Some(r) = records.get_mut(k) {
                r.count += 1;
                if r.first.is_none() {
                    r.first = Some((now, why));
                    if r.first_values.len() == v.len() {
                        r.first_values.copy_from_slice(v);
                    }
                    if set.on_violation(k) == OnViolation::Hold && !*hold {
                        *hold = true;
                        new_hold = true;
                    }
                }
            }
        });
        new_hold
    }

    /// The violated properties, in the set's order.
    pub fn violations(&self) -> Vec<Violation> {
        self.violations_first_at(None)
    }

    /// The properties first violated at `now_ns` (for the recording, which writes each once).
    pub fn first_violated_at(&self, now_ns: u64) -> Vec<Violation> {
        if !self
            .records
            .iter()
            .any(|r| r.first.is_some_and(|(t, _)| t == now_ns))
        {
            return Vec::new();
        }
        self.violations_first_at(Some(now_ns))
    }

    fn violations_first_at(&self, at: Option<u64>) -> Vec<Violation> {
        self.records
            .iter()
            .enumerate()
            .filter_map(|(k, r)| {
                let (t, why) = r.first?;
                if at.is_some_and(|a| a != t) {
                    return None;
                }
                Some(Violation {
                    name: self.set.defs().get(k)?.name.clone(),
                    first_s: t.saturating_sub(self.origin_ns) as f64 * 1e-9,
                    count: r.count,
                    message: self
                        .set
                        .message(k, from_origin(why, self.origin_ns), &r.first_values),
                    held: self.set.on_violation(k) == OnViolation::Hold,
                })
            })
            .collect()
    }
}
