//! The property language of task files (`engine/props`, docs/verify.md §Properties): its errors,
//! its semantics on hand-made step sequences, and the run-time monitor catching seeded bugs in the
//! simulator, including the signal properties the model checker can only report as monitored.

use mocaman_behaviours::Registry;
use mocaman_props::{Frame, HandIs, KeyRead, PropertySet, RequestIs, Signals, Why};
use mocaman_runtime::RunOptions;
use mocaman_safety::{Mode, MotionPermission, Priority};
use mocaman_sim::Scenario;
use mocaman_sim::scenario::PullAt;
use mocaman_simrun::SimRun;
use mocaman_tree::{KeyId, Status, TreeSpec, TreeState, load_str};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

const TREE: &str = r#"Tree(
    name: "t",
    blackboard: {"done": Bool(init: false)},
    root: Sequence(name: "t", memory: true, children: [
        WaitGesture(name: "cue", gesture: fist),
        Hold(name: "rest", duration_s: 1.0),
    ]),
    properties: PROPS,
)"#;

fn load(props: &str) -> Result<TreeSpec, String> {
    let src = TREE.replace("PROPS", props);
    let spec = load_str("t.ron", &src, root(), &Registry).map_err(|d| format!("{d:?}"))?;
    Ok(spec)
}

/// The diagnostics of `props` (rendered), or empty when they compile.
fn errors(props: &str) -> String {
    match load(props) {
        Err(e) => e,
        Ok(spec) => match mocaman_props::properties_of(&spec) {
            Ok(_) => String::new(),
            Err(d) => d
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        },
    }
}

#[test]
fn bad_properties_are_reported_where_they_are_written() {
    for (props, want) in [
        (
            r#"[Property(name: "a", check: Never(Mode(conjoinde)))]"#,
            "t.ron:8:56: error: `Mode`: `conjoinde` is not one of startup, autonomous, conjoined, hold, fault",
        ),
        (
            r#"[Property(name: "a", check: Always(Running("cu")))]"#,
            "t.ron:8:60: error: no node is named `cu`",
        ),
        (
            r#"[Property(name: "a", check: Never(And(holding, Within(limit_s: 1.0, holds: holding))))]"#,
            "`Within` is a future form",
        ),
        (
            r#"[Property(name: "a", check: Always(Implies(holding, Within(limit_s: -1.0, holds: holding))))]"#,
            "`limit_s`: expected seconds in (0, 3600]",
        ),
        (
            r#"[Use("no_such_property")]"#,
            "the library has no property `no_such_property`",
        ),
        (
            r#"[Property(name: "a", check: Always(Key("dne", true)))]"#,
            "did you mean `done`?",
        ),
        (
            r#"[Property(name: "a", check: Always(Force(above_N: 3.0)))]"#,
            "no field `above_N` (the unit is in the name)",
        ),
        (
            r#"[Property(name: "never_conjoined_unclamped", check: Always(true))]"#,
            "is checked for every task already",
        ),
        (r#"[Property(name: "a")]"#, "property `a` needs a `check`"),
        (
            r#"[Property(name: "a", check: Eventually(Always(holding)))]"#,
            "`Always` stands only at the top of a `check`",
        ),
    ] {
        let e = errors(props);
        assert!(e.contains(want), "{props}:\n{e}\nwanted: {want}");
    }
    // A well-formed set compiles.
    assert_eq!(
        errors(
            r#"[Use("hand_closes_only_while_conjoined"), Property(name: "a", doc: "d", check: Always(Implies(Gesture(fist), Within(limit_s: 2.0, holds: Hand(closed)))), on_violation: hold)]"#
        ),
        ""
    );
}

struct NoKeys;
impl KeyRead for NoKeys {
    fn key_bool(&self, _: KeyId) -> Option<bool> {
        None
    }
    fn key_set(&self, _: KeyId) -> bool {
        false
    }
}

/// One step of a hand-made run: time (s), and the facts the formulas below read.
#[derive(Clone, Copy, Default)]
struct S {
    t_s: f64,
    conjoined: bool,
    holding: bool,
    fist: bool,
    force_n: f64,
    end: bool,
}

/// The steps at which each property of `set` is violated, and why, over `steps`.
fn run(set: &PropertySet, tree: &TreeState, steps: &[S]) -> Vec<(usize, String, Why)> {
    let mut st = set.initial();
    let mut v = set.scratch();
    let mut out = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        let f = Frame {
            now_ns: (s.t_s * 1e9).round() as u64,
            tree,
            keys: &NoKeys,
            mode: if s.conjoined {
                Mode::Conjoined(Priority::Arm)
            } else {
                Mode::Autonomous
            },
            request: RequestIs::Hold,
            clamp_closed: s.conjoined,
            hand: if s.holding {
                HandIs::Closed
            } else {
                HandIs::Open
            },
            hand_close_commanded: s.holding,
            holding: s.holding,
            gesture: s.fist.then_some(mocaman_human::Gesture::Fist),
            motion: MotionPermission::Hold,
            force_over: false,
            contended: false,
            signals: Some(Signals {
                force_n: s.force_n,
                ee_speed_m_per_s: 0.0,
                base_speed_m_per_s: 0.0,
            }),
            finished: s.end,
        };
        set.step(&mut st, &f, &mut v, |k, why, _| {
            out.push((i, set.defs()[k].name.clone(), why))
        });
    }
    out
}

fn set_of(props: &str) -> (PropertySet, TreeState) {
    let spec = load(props).unwrap_or_else(|e| panic!("{e}"));
    let set = mocaman_props::properties_of(&spec).unwrap_or_else(|e| panic!("{e:?}"));
    (set, TreeState::new(&spec))
}

/// The violations of the task's own properties (the library's defaults skipped).
fn own(v: Vec<(usize, String, Why)>) -> Vec<(usize, String)> {
    v.into_iter()
        .filter(|(_, n, _)| n.starts_with('p'))
        .map(|(i, n, _)| (i, n))
        .collect()
}

#[test]
fn each_operator_means_what_the_reference_says() {
    let (set, tree) = set_of(
        r#"[
        Property(name: "p_within", check: Always(Implies(Gesture(fist), Within(limit_s: 1.0, holds: holding)))),
        Property(name: "p_for", check: Always(Implies(Rose(holding), ForAtLeast(duration_s: 1.0, holds: holding)))),
        Property(name: "p_eventually", check: Eventually(Mode(conjoined))),
        Property(name: "p_until", check: Until(Not(holding), Mode(conjoined))),
        Property(name: "p_since", check: Always(Implies(holding, Since(Mode(conjoined), Gesture(fist))))),
        Property(name: "p_held", check: Always(Implies(holding, Held(duration_s: 0.5, holds: Mode(conjoined))))),
        Property(name: "p_never", check: Never(Force(above_n: 10.0))),
    ]"#,
    );
    let s = |t_s: f64| S {
        t_s,
        ..S::default()
    };
    // The nominal run: conjoined at 0 s, fist at 1 s, holding from 1.5 s to 3 s, then the end.
    let mut good: Vec<S> = (0..=40).map(|i| s(i as f64 * 0.1)).collect();
    for (i, x) in good.iter_mut().enumerate() {
        x.conjoined = true;
        x.fist = i == 10;
        x.holding = (15..=30).contains(&i);
        x.force_n = 5.0;
    }
    if let Some(l) = good.last_mut() {
        l.end = true;
    }
    assert_eq!(own(run(&set, &tree, &good)), vec![]);
    // Each property broken once, at the step where it must be reported.
    let mut late = good.clone();
    for x in late.iter_mut().take(22).skip(15) {
        x.holding = false; // the hand closes at 2.2 s: 1.2 s after the fist
    }
    let v = own(run(&set, &tree, &late));
    // The first step after 2.0 s; and, closed at 2.2 s and opened at 3.1 s, not 1 s closed.
    assert_eq!(v, vec![(21, "p_within".into()), (31, "p_for".into())]);
    let mut short = good.clone();
    short[20].holding = false; // opened 0.5 s after closing
    let v = own(run(&set, &tree, &short));
    assert!(v.contains(&(20, "p_for".into())), "{v:?}");
    let mut never_conjoined = good.clone();
    for x in &mut never_conjoined {
        x.conjoined = false;
    }
    let v = own(run(&set, &tree, &never_conjoined));
    // Eventually and Until are judged at the end; Since and Held at the step.
    assert!(v.contains(&(40, "p_eventually".into())), "{v:?}");
    assert!(v.contains(&(15, "p_until".into())), "{v:?}"); // holding before conjoined
    assert!(v.contains(&(15, "p_since".into())), "{v:?}");
    assert!(v.contains(&(15, "p_held".into())), "{v:?}");
    // Since needs its right side once: conjoined throughout, but no fist before the holding.
    let mut no_fist = good.clone();
    no_fist[10].fist = false;
    let v = own(run(&set, &tree, &no_fist));
    assert_eq!(v.first(), Some(&(15, "p_since".into())), "{v:?}");
    assert!(v.iter().all(|(_, n)| n == "p_since"), "{v:?}");
    let mut pushed = good.clone();
    pushed[7].force_n = 12.0;
    assert_eq!(own(run(&set, &tree, &pushed)), vec![(7, "p_never".into())]);
    // Held needs the duration: conjoined only from 1.2 s, holding from 1.5 s (0.3 s later).
    let mut recent = good.clone();
    for x in recent.iter_mut().take(12) {
        x.conjoined = false;
    }
    let v = own(run(&set, &tree, &recent));
    assert!(v.contains(&(15, "p_held".into())), "{v:?}");
    assert!(!v.contains(&(17, "p_held".into())), "{v:?}"); // 0.5 s after 1.2 s
}

/// A seeded bug: a task mutant (tests/verify_mutants/) run in the simulator with a scenario,
/// and the properties the run-time monitor must report.
fn monitored(task: &str, scenario: Scenario) -> Vec<String> {
    let mut r = SimRun::new(&root().join(task), scenario, &RunOptions::moca(root()))
        .unwrap_or_else(|e| panic!("{task}: {e}"));
    while !r.done() {
        r.step();
    }
    r.summary()
        .property_violations
        .into_iter()
        .map(|v| v.name)
        .collect()
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&root().join("tasks").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_monitor_catches_the_seeded_bugs_in_the_simulator() {
    let carry = || scenario("co_carry.scenario.ron");
    for (task, sc, want) in [
        (
            "tests/verify_mutants/unclamp_before_release.ron",
            carry(),
            vec!["no_unclamp_while_holding", "released_before_unclamp"],
        ),
        (
            "tests/verify_mutants/reach_with_base_priority.ron",
            carry(),
            vec!["base_priority_only_while_holding"],
        ),
        (
            "tests/verify_mutants/grasp_delayed_after_its_cue.ron",
            carry(),
            vec!["hand_closes_at_the_cue"],
        ),
        (
            "tests/verify_mutants/screw_with_base_priority.ron",
            scenario("co_drill.scenario.ron"),
            vec!["arm_priority_while_drilling"],
        ),
        (
            "tests/verify_mutants/attempts_forced_to_fail.ron",
            carry(),
            vec!["fails_only_by_the_call_or_the_attempts"],
        ),
    ] {
        assert_eq!(monitored(task, sc), want, "{task}");
    }
    // The shipped tasks, on their scenarios: nothing.
    for (task, sc) in [
        ("tasks/co_carry.ron", "co_carry.scenario.ron"),
        ("tasks/co_drill.ron", "co_drill.scenario.ron"),
        ("tasks/co_carry_recover.ron", "co_carry.scenario.ron"),
    ] {
        assert_eq!(
            monitored(task, scenario(sc)),
            Vec::<String>::new(),
            "{task}"
        );
    }
}

#[test]
fn a_hold_on_violation_holds_the_robot() {
    // `released_before_unclamp` is `on_violation: hold`: the supervisor leaves conjoined mode at
    // once (the worker still clamped), and the conjoined follow fails.
    let mut r = SimRun::new(
        &root().join("tests/verify_mutants/unclamp_before_release.ron"),
        scenario("co_carry.scenario.ron"),
        &RunOptions::moca(root()),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut held_at = None;
    while !r.done() {
        let t = r.step();
        if held_at.is_none() && r.monitor.hold_requested() {
            held_at = Some(t.now_ns);
        }
        if let Some(h) = held_at
            && t.now_ns > h + 2_000_000
        {
            assert!(!t.verdict.mode.is_conjoined(), "{:?}", t.verdict.mode);
            assert_ne!(t.verdict.motion, MotionPermission::Free);
        }
    }
    assert!(held_at.is_some());
    let s = r.summary();
    assert_eq!(s.status, "FAILURE");
    assert!(s.property_violations.iter().any(|v| v.held));
}

#[test]
fn signal_properties_are_monitored_in_runs_and_not_claimed_by_the_model() {
    // A 30 N pull during the carry (below the clamp's 36.5 N capacity: the worker stays
    // clamped): `gentle_carry` (below 25 N) fires in the simulator.
    let mut sc = scenario("co_carry.scenario.ron");
    sc.pulls.push(PullAt {
        t_s: 20.0,
        duration_s: 0.5,
        force_n: [0.0, 30.0, 0.0],
    });
    assert_eq!(monitored("tasks/co_carry.ron", sc), vec!["gentle_carry"]);
    let mut sc = scenario("co_drill.scenario.ron");
    sc.pulls.push(PullAt {
        t_s: 20.0,
        duration_s: 0.5,
        force_n: [0.0, 0.0, -30.0],
    });
    assert_eq!(monitored("tasks/co_drill.ron", sc), vec!["steady_drilling"]);
    // The model checker has no signals: it reports them monitored only, never "holds".
    let spec = mocaman_tree::load_file(&root().join("tasks/co_carry.ron"), &Registry)
        .unwrap_or_else(|e| panic!("{e:?}"));
    let params =
        mocaman_safety::SupervisorParams::new(&mocaman_safety::SupervisorConfig::default())
            .unwrap_or_else(|e| panic!("{e}"));
    let model = mocaman_verify::Model::new(&spec, params).unwrap_or_else(|e| panic!("{e}"));
    let p = model
        .property("gentle_carry")
        .unwrap_or_else(|| panic!("gentle_carry"));
    assert!(model.monitored_only(p));
    let Some(q) = model.property("hand_closes_at_the_cue") else {
        panic!("hand_closes_at_the_cue")
    };
    assert!(!model.monitored_only(q));
    let _ = Status::Idle;
}
