//! Liveness that keeps time: leaves with durations keep them in the model, the reachability
//! properties come with traces, and a fault no longer stops time.
//!
//! - `Timeout(1 s, Hold(duration_s: 5))` cannot complete (Hold's success is at its duration, not
//!   at any tick), and the trace shows the timeout firing at 1.01 s with the hold running.
//! - `Delay(1 s, Hold(1 s))` verifies: before, after an FT dropout faulted the supervisor, the
//!   dead sensor's watchdog stayed the earliest deadline for ever, time never reached the delay's
//!   end, and `can_always_finish` reported the task stuck.
//! - `can_finish_without_fault` tells a task that ends only by a fault from one that ends.

use mocaman_behaviours::Registry;
use mocaman_safety::{Mode, SupervisorConfig, SupervisorParams};
use mocaman_tree::{Status, TreeSpec, load_str};
use mocaman_verify::search::Report;
use mocaman_verify::{Model, Property, explore, trace};
use std::path::Path;

fn spec(src: &str) -> TreeSpec {
    load_str("t.ron", src, Path::new("."), &Registry).unwrap_or_else(|d| panic!("{d:?}"))
}

fn params() -> SupervisorParams {
    SupervisorParams::new(&SupervisorConfig::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn verify(src: &str) -> (TreeSpec, Report) {
    let s = spec(src);
    let r = {
        let m = Model::new(&s, params()).unwrap_or_else(|e| panic!("{e}"));
        explore(&m, 200_000)
    };
    assert!(!r.truncated, "{src}: truncated at {} states", r.states);
    (s, r)
}

fn violated(r: &Report) -> Vec<Property> {
    r.violations.iter().map(|c| c.property).collect()
}

#[test]
fn a_hold_longer_than_its_timeout_cannot_complete_and_the_trace_shows_the_timeout() {
    let src = r#"Tree(name: "t", root: Timeout(name: "limit", timeout_s: 1.0,
        child: Hold(name: "settle", duration_s: 5.0)))"#;
    let (s, r) = verify(src);
    assert_eq!(violated(&r), vec![Property::CanComplete]);
    let m = Model::new(&s, params()).unwrap_or_else(|e| panic!("{e}"));
    let cex = &r.violations[0];
    assert!(
        !cex.steps.is_empty(),
        "a can_complete violation has a trace"
    );
    let text = trace::render(&m, cex);
    // The timeout fires at the first tick after 1 s, with the hold still running.
    assert!(text.contains("t=    1.010 s"), "{text}");
    assert!(text.contains("settle halted; task FAILURE"), "{text}");
    assert_eq!(trace::stuck_state(&m, cex).root, Status::Failure, "{text}");
}

#[test]
fn a_hold_within_its_timeout_completes() {
    for (timeout_s, hold_s) in [(5.0, 5.0), (6.0, 5.0), (1.0, 0.5)] {
        let src = format!(
            r#"Tree(name: "t", root: Timeout(name: "limit", timeout_s: {timeout_s:?},
            child: Hold(name: "settle", duration_s: {hold_s:?})))"#
        );
        let (_, r) = verify(&src);
        assert!(r.violations.is_empty(), "{src}: {:?}", r.violations);
    }
}

#[test]
fn a_grasp_ramp_longer_than_its_timeout_cannot_complete() {
    // Grasp succeeds only once its 2 s ramp has ended: under a 1 s timeout it never does.
    let src = r#"Tree(name: "t", root: Sequence(name: "s", memory: true, children: [
        Timeout(name: "limit", timeout_s: 1.0, child: Grasp(name: "g", ramp_s: 2.0)),
        Release(name: "r"),
    ]))"#;
    let (_, r) = verify(src);
    assert!(violated(&r).contains(&Property::CanComplete), "{r:?}");
    let ok = src.replace("ramp_s: 2.0", "ramp_s: 0.5");
    let (_, r) = verify(&ok);
    assert!(!violated(&r).contains(&Property::CanComplete), "{r:?}");
}

#[test]
fn a_delay_ends_after_a_fault() {
    let src = r#"Tree(name: "t", root: Delay(name: "wait", delay_s: 1.0,
        child: Hold(name: "h", duration_s: 1.0)))"#;
    let (s, r) = verify(src);
    assert!(r.violations.is_empty(), "{:?}", r.violations);
    // The model does reach a fault with the delay running, and the task still succeeds after
    // it: some successful state is faulted.
    let m = Model::new(&s, params()).unwrap_or_else(|e| panic!("{e}"));
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![m.initial()];
    let mut faulted_success = false;
    while let Some(st) = stack.pop() {
        if !seen.insert(st.clone()) || seen.len() > 10_000 {
            continue;
        }
        if st.root == Status::Success && matches!(st.sup.mode, Mode::Fault(_)) {
            faulted_success = true;
            break;
        }
        if st.finished() {
            continue;
        }
        let mut prefix = Some(Vec::new());
        while let Some(p) = prefix {
            let mut ch = mocaman_verify::model::Chooser::new(p);
            let step = m.step(&st, &mut ch, &mut ());
            prefix = ch.next();
            stack.push(step.next);
        }
    }
    assert!(faulted_success, "no faulted run reaches the delay's end");
}

#[test]
fn only_a_fault_ends_a_repeated_clamp() {
    // Clamp fails only in a fault; repeated for ever it ends only so.
    let src = r#"Tree(name: "t", root: Repeat(name: "again", times: Forever,
        child: Clamp(name: "c", priority: arm)))"#;
    let (s, r) = verify(src);
    assert_eq!(
        violated(&r),
        vec![Property::CanComplete, Property::CanFinishWithoutFault]
    );
    let m = Model::new(&s, params()).unwrap_or_else(|e| panic!("{e}"));
    for cex in &r.violations {
        let end = trace::stuck_state(&m, cex);
        match cex.property {
            // Every failure comes after a fault.
            Property::CanComplete => {
                assert_eq!(end.root, Status::Failure);
                assert!(matches!(end.sup.mode, Mode::Fault(_)));
            }
            _ => {
                assert!(!end.finished() && !matches!(end.sup.mode, Mode::Fault(_)));
            }
        }
    }
    // With a way out that is not a fault (a timeout), it can finish without one.
    let timed = r#"Tree(name: "t", root: Timeout(name: "limit", timeout_s: 5.0,
        child: Repeat(name: "again", times: Forever, child: Clamp(name: "c", priority: arm))))"#;
    let (_, r) = verify(timed);
    assert_eq!(violated(&r), vec![Property::CanComplete]);
}

#[test]
fn counters_that_change_nothing_do_not_multiply_the_states() {
    // A Repeat forever never reads its count: an instant leaf repeated beside a wait is a few
    // states, not one per repetition.
    let src = r#"Tree(name: "t", blackboard: { "b": Bool(init: false, doc: "a flag") },
        root: Parallel(name: "par", policy: SuccessOnAll, children: [
            Repeat(name: "again", times: Forever, child: SetBool(name: "set", key: "b", value: true)),
            Timeout(name: "limit", timeout_s: 10.0, child: WaitGesture(name: "w", gesture: fist)),
        ]))"#;
    let (_, r) = verify(src);
    assert!(r.states < 100, "{} states", r.states);
    // Once the gesture has come, the repeat never lets the parallel succeed, nor fail.
    assert_eq!(
        violated(&r),
        vec![
            Property::CanComplete,
            Property::CanAlwaysFinish,
            Property::CanFinishWithoutFault
        ]
    );
}
