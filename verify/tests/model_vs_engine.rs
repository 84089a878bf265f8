//! The model checker's transition for scripted leaves equals the engine's tick: a tree of
//! `Script` leaves runs in the engine with the real scripted behaviours; at every tick the model
//! must have a transition with exactly the engine's events (every node ticked with its status,
//! every halt) and the same node statuses afterwards. Proptest draws the scripts.

use mocaman_behaviours::{Ctx, Driver, Registry, Snapshot, TaskGoal, build};
use mocaman_robot::Se3;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_tree::{Event, Status, TreeState, load_str};
use mocaman_verify::Model;
use mocaman_verify::model::Chooser;
use proptest::prelude::*;
use std::path::Path;

fn tree(s: &[Vec<&str>; 6]) -> String {
    let l = |v: &Vec<&str>| v.join(", ");
    format!(
        r#"Tree(name: "t", root: Sequence(name: "root", memory: false, children: [
            Fallback(name: "fb", memory: true, children: [
                Script(name: "a", statuses: [{}]),
                Script(name: "b", statuses: [{}]),
            ]),
            Parallel(name: "par", policy: SuccessOnOne, children: [
                Script(name: "c", statuses: [{}]),
                Inverter(name: "inv", child: Script(name: "d", statuses: [{}])),
            ]),
            Retry(name: "retry", attempts: 2, child: Guard(name: "guard",
                condition: ScriptCondition(name: "cond", statuses: [{}]),
                child: Script(name: "e", statuses: [{}]))),
        ]))"#,
        l(&s[0]),
        l(&s[1]),
        l(&s[2]),
        l(&s[3]),
        l(&s[4]),
        l(&s[5])
    )
}

fn statuses(running: bool) -> impl Strategy<Value = Vec<&'static str>> {
    let opts: Vec<&'static str> = if running {
        vec!["Running", "Success", "Failure"]
    } else {
        vec!["Success", "Failure"]
    };
    prop::collection::vec(prop::sample::select(opts), 1..6)
}

fn check(scripts: [Vec<&str>; 6]) -> Result<(), TestCaseError> {
    let src = tree(&scripts);
    let spec = load_str("t.ron", &src, Path::new("."), &Registry)
        .map_err(|d| TestCaseError::fail(format!("{d:?}")))?;
    let mut leaves = build(&spec).map_err(|e| TestCaseError::fail(e.join("\n")))?;
    let mut cx = Ctx {
        snapshot: Snapshot::at_rest(Se3::identity(), 300.0),
        goal: TaskGoal::initial(Se3::identity()),
    };
    let mut state = TreeState::new(&spec);
    let mut bb = spec.blackboard();
    let params = SupervisorParams::new(&SupervisorConfig::default())
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let model = Model::new(&spec, params).map_err(TestCaseError::fail)?;
    let mut s = model.initial();
    for tick in 0..15u64 {
        if s.finished() {
            break;
        }
        let mut events: Vec<Event> = Vec::new();
        let r = {
            let mut d = Driver::new(&mut leaves[..], &mut cx);
            state.tick(&spec, &mut bb, &mut d, tick * 10_000_000, &mut events)
        };
        // Find the model's transition with the same events.
        let mut prefix = Some(Vec::new());
        let mut found = None;
        while let Some(p) = prefix {
            let mut ch = Chooser::new(p);
            let mut ev: Vec<Event> = Vec::new();
            let step = model.step(&s, &mut ch, &mut ev);
            prefix = ch.next();
            // The environment stays quiet (no switch, no FT dropout): only the leaves choose.
            if step.env.toggle_switch || step.env.toggle_ft || step.env.dt_ns != 0 {
                continue;
            }
            if ev == events {
                found = Some(step);
                break;
            }
        }
        let Some(step) = found else {
            return Err(TestCaseError::fail(format!(
                "tick {tick}: no model transition has the engine's events {events:?}"
            )));
        };
        let model_status: Vec<Status> = step.next.tree.nodes.iter().map(|n| n.status).collect();
        let engine_status: Vec<Status> = state.nodes.iter().map(|n| n.status).collect();
        prop_assert_eq!(model_status, engine_status, "tick {}", tick);
        prop_assert_eq!(step.next.root, r.status);
        s = step.next;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    #[test]
    fn the_model_has_the_engines_transition_for_every_script(
        a in statuses(true), b in statuses(true), c in statuses(true),
        d in statuses(true), cond in statuses(false), e in statuses(true),
    ) {
        check([a, b, c, d, cond, e])?;
    }
}
