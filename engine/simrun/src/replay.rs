//! A trace driving a simulated run: a counterexample of the model checker replayed in the
//! simulator (`mocaman verify` writes the result as a scenario; `tests/counterexamples_in_sim.rs`
//! checks that every seeded bug's counterexample makes the monitor report its property, in the
//! replay and in a plain run of the scenario written).
//!
//! The model's steps are instants and its world is abstract; the simulator's robot needs seconds
//! to approach the worker, and its hand holds an object only where there is one. So the replay is
//! driven by the trace, not by a clock: before each step the simulator runs until its tree's
//! running leaves are the model's (at most [`WAIT_S`]), then for the step's advance, then the
//! step's events happen (a gesture held 0.2 s, the clamp, an FT dropout, a 60 N pull). The world:
//! the worker stands still at the base scenario's first waypoint; the clamp closes once the
//! interface is within [`CLAMP_WITHIN_M`] of the wrist (`ClampAt::within_m`); the base
//! scenario's first object is placed where the hand is when the first `Grasp` starts (the model's
//! grasp always finds its object). The scenario made of those events, at the times they happened,
//! and of the object there, is deterministic: a plain run of it reproduces the replay.

use crate::run::SimRun;
use mocaman_runtime::{RunError, RunOptions};
use mocaman_sim::scenario::{ClampAt, GestureAt, PullAt};
use mocaman_sim::{DrivenStep, Scenario};
use mocaman_tree::{Kind, TreeSpec, TreeState};
use std::path::Path;

/// The longest the simulator runs for its tree to reach the model's state before a step (s):
/// longer than the shipped tasks' timeouts (the call's 120 s).
pub const WAIT_S: f64 = 150.0;
/// After the last step: how long the run goes on for the property to show (s).
pub const AFTER_S: f64 = 10.0;
/// How near the interface must be to the wrist for the replay's worker to close the clamp (m):
/// at the coupling's 400 N/m it then pulls with 20 N, below the clamp's 36.5 N.
pub const CLAMP_WITHIN_M: f64 = 0.05;
/// How long a step's events get to reach the tree (the armband's next 10 Hz sample, the next
/// tree tick) before the next step waits (ns).
const SETTLE_NS: u64 = 300_000_000;

/// What a replay did.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The properties the monitor reported, and whether each held the robot.
    pub reported: Vec<(String, bool)>,
    /// The steps (from 0) before which the simulator's tree did not reach the model's state.
    pub unmatched: Vec<usize>,
    /// The scenario that reproduces the replay.
    pub scenario: Scenario,
}

fn grasping(spec: &TreeSpec, s: &TreeState) -> bool {
    s.running_leaves(spec).into_iter().any(|i| {
        matches!(spec.nodes[i].kind, Kind::Leaf(l)
            if spec.leaves.get(l as usize).is_some_and(|x| x.manifest.name == "Grasp"))
    })
}

struct Driver {
    run: SimRun,
    /// Where the object was put (world, m).
    object: Option<[f64; 3]>,
}

impl Driver {
    fn step_until(&mut self, until_ns: u64) {
        let r = &mut self.run;
        while !r.done() && r.world.now_ns() < until_ns {
            r.step();
            if self.object.is_none()
                && r.world.truth().held.is_none()
                && grasping(&r.tree.spec, &r.tree.state)
            {
                let ee = r.world.truth().world_from_ee.trans;
                if let Some(o) = r.world.objects_xyz.first_mut() {
                    *o = ee;
                    self.object = Some([ee[0], ee[1], ee[2]]);
                }
            }
        }
    }

    fn violated(&self, property: &str) -> bool {
        self.run.monitor.violated(property)
    }

    fn at_model_state(&self, running: &[usize]) -> bool {
        self.run.tree.state.running_leaves(&self.run.tree.spec) == running
    }
}

/// Replay `steps` (a counterexample of `property`) on the task `task`, in a world made from
/// `base`; stops once the monitor reports `property`, or [`AFTER_S`] after the last step.
pub fn replay(
    task: &Path,
    base: &Scenario,
    steps: &[DrivenStep],
    property: &str,
    opts: &RunOptions,
) -> Result<Replay, RunError> {
    let mut sc = base.clone();
    sc.gestures.clear();
    sc.clamp.clear();
    sc.pulls.clear();
    sc.ft.silent_from_s = None;
    sc.human.path.truncate(1);
    // Long enough for every step's wait; the scenario written ends where the replay did.
    sc.duration_s = (steps.len() as f64 + 1.0) * (WAIT_S + 1.0) + AFTER_S;
    let mut d = Driver {
        run: SimRun::new(task, sc, opts)?,
        object: None,
    };
    let mut unmatched = Vec::new();
    for (i, st) in steps.iter().enumerate() {
        let limit = d.run.world.now_ns() + (WAIT_S * 1e9) as u64;
        while !d.run.done() && d.run.world.now_ns() < limit && !d.at_model_state(&st.running_before)
        {
            let to = d.run.world.now_ns() + 1_000_000;
            d.step_until(to);
        }
        if !d.at_model_state(&st.running_before) {
            unmatched.push(i);
        }
        let to = d.run.world.now_ns() + st.advance_ns;
        d.step_until(to);
        let t_s = d.run.world.now_ns() as f64 * 1e-9;
        let w = &mut d.run.world.scenario;
        if let Some(g) = &st.gesture {
            w.gestures.push(GestureAt {
                t_s,
                gesture: g.clone(),
                hold_s: 0.2,
            });
        }
        if let Some(closed) = st.clamp_closed {
            w.clamp.push(ClampAt {
                t_s,
                closed,
                within_m: closed.then_some(CLAMP_WITHIN_M),
            });
        }
        if st.ft_silent && w.ft.silent_from_s.is_none() {
            w.ft.silent_from_s = Some(t_s);
        }
        if st.force_over {
            w.pulls.push(PullAt {
                t_s,
                duration_s: 0.2,
                force_n: [60.0, 0.0, 0.0],
            });
        }
        let to = d.run.world.now_ns() + SETTLE_NS;
        d.step_until(to);
        if d.violated(property) {
            break;
        }
    }
    let end = d.run.world.now_ns() + (AFTER_S * 1e9) as u64;
    while !d.run.done() && d.run.world.now_ns() < end && !d.violated(property) {
        let to = d.run.world.now_ns() + 1_000_000;
        d.step_until(to);
    }
    let mut scenario = d.run.world.scenario.clone();
    scenario.duration_s = ((d.run.world.now_ns() as f64 * 1e-9 + 1.0) * 1e3).round() * 1e-3;
    if let (Some(xyz), Some(o)) = (d.object, scenario.objects.first_mut()) {
        o.xyz_m = xyz;
    }
    Ok(Replay {
        reported: d
            .run
            .monitor
            .violations()
            .into_iter()
            .map(|v| (v.name, v.held))
            .collect(),
        unmatched,
        scenario,
    })
}
