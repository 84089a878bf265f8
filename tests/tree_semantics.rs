//! Semantics that py_trees has no counterpart for (Delay, the threshold parallel, halts that take
//! several ticks, the halt bound), failure reasons, and the allocation-free tick. The shared
//! vocabulary is cross-checked against py_trees by tests/semantics/pytrees_crosscheck.py.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_behaviours::{Behaviour, Ctx, Driver, Registry, Snapshot, TaskGoal, build};
use mocaman_robot::Se3;
use mocaman_testkit::{CountingAllocator, allocations_during};
use mocaman_tree::{Event, Status, TreeSpec, TreeState, load_str};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

struct Run {
    spec: TreeSpec,
    state: TreeState,
    bb: mocaman_tree::Blackboard,
    leaves: Vec<Box<dyn Behaviour>>,
    cx: Ctx,
}

impl Run {
    fn new(root: &str) -> Self {
        let src = format!("Tree(name: \"t\", root: {root})");
        let spec = load_str("t.ron", &src, std::path::Path::new("."), &Registry)
            .map_err(|d| format!("{}", d[0]))
            .unwrap();
        let leaves = build(&spec).unwrap();
        Self {
            state: TreeState::new(&spec),
            bb: spec.blackboard(),
            leaves,
            cx: Ctx {
                snapshot: Snapshot::at_rest(Se3::identity(), 300.0),
                goal: TaskGoal::initial(Se3::identity()),
            },
            spec,
        }
    }
    /// Tick at `t_s`; the root status and the events as "name:STATUS" / "name:halt" / ...
    fn tick(&mut self, t_s: f64) -> (Status, Vec<String>, Option<&'static str>) {
        let mut ev: Vec<Event> = Vec::new();
        let mut d = Driver::new(&mut self.leaves, &mut self.cx);
        let r = self.state.tick(
            &self.spec,
            &mut self.bb,
            &mut d,
            (t_s * 1e9).round() as u64,
            &mut ev,
        );
        let names = ev
            .iter()
            .filter_map(|e| match e {
                Event::Tick { node, status }
                    if matches!(self.spec.node(*node).kind, mocaman_tree::Kind::Leaf(_)) =>
                {
                    Some(format!("{}:{}", self.spec.node(*node).name, status.name()))
                }
                Event::Tick { .. } => None,
                Event::Halt { node } => Some(format!("{}:halt", self.spec.node(*node).name)),
                Event::HaltPending { node } => {
                    Some(format!("{}:pending", self.spec.node(*node).name))
                }
                Event::HaltDone { node } => Some(format!("{}:halted", self.spec.node(*node).name)),
                Event::HaltOverrun { node } => {
                    Some(format!("{}:OVERRUN", self.spec.node(*node).name))
                }
            })
            .collect();
        (r.status, names, r.reason.map(|x| x.text))
    }
}

#[test]
fn delay_waits_then_ticks_the_child() {
    let mut r =
        Run::new("Delay(delay_s: 0.25, child: Script(name: \"a\", statuses: [Running, Success]))");
    assert_eq!(r.tick(0.0), (Status::Running, vec![], None));
    assert_eq!(r.tick(0.1), (Status::Running, vec![], None));
    assert_eq!(r.tick(0.2), (Status::Running, vec![], None));
    assert_eq!(r.tick(0.3).1, vec!["a:RUNNING"]);
    assert_eq!(
        r.tick(0.4),
        (Status::Success, vec!["a:SUCCESS".to_string()], None)
    );
    // A new run waits again.
    assert_eq!(r.tick(0.5), (Status::Running, vec![], None));
}

#[test]
fn threshold_parallel() {
    let kids = "Script(name: \"a\", statuses: [Running, Success]), Script(name: \"b\", statuses: [Failure]), Script(name: \"c\", statuses: [Running, Running, Success]), Script(name: \"d\", statuses: [Running])";
    // Two successes needed, two failures allowed: a succeeds at tick 2, c at tick 3; d is halted.
    let mut r = Run::new(&format!(
        "Parallel(policy: Threshold(success: 2, failure: 2), children: [{kids}])"
    ));
    assert_eq!(r.tick(0.0).0, Status::Running);
    // Completed children are not ticked again.
    assert_eq!(r.tick(0.1).1, vec!["a:SUCCESS", "c:RUNNING", "d:RUNNING"]);
    assert_eq!(
        r.tick(0.2),
        (
            Status::Success,
            vec!["c:SUCCESS".into(), "d:RUNNING".into(), "d:halt".into()],
            None
        )
    );
    // Three successes needed of four with one failed and one never succeeding: fails when unreachable.
    let kids = "Script(name: \"a\", statuses: [Success]), Script(name: \"b\", statuses: [Running, Failure]), Script(name: \"c\", statuses: [Running]), Script(name: \"d\", statuses: [Running, Running, Failure])";
    let mut r = Run::new(&format!(
        "Parallel(policy: Threshold(success: 3, failure: 3), children: [{kids}])"
    ));
    assert_eq!(r.tick(0.0).0, Status::Running);
    assert_eq!(r.tick(0.1).0, Status::Running);
    let (s, ev, why) = r.tick(0.2);
    assert_eq!(s, Status::Failure);
    assert_eq!(ev, vec!["c:RUNNING", "d:FAILURE", "c:halt"]);
    assert_eq!(why, Some("scripted failure"));
}

#[test]
fn a_slow_halt_blocks_the_tree_until_done() {
    // `hi` preempts `slow`, whose halt takes 3 ticks (done on the 3rd tick after the request, before
    // the tree runs in that tick); meanwhile the tree is not ticked.
    let mut r = Run::new(
        "Fallback(memory: false, children: [Script(name: \"hi\", statuses: [Failure, Running]), Script(name: \"slow\", statuses: [Running], halt_ticks: 3)])",
    );
    assert_eq!(r.tick(0.0).1, vec!["hi:FAILURE", "slow:RUNNING"]);
    assert_eq!(
        r.tick(0.1).1,
        vec!["hi:RUNNING", "slow:halt", "slow:pending"]
    );
    assert_eq!(r.tick(0.2), (Status::Running, vec![], None));
    assert_eq!(r.tick(0.3), (Status::Running, vec![], None));
    assert_eq!(r.tick(0.4).1, vec!["slow:halted", "hi:RUNNING"]);
}

#[test]
fn a_halt_beyond_the_manifest_bound_is_reported_and_dropped() {
    // Script's manifest allows 10 ticks; this one would take 15.
    let mut r = Run::new(
        "Fallback(memory: false, children: [Script(name: \"hi\", statuses: [Failure, Running]), Script(name: \"slow\", statuses: [Running], halt_ticks: 15)])",
    );
    r.tick(0.0);
    r.tick(0.1);
    let mut overrun_at = None;
    for k in 2..20 {
        let (_, ev, _) = r.tick(k as f64 * 0.1);
        if ev.contains(&"slow:OVERRUN".to_string()) {
            overrun_at = Some(k);
            // The tree runs again in the same tick.
            assert_eq!(ev, vec!["slow:OVERRUN", "hi:RUNNING"]);
            break;
        }
        assert!(ev.is_empty());
    }
    assert_eq!(overrun_at, Some(11));
}

#[test]
fn failure_reasons_reach_the_root() {
    let mut r = Run::new(
        "Sequence(memory: true, children: [Script(name: \"a\", statuses: [Success]), Timeout(timeout_s: 0.15, child: Script(name: \"b\", statuses: [Running]))])",
    );
    r.tick(0.0);
    r.tick(0.1);
    let (s, _, why) = r.tick(0.2);
    assert_eq!((s, why), (Status::Failure, Some("timed out")));
    let mut r = Run::new(
        "Retry(attempts: 2, child: Inverter(child: Script(name: \"a\", statuses: [Success])))",
    );
    r.tick(0.0);
    let (s, _, why) = r.tick(0.1);
    assert_eq!(
        (s, why),
        (Status::Failure, Some("inverted: the child succeeded"))
    );
    let mut r =
        Run::new("Guard(condition: IsConjoined, child: Script(name: \"a\", statuses: [Running]))");
    let (s, _, why) = r.tick(0.0);
    assert_eq!((s, why), (Status::Failure, Some("not conjoined")));
}

#[test]
fn halting_the_tree_halts_every_running_leaf_children_first() {
    let mut r = Run::new(
        "Parallel(policy: SuccessOnAll, children: [Sequence(memory: true, children: [Script(name: \"a\", statuses: [Running])]), Script(name: \"b\", statuses: [Running])])",
    );
    r.tick(0.0);
    let mut ev: Vec<Event> = Vec::new();
    let mut d = Driver::new(&mut r.leaves, &mut r.cx);
    r.state
        .halt(&r.spec, &mut r.bb, &mut d, 100_000_000, &mut ev);
    let halted: Vec<&str> = ev
        .iter()
        .filter_map(|e| {
            if let Event::Halt { node } = e {
                Some(r.spec.node(*node).name.as_str())
            } else {
                None
            }
        })
        .collect();
    assert_eq!(halted, vec!["a", "b"]);
    assert!(r.state.nodes.iter().all(|n| n.status == Status::Idle));
}

#[test]
fn scripted_ticks_do_not_allocate() {
    let mut r = Run::new(
        "Retry(attempts: 1000, child: Parallel(policy: SuccessOnOne, children: [Sequence(memory: false, children: [Script(name: \"a\", statuses: [Success, Running, Failure]), Timeout(timeout_s: 0.3, child: Script(name: \"b\", statuses: [Running]))]), Fallback(memory: true, children: [Script(name: \"c\", statuses: [Failure]), RunOnce(child: Repeat(times: 3, child: Script(name: \"d\", statuses: [Running, Success])))])]))",
    );
    for k in 0..200u64 {
        let mut d = Driver::new(&mut r.leaves, &mut r.cx);
        let (state, spec, bb) = (&mut r.state, &r.spec, &mut r.bb);
        let n = allocations_during(|| {
            state.tick(spec, bb, &mut d, k * 10_000_000, &mut ());
        });
        assert_eq!(n, 0, "tick {k} allocated");
    }
}
