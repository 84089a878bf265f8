//! Architecture invariant: the run-time monitor (`PropertyMonitor::observe`, and
//! `PropertySet::step` inside it) allocates nothing per 1 ms step, over a whole simulated co_carry
//! run, the first violation of a property included (it copies into a buffer made at the start).
//!
//! Only the monitor is counted (the simulator and the run's statistics allocate): a copy of the
//! run's monitor is stepped, after each step of the run, with what the run's own monitor was handed
//! ([`SimRun::observed`]), and must end with the run's own verdicts.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests

use mocaman_runtime::RunOptions;
use mocaman_runtime::monitor::PropertyMonitor;
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use mocaman_testkit::{CountingAllocator, allocations_during};
use mocaman_tree::Status;
use std::path::{Path, PathBuf};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Properties the nominal co_carry run violates, one per way a check can fail: a state formula
/// (at every conjoined step), a `Within` too late, a `ForAtLeast` broken, an `Until` broken, an
/// `Eventually` pending at the end (marked `hold`: it fires as the task ends, so the run is the
/// same).
const SEEDED: &str = r#"
        Property(name: "seeded_never_conjoined", doc: "violated at every conjoined step",
            check: Never(Mode(conjoined))),
        Property(name: "seeded_within", doc: "violated 1 ms after conjoined mode starts",
            check: Always(Implies(Rose(Mode(conjoined)), Within(limit_s: 0.001, holds: holding)))),
        Property(name: "seeded_for_at_least", doc: "the grasp lasts less than 5 s",
            check: Always(Implies(Rose(Running("grasp")), ForAtLeast(duration_s: 5.0, holds: Running("grasp"))))),
        Property(name: "seeded_until", doc: "broken when conjoined mode starts",
            check: Until(Not(Mode(conjoined)), Task(succeeded))),
        Property(name: "seeded_at_the_end", doc: "pending when the task ends",
            check: Eventually(Mode(fault)), on_violation: hold),
"#;

/// co_carry with the [`SEEDED`] properties added to its own, written next to the test's files.
fn co_carry_with_seeded() -> PathBuf {
    let src = std::fs::read_to_string(root().join("tasks/co_carry.ron")).unwrap();
    let at = src.find("properties: [").expect("co_carry has properties") + "properties: [".len();
    let text = format!("{}{SEEDED}{}", &src[..at], &src[at..]);
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("co_carry_seeded_properties.ron");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_monitor_allocates_nothing_over_a_whole_co_carry_run() {
    let scenario = Scenario::load(&root().join("tasks/co_carry.scenario.ron")).unwrap();
    let mut run =
        SimRun::new(&co_carry_with_seeded(), scenario, &RunOptions::moca(root())).unwrap();
    let set = mocaman_props::properties_of(run.spec()).unwrap();
    let own = mocaman_runtime::software::load_task(&root().join("tasks/co_carry.ron"))
        .map(|spec| mocaman_props::properties_of(&spec).unwrap().len())
        .unwrap();
    assert!(own >= 15, "co_carry's properties: {own}");
    assert_eq!(set.len(), own + 5, "co_carry's properties and the 5 seeded");
    let mut copy = PropertyMonitor::new(set);
    let (mut steps, mut allocations, mut held_at) = (0u64, 0usize, None);
    while !run.done() {
        run.step();
        let (m, s) = run.observed().map(|(m, s)| (*m, *s)).unwrap();
        let finished = run.status != Status::Running;
        let params = run.supervisor_params();
        let tree = &run.tree;
        let mut held = false;
        allocations += allocations_during(|| {
            held = copy.observe(
                params,
                &tree.spec,
                &tree.state,
                &tree.bb,
                &m,
                &s,
                &tree.out,
                finished,
            );
        });
        if held {
            held_at = Some(m.now_ns);
        }
        steps += 1;
    }
    assert_eq!(run.status, Status::Success, "the nominal run succeeds");
    assert!(steps > 30_000, "a whole run: {steps} steps");
    // The copy saw what the run's monitor saw.
    let violations = copy.violations();
    assert_eq!(violations, run.monitor.violations());
    let names: Vec<&str> = violations.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "seeded_never_conjoined",
            "seeded_within",
            "seeded_for_at_least",
            "seeded_until",
            "seeded_at_the_end"
        ],
        "{violations:#?}"
    );
    assert!(violations[0].count > 1000, "{:?}", violations[0]);
    assert!(held_at.is_some() && copy.hold_requested());
    for v in &violations {
        println!(
            "{}: first at {:.3} s, {} steps: {}",
            v.name, v.first_s, v.count, v.message
        );
    }
    println!("{steps} steps, {allocations} allocations in the monitor");
    assert_eq!(
        allocations, 0,
        "allocations in {steps} steps of the monitor"
    );
}
