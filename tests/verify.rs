//! The model checker and the static checks on the shipped tasks and on seeded bugs.
//!
//! Each file in tests/verify_mutants/ is a shipped task with one bug; its second line says what
//! must be found (`// expect: static CHECK; model PROPERTY; model PROPERTY at NODE; ...`), and
//! nothing else may be: a finding or violation that is not expected fails the test too. `at NODE`
//! names the leaf the counterexample blames: the one ticked at the step where the property breaks
//! (the last step of the shortest counterexample).

use mocaman_behaviours::Registry;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_tree::{Status, TreeSpec, load_file};
use mocaman_verify::checks::{self, Severity};
use mocaman_verify::{Model, Property, explore, trace};
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load(p: &Path) -> TreeSpec {
    match load_file(p, &Registry) {
        Ok(s) => s,
        Err(d) => panic!("{}: {:?}", p.display(), d),
    }
}

fn params() -> SupervisorParams {
    SupervisorParams::new(&SupervisorConfig::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn property(model: &Model, name: &str) -> Property {
    model
        .property(name)
        .unwrap_or_else(|| panic!("unknown property `{name}`"))
}

#[test]
fn the_shipped_tasks_verify_clean() {
    for t in ["co_carry", "co_drill", "co_carry_recover"] {
        let spec = load(&root().join(format!("tasks/{t}.ron")));
        let findings = checks::run(&spec);
        assert!(
            findings.is_empty(),
            "{t}: {:?}",
            findings.iter().map(|f| f.render(&spec)).collect::<Vec<_>>()
        );
        let model = Model::new(&spec, params()).unwrap_or_else(|e| panic!("{e}"));
        let r = explore(&model, 2_000_000);
        assert!(!r.truncated, "{t}: truncated at {} states", r.states);
        assert!(r.violations.is_empty(), "{t}: {:?}", r.violations);
        // Every node of the shipped tasks is ticked in some explored state.
        assert!(
            r.never_ticked.is_empty(),
            "{t}: never ticked {:?}",
            r.never_ticked
        );
        assert!(r.states > 100, "{t}: only {} states", r.states);
    }
}

#[test]
fn every_seeded_bug_is_caught_with_a_counterexample() {
    let dir = root().join("tests/verify_mutants");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "only {} seeded bugs", files.len());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{e}"));
        let expect = text
            .lines()
            .find_map(|l| l.strip_prefix("// expect: "))
            .unwrap_or_else(|| panic!("{}: no `// expect:` line", f.display()));
        let mut want_static: Vec<&str> = Vec::new();
        let mut want_names: Vec<&str> = Vec::new();
        let mut want_nodes: Vec<(&str, &str)> = Vec::new();
        for item in expect.split(';').map(str::trim) {
            match item.split_once(' ') {
                Some(("static", c)) => want_static.push(c),
                Some(("model", p)) => match p.split_once(" at ") {
                    Some((p, node)) => {
                        want_names.push(p);
                        want_nodes.push((p, node));
                    }
                    None => want_names.push(p),
                },
                _ => panic!("{}: bad expectation `{item}`", f.display()),
            }
        }
        let spec = load(f);
        let findings = checks::run(&spec);
        let mut got_static: Vec<&str> = findings.iter().map(|x| x.check).collect();
        got_static.sort();
        got_static.dedup();
        want_static.sort();
        assert_eq!(got_static, want_static, "{}: static findings", f.display());
        for x in &findings {
            // Every finding points into the file it is about.
            assert!(
                x.render(&spec).starts_with(&f.display().to_string()),
                "{}",
                x.render(&spec)
            );
            if x.check == "human_waits" || x.check == "unreachable" {
                assert_eq!(x.severity, Severity::Warning);
            }
        }
        let model = Model::new(&spec, params()).unwrap_or_else(|e| panic!("{e}"));
        let mut want_model: Vec<Property> =
            want_names.iter().map(|p| property(&model, p)).collect();
        let r = explore(&model, 2_000_000);
        assert!(!r.truncated, "{}", f.display());
        let mut got: Vec<Property> = r.violations.iter().map(|c| c.property).collect();
        got.sort();
        want_model.sort();
        assert_eq!(got, want_model, "{}: violated properties", f.display());
        for (p, node) in &want_nodes {
            let prop = property(&model, p);
            let cex = r
                .violations
                .iter()
                .find(|c| c.property == prop)
                .unwrap_or_else(|| panic!("{}: {p} not violated", f.display()));
            let steps = trace::replay(&model, cex);
            let ticked: Vec<&str> = steps
                .last()
                .map(|st| {
                    st.events
                        .iter()
                        .filter_map(|e| match e {
                            mocaman_tree::Event::Tick { node, .. }
                                if matches!(spec.node(*node).kind, mocaman_tree::Kind::Leaf(_)) =>
                            {
                                Some(spec.node(*node).name.as_str())
                            }
                            _ => None,
                        })
                        .collect()
                })
                .unwrap_or_default();
            assert!(
                ticked.contains(node),
                "{}: {p} breaks where {ticked:?} tick, not at `{node}`: {}",
                f.display(),
                cex.detail
            );
        }
        for cex in &r.violations {
            match cex.property {
                Property::CanComplete => {
                    // A run that does not succeed: it fails, or ends where the task cannot finish.
                    assert!(!cex.steps.is_empty(), "{}", f.display());
                    let end = trace::stuck_state(&model, cex);
                    assert_ne!(end.root, Status::Success, "{}", f.display());
                }
                Property::CanAlwaysFinish | Property::CanFinishWithoutFault => {
                    // The state it leads to cannot reach the end (without a fault): not finished,
                    // and for the second, not faulted.
                    let stuck = trace::stuck_state(&model, cex);
                    assert!(!stuck.finished(), "{}", f.display());
                    if cex.property == Property::CanFinishWithoutFault {
                        assert!(
                            !matches!(stuck.sup.mode, mocaman_safety::Mode::Fault(_)),
                            "{}",
                            f.display()
                        );
                    }
                }
                _ => {
                    assert!(!cex.steps.is_empty());
                    assert!(
                        trace::reproduces(&model, cex),
                        "{}: the counterexample of {} does not replay",
                        f.display(),
                        model.name(cex.property)
                    );
                }
            }
            // The trace renders, and drives a simulated run step for step (its replay:
            // tests/counterexamples_in_sim.rs).
            assert!(!trace::render(&model, cex).is_empty() || cex.steps.is_empty());
            assert_eq!(trace::driven(&model, cex).len(), cex.steps.len());
        }
    }
}

#[test]
fn a_shortest_counterexample_for_the_missing_release() {
    let spec = load(&root().join("tests/verify_mutants/missing_release.ron"));
    let model = Model::new(&spec, params()).unwrap_or_else(|e| panic!("{e}"));
    let r = explore(&model, 2_000_000);
    let cex = r
        .violations
        .iter()
        .find(|c| model.name(c.property) == "not_holding_at_success")
        .unwrap_or_else(|| panic!("not found"));
    // The shortest: the switch closes (its debounce), the call, the clamp, the grasp cue, the
    // hand closing (with the end of the grasp's ramp), the carry cue, the release cue, the unclamp, the 3 s hold: 9 steps. A gesture
    // counts only for the leaves already waiting when it comes, so each cue is a step of its own:
    // the clamp and the grasp cue cannot share one, nor the hand closing and the carry cue.
    assert_eq!(cex.steps.len(), 9, "{}", trace::render(&model, cex));
    let text = trace::render(&model, cex);
    assert!(text.contains("task SUCCESS"), "{text}");
    // The grasp's 1 s ramp takes its time (it succeeds at 1.02 s), then the 3 s hold.
    assert!(
        text.contains("t=    1.020 s (waited to a deadline)"),
        "{text}"
    );
    assert!(text.contains("t=    4.020 s"), "{text}");
}

#[test]
fn the_hold_longer_than_its_timeout_fails_at_the_timeout() {
    let spec = load(&root().join("tests/verify_mutants/hold_longer_than_its_timeout.ron"));
    let model = Model::new(&spec, params()).unwrap_or_else(|e| panic!("{e}"));
    let r = explore(&model, 2_000_000);
    let cex = r
        .violations
        .iter()
        .find(|c| c.property == Property::CanComplete)
        .unwrap_or_else(|| panic!("not found"));
    // The run that gets furthest: the call, the approach, then the 5 s hold under its 1 s
    // timeout, which fires at the first tick after 1 s with the hold still running.
    let text = trace::render(&model, cex);
    assert!(
        text.contains("settle_hold RUNNING, settle_hold halted; task FAILURE"),
        "{text}"
    );
    assert!(text.contains("t=    1.010 s"), "{text}");
    assert_eq!(cex.steps.len(), 3, "{text}");
}
