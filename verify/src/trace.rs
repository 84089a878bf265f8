//! Counterexamples: replayed step by step through the model into a readable trace, and turned
//! into the steps that drive a simulated run (`driven`; `mocaman_simrun::replay` runs them and
//! writes the scenario that `mocaman run --scenario` reproduces).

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

/// The counterexample as the steps that drive a simulated run (`mocaman_simrun::replay`): for
/// each of the model's steps, the tree's running leaves before it, its advance to a deadline, and
/// its events. The model's steps are instants and its leaves take no physical time; the replay
/// waits for the simulator's tree to get where the model's was, so that the events come in the
/// same states, not at the same times.
pub fn driven(model: &Model, cex: &Counterexample) -> Vec<mocaman_sim::DrivenStep> {
    let spec = model.spec;
    let mut before = model.initial();
    let mut out = Vec::new();
    for st in replay(model, cex) {
        out.push(mocaman_sim::DrivenStep {
            running_before: before.tree.running_leaves(spec),
            advance_ns: st.env.dt_ns,
            gesture: st.env.gesture.map(|g| g.name().to_string()),
            clamp_closed: st.env.toggle_switch.then_some(st.state.world.switch_closed),
            ft_silent: st.env.toggle_ft && st.state.world.ft_silent,
            force_over: st.env.force_over,
        });
        before = st.state;
    }
    out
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
