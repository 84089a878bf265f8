//! Explicit-state breadth-first search over the model: every state reachable from the initial one
//! under every environment choice and every contract outcome, the safety properties checked on
//! every step, then the two reachability properties on the explored graph. Breadth first, so the
//! first violation found of each property has a shortest counterexample (fewest steps).
//!
//! Why not `stateright`: its `Model` enumerates a state's actions before applying them, but ours
//! are only known while the engine's tick runs (which leaves it ticks depends on the outcomes it
//! got); the search here re-runs the step under an odometer of choices ([`Chooser`]), keeps
//! parent pointers for counterexamples and a successor graph for the reachability properties.

use crate::model::{Chooser, Model, State};
use crate::props::Property;
use mocaman_safety::Mode;
use mocaman_tree::Status;
use rustc_hash::FxHashMap as HashMap;
use std::collections::hash_map::Entry;
use std::time::Instant;

/// A violated property and the shortest path to it.
#[derive(Clone, Debug)]
pub struct Counterexample {
    /// The property.
    pub property: Property,
    /// What was seen.
    pub detail: String,
    /// The choices of each step from the initial state.
    pub steps: Vec<Vec<u8>>,
}

/// What the search found.
#[derive(Clone, Debug)]
pub struct Report {
    /// States explored.
    pub states: usize,
    /// Transitions taken (distinct successors counted once per state).
    pub transitions: usize,
    /// Steps computed (every combination of choices).
    pub steps_computed: usize,
    /// The search stopped at the state limit.
    pub truncated: bool,
    /// Seconds taken.
    pub seconds: f64,
    /// One shortest counterexample per violated property.
    pub violations: Vec<Counterexample>,
    /// Nodes of the tree never ticked in any explored state (by node index).
    pub never_ticked: Vec<u16>,
}

impl Report {
    /// Whether `p` holds.
    pub fn holds(&self, p: Property) -> bool {
        !self.violations.iter().any(|c| c.property == p)
    }
}

/// Explore every state reachable from the initial one (at most `max_states`).
pub fn explore(model: &Model, max_states: usize) -> Report {
    let t0 = Instant::now();
    let init = model.initial();
    let mut index: HashMap<State, u32> = HashMap::default();
    let mut states: Vec<State> = vec![init.clone()];
    let mut parent: Vec<Option<(u32, Vec<u8>)>> = vec![None];
    let mut succ: Vec<Vec<u32>> = vec![Vec::new()];
    index.insert(init, 0);
    let mut found: HashMap<Property, (u32, Vec<u8>, String)> = HashMap::default();
    let mut ticked = vec![false; model.spec.nodes.len()];
    let mut steps_computed = 0usize;
    let mut truncated = false;
    let mut head = 0usize;
    let mut events: Vec<mocaman_tree::Event> = Vec::new();
    while head < states.len() {
        let cur = states[head].clone();
        let from = head as u32;
        head += 1;
        if cur.finished() {
            continue;
        }
        let mut prefix = Some(Vec::new());
        let mut out: Vec<u32> = Vec::new();
        while let Some(p) = prefix {
            let mut ch = Chooser::new(p);
            events.clear();
            let step = model.step(&cur, &mut ch, &mut events);
            steps_computed += 1;
            prefix = ch.next();
            for e in &events {
                if let mocaman_tree::Event::Tick { node, .. } = e
                    && let Some(t) = ticked.get_mut(node.0 as usize)
                {
                    *t = true;
                }
            }
            for (p, detail) in &step.violations {
                found
                    .entry(*p)
                    .or_insert_with(|| (from, ch.taken.clone(), detail.clone()));
            }
            if step.idle {
                continue;
            }
            let id = match index.entry(step.next) {
                Entry::Occupied(o) => *o.get(),
                Entry::Vacant(v) => {
                    if states.len() >= max_states {
                        truncated = true;
                        continue;
                    }
                    let id = states.len() as u32;
                    states.push(v.key().clone());
                    v.insert(id);
                    parent.push(Some((from, ch.taken.clone())));
                    succ.push(Vec::new());
                    id
                }
            };
            if !out.contains(&id) {
                out.push(id);
            }
        }
        succ[from as usize] = out;
    }
    let transitions = succ.iter().map(Vec::len).sum();
    let path = |mut at: u32| {
        let mut steps = Vec::new();
        while let Some((p, c)) = &parent[at as usize] {
            steps.push(c.clone());
            at = *p;
        }
        steps.reverse();
        steps
    };
    let mut violations: Vec<Counterexample> = found
        .into_iter()
        .map(|(property, (from, last, detail))| {
            let mut steps = path(from);
            steps.push(last);
            Counterexample {
                property,
                detail,
                steps,
            }
        })
        .collect();
    // Reachability, on the explored graph (meaningless if truncated: then not claimed).
    if !truncated {
        let n = states.len();
        let mut pred: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, s) in succ.iter().enumerate() {
            for &j in s {
                pred[j as usize].push(i as u32);
            }
        }
        // The states from which some path, through states where `through` holds, reaches one
        // where `target` holds.
        let back = |target: &dyn Fn(&State) -> bool, through: &dyn Fn(&State) -> bool| {
            let mut can = vec![false; n];
            let mut stack: Vec<u32> = Vec::new();
            for (i, s) in states.iter().enumerate() {
                if target(s) {
                    can[i] = true;
                    stack.push(i as u32);
                }
            }
            while let Some(j) = stack.pop() {
                for &i in &pred[j as usize] {
                    if !can[i as usize] && through(&states[i as usize]) {
                        can[i as usize] = true;
                        stack.push(i);
                    }
                }
            }
            can
        };
        let any = |_: &State| true;
        let unfaulted = |s: &State| !faulted(s);
        let success = back(&|s: &State| s.root == Status::Success, &any);
        let finish = back(&|s: &State| s.finished(), &any);
        // States are numbered in breadth-first order: the first stuck one has a shortest path.
        let stuck = finish.iter().position(|c| !c);
        if !success[0] {
            // No single run shows that none succeeds; the trace is one run that does not, the
            // most telling found: the one that gets furthest (most nodes succeeded when the task
            // fails; the shortest of those) without a fault, else with one, else the shortest to a
            // state from which the task cannot finish.
            let furthest = |through: &dyn Fn(&State) -> bool| {
                let t = bfs(&succ, &states, through);
                (0..n)
                    .filter(|&i| states[i].root == Status::Failure && through(&states[i]))
                    .filter_map(|i| t[i].map(|(depth, _)| (i, depth)))
                    .max_by_key(|&(i, depth)| {
                        (
                            progress(&states[i]),
                            std::cmp::Reverse(depth),
                            std::cmp::Reverse(i),
                        )
                    })
                    .map(|(i, _)| path_of(&t, i as u32))
            };
            let (what, ids) = if let Some(p) = furthest(&unfaulted) {
                (
                    "the one that gets furthest before it fails, without a fault",
                    p,
                )
            } else if let Some(p) = furthest(&any) {
                (
                    "the one that gets furthest before it fails (every failure comes after a fault)",
                    p,
                )
            } else {
                let at = stuck.unwrap_or(0) as u32;
                (
                    "none finishes: one to a state from which it cannot",
                    path_of(&bfs(&succ, &states, &any), at),
                )
            };
            violations.push(Counterexample {
                property: Property::CanComplete,
                detail: format!("no reachable state has the task succeed; of the runs, {what}"),
                steps: choices_of(model, &states, &ids),
            });
        }
        if let Some(stuck) = stuck {
            violations.push(Counterexample {
                property: Property::CanAlwaysFinish,
                detail: format!(
                    "from this state no sequence of events lets the task finish ({} such states)",
                    finish.iter().filter(|c| !**c).count()
                ),
                steps: path(stuck as u32),
            });
        }
        // A fault stays, so a state without one is reached only through states without one: its
        // breadth-first path has no fault either.
        let clean = back(&|s: &State| s.finished() && !faulted(s), &unfaulted);
        let stuck_clean: Vec<usize> = (0..n)
            .filter(|&i| !clean[i] && !faulted(&states[i]))
            .collect();
        if let Some(&first) = stuck_clean.first() {
            violations.push(Counterexample {
                property: Property::CanFinishWithoutFault,
                detail: format!(
                    "from this state (no fault) only a fault lets the task finish, or nothing does \
                     ({} such states)",
                    stuck_clean.len()
                ),
                steps: path(first as u32),
            });
        }
    }
    violations.sort_by_key(|c| c.property);
    Report {
        states: states.len(),
        transitions,
        steps_computed,
        truncated,
        seconds: t0.elapsed().as_secs_f64(),
        violations,
        never_ticked: ticked
            .iter()
            .enumerate()
            .filter(|(_, t)| !**t)
            .map(|(i, _)| i as u16)
            .collect(),
    }
}

fn faulted(s: &State) -> bool {
    matches!(s.sup.mode, Mode::Fault(_))
}

/// Breadth first from the initial state 0 over the successor graph, expanding only states where
/// `through` holds: for each state reached, its depth and the state it was reached from.
fn bfs(
    succ: &[Vec<u32>],
    states: &[State],
    through: &dyn Fn(&State) -> bool,
) -> Vec<Option<(u32, u32)>> {
    let mut t: Vec<Option<(u32, u32)>> = vec![None; states.len()];
    t[0] = Some((0, 0));
    let mut queue = std::collections::VecDeque::from([0u32]);
    while let Some(i) = queue.pop_front() {
        let Some((depth, _)) = t[i as usize] else {
            continue;
        };
        if !through(&states[i as usize]) {
            continue;
        }
        for &j in &succ[i as usize] {
            if t[j as usize].is_none() {
                t[j as usize] = Some((depth + 1, i));
                queue.push_back(j);
            }
        }
    }
    t
}

/// The path of state ids from 0 to `at` in a [`bfs`] tree (`at` alone if not reached).
fn path_of(t: &[Option<(u32, u32)>], mut at: u32) -> Vec<u32> {
    let mut p = vec![at];
    while at != 0 {
        let Some((_, from)) = t[at as usize] else {
            break;
        };
        p.push(from);
        at = from;
    }
    p.reverse();
    p
}

/// How far a run has got: the nodes that have succeeded (a failed sequence keeps its succeeded
/// children's statuses).
fn progress(s: &State) -> usize {
    s.tree
        .nodes
        .iter()
        .filter(|n| n.status == Status::Success)
        .count()
}

/// The choices of each step along a path of state ids (found again: the graph keeps no choices).
fn choices_of(model: &Model, states: &[State], ids: &[u32]) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(ids.len().saturating_sub(1));
    for w in ids.windows(2) {
        let (a, b) = (&states[w[0] as usize], &states[w[1] as usize]);
        let mut prefix = Some(Vec::new());
        while let Some(p) = prefix {
            let mut ch = Chooser::new(p);
            let step = model.step(a, &mut ch, &mut ());
            if !step.idle && step.next == *b {
                out.push(ch.taken.clone());
                break;
            }
            prefix = ch.next();
        }
    }
    out
}
