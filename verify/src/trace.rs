//! Counterexamples: replayed step by step through the model into a readable trace, and written
//! as a simulator scenario (the environment's events at their times) for `mocaman run --scenario`.

use crate::model::{Advance, Chooser, Env, Model, State};
use crate::search::Counterexample;
use mocaman_safety::Verdict;
use mocaman_tree::{Event, Kind, Status};

/// One replayed step.
#[derive(Clone, Debug)]
pub struct TraceStep {
    /// Time since the start (ns).
    pub t_ns: u64,
    /// The environment's choices.
    pub env: Env,
    /// The supervisor's verdict.
    pub verdict: Verdict,
    /// The tree's events (leaves ticked with their statuses, halts).
    pub events: Vec<Event>,
    /// The state after the step.
    pub state: State,
}

/// Replay a counterexample's choices from the initial state.
pub fn replay(model: &Model, cex: &Counterexample) -> Vec<TraceStep> {
    let mut s = model.initial();
    let mut t = 0u64;
    let mut out = Vec::with_capacity(cex.steps.len());
    for c in &cex.steps {
        let mut ch = Chooser::new(c.clone());
        let mut events = Vec::new();
        let step = model.step(&s, &mut ch, &mut events);
        t += step.env.dt_ns;
        s = step.next;
        out.push(TraceStep {
            t_ns: t,
            env: step.env,
            verdict: step.verdict,
            events,
            state: s.clone(),
        });
    }
    out
}

fn env_text(e: &Env, switch_now: bool, silent_now: bool) -> String {
    let mut v: Vec<String> = Vec::new();
    if let Some(g) = e.gesture {
        v.push(format!("gesture {}", g.name()));
    }
    if e.toggle_switch {
        v.push(
            if switch_now {
                "clamp closed"
            } else {
                "clamp opened"
            }
            .into(),
        );
    }
    if e.toggle_ft {
        v.push(if silent_now { "FT silent" } else { "FT back" }.into());
    }
    if e.force_over {
        v.push("force above the clamp capacity".into());
    }
    if e.hand_done {
        v.push("hand finished moving".into());
    }
    if v.is_empty() {
        v.push("-".into());
    }
    v.join(", ")
}

/// The trace as text, one line per step: time, environment, supervisor, leaves.
pub fn render(model: &Model, cex: &Counterexample) -> String {
    let spec = model.spec;
    let mut out = String::new();
    for (i, st) in replay(model, cex).iter().enumerate() {
        let adv = match st.env.advance {
            Advance::Next => "",
            Advance::Before => " (waited to just before a deadline)",
            Advance::Deadline => " (waited to a deadline)",
        };
        let leaves: Vec<String> = st
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Tick { node, status } if matches!(spec.node(*node).kind, Kind::Leaf(_)) => {
                    Some(format!("{} {}", spec.node(*node).name, status.name()))
                }
                Event::Halt { node } => Some(format!("{} halted", spec.node(*node).name)),
                _ => None,
            })
            .collect();
        let ev = st
            .verdict
            .event
            .map(|e| format!(" event {e:?}"))
            .unwrap_or_default();
        out.push_str(&format!(
            "  {:>3}  t={:>9.3} s{adv}\n       env: {}\n       supervisor: {:?}, {:?}{ev}\n       tree: {}{}\n",
            i + 1,
            st.t_ns as f64 * 1e-9,
            env_text(&st.env, st.state.world.switch_closed, st.state.world.ft_silent),
            st.verdict.mode,
            st.verdict.motion,
            if leaves.is_empty() {
                "-".to_string()
            } else {
                leaves.join(", ")
            },
            match st.state.root {
                Status::Success | Status::Failure => format!("; task {}", st.state.root.name()),
                _ => String::new(),
            }
        ));
    }
    out
}

/// The counterexample as a simulator scenario: `base` (the task's own scenario, or a default)
/// with its gestures, clamp actions, FT silence and pulls replaced by the counterexample's. Step
/// `i` of the trace happens at its model time plus `i * step_s`: the model counts no time between
/// deadlines, while in the simulator the leaves take physical time (an approach, a hand closing).
/// The replay reproduces the environment's events in the counterexample's order; the leaves'
/// outcomes are then the real behaviours'.
pub fn scenario(
    model: &Model,
    cex: &Counterexample,
    base: &mocaman_sim::Scenario,
    step_s: f64,
) -> String {
    let mut sc = base.clone();
    sc.gestures.clear();
    sc.clamp.clear();
    sc.pulls.clear();
    sc.ft.silent_from_s = None;
    let mut end = 0.0;
    for (i, st) in replay(model, cex).into_iter().enumerate() {
        let t_s = ((st.t_ns as f64 * 1e-9 + i as f64 * step_s) * 1e3).round() * 1e-3;
        end = t_s;
        if let Some(g) = st.env.gesture {
            // Held for two of the armband's 10 Hz samples, then `rest`: a new event each time
            // (the steps are at least `step_s` apart).
            sc.gestures.push(mocaman_sim::scenario::GestureAt {
                t_s,
                gesture: g.name().to_string(),
                hold_s: 0.2,
            });
        }
        if st.env.toggle_switch {
            sc.clamp.push(mocaman_sim::scenario::ClampAt {
                t_s,
                closed: st.state.world.switch_closed,
            });
        }
        if st.env.toggle_ft && st.state.world.ft_silent && sc.ft.silent_from_s.is_none() {
            sc.ft.silent_from_s = Some(t_s);
        }
        if st.env.force_over {
            sc.pulls.push(mocaman_sim::scenario::PullAt {
                t_s,
                duration_s: 0.2,
                force_n: [60.0, 0.0, 0.0],
            });
        }
    }
    sc.duration_s = ((end + 5.0).max(base.duration_s.min(end + 30.0)) * 1e3).round() * 1e-3;
    let head = format!(
        "// Counterexample of `{}` for the tree `{}`: {}.\n// Written by `mocaman verify`; replay with `mocaman run TASK --scenario THIS_FILE`.\n",
        model.name(cex.property),
        model.spec.name,
        cex.detail
    );
    let body = ron::ser::to_string_pretty(&sc, ron::ser::PrettyConfig::default())
        .unwrap_or_else(|e| format!("// could not write the scenario: {e}\n"));
    format!("{head}{body}\n")
}

/// Whether a safety counterexample replays to its violation: its last step, re-run from the
/// state before it with the same choices, violates the property.
pub fn reproduces(model: &Model, cex: &Counterexample) -> bool {
    let Some((last, init)) = cex.steps.split_last() else {
        return false;
    };
    let mut s = model.initial();
    for c in init {
        s = model.step(&s, &mut Chooser::new(c.clone()), &mut ()).next;
    }
    let step = model.step(&s, &mut Chooser::new(last.clone()), &mut ());
    step.violations.iter().any(|(p, _)| *p == cex.property)
}

/// The state a reachability counterexample leads to (the caller checks that the task cannot
/// finish from it).
pub fn stuck_state(model: &Model, cex: &Counterexample) -> State {
    let mut s = model.initial();
    for c in &cex.steps {
        s = model.step(&s, &mut Chooser::new(c.clone()), &mut ()).next;
    }
    s
}
