//! Benchmark: the run-time monitor's cost per 1 ms control step (`PropertyMonitor::observe`, the
//! frame it builds and `PropertySet::step`), on the frames of a real simulated co_carry run
//! (tasks/co_carry.ron on tasks/co_carry.scenario.ron): its properties (the library's 6 defaults
//! and the task's own: 16 in all on 2026-12-22), the same with 35 more written ones, and with none
//! (the cost of building the frame alone). Run: `cargo bench --bench monitor [-- --rounds N]`. One JSON line
//! per set.
//!
//! The frames are recorded first (one run per set: the added properties are `report` only and do
//! not change the run); then each round steps a fresh monitor through all of them, timed as a
//! whole (ns per call = the round's time / the frames), and one more round times each call alone
//! (its median and p99 include the clock's own cost, about 20-30 ns).

use mocaman_props::PropertySet;
use mocaman_runtime::RunOptions;
use mocaman_runtime::monitor::PropertyMonitor;
use mocaman_runtime::software::{Measurements, Sensed, TreeOutput};
use mocaman_safety::SupervisorParams;
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use mocaman_tree::{Blackboard, Status, TreeSpec, TreeState};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the run's monitor was handed at one step.
struct Frame {
    m: Measurements,
    s: Sensed,
    out: TreeOutput,
    tree: TreeState,
    bb: Blackboard,
    finished: bool,
}

struct Recorded {
    spec: TreeSpec,
    params: SupervisorParams,
    frames: Vec<Frame>,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("{msg}");
    std::process::exit(1)
}

/// co_carry with `extra` inserted at the head of its `properties:` list, written to a temporary
/// file (the repository's tasks are not touched).
fn co_carry_with(root: &Path, extra: &str, tag: &str) -> PathBuf {
    let src = std::fs::read_to_string(root.join("tasks/co_carry.ron")).unwrap_or_else(|e| fail(e));
    let key = "properties: [";
    let at = src
        .find(key)
        .unwrap_or_else(|| fail("co_carry.ron has no `properties: [`"))
        + key.len();
    let dir = std::env::temp_dir().join("mocaman-bench-monitor");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| fail(e));
    let path = dir.join(format!("co_carry_{tag}.ron"));
    std::fs::write(&path, format!("{}{extra}{}", &src[..at], &src[at..]))
        .unwrap_or_else(|e| fail(e));
    path
}

/// 35 properties of the shapes the library uses (a past-time state formula, a `Never`, a
/// `Within`, a `Held`, a `Since`, a `ForAtLeast`, a signal), over 18 of co_carry's nodes.
fn thirty_five() -> String {
    let nodes = [
        "approach",
        "wait_clamp",
        "reach",
        "follow_reach",
        "grasp_phase",
        "grasp_cue",
        "grasp",
        "lift",
        "follow_lift",
        "carry_cue",
        "carry",
        "follow_carry",
        "release_phase",
        "release_cue",
        "release",
        "unclamp",
        "follow_until_unclamped",
        "wait_unclamp",
    ];
    let templates = [
        "Always(Implies(Running(\"{n}\"), Once(Succeeded(\"wait_call\"))))",
        "Never(And(Running(\"{n}\"), Mode(fault)))",
        "Always(Implies(Rose(Succeeded(\"{n}\")), Within(limit_s: 0.5, holds: Not(Running(\"{n}\")))))",
        "Always(Implies(Held(duration_s: 1.0, holds: Running(\"{n}\")), Not(force_over)))",
        "Always(Implies(Running(\"{n}\"), Since(Not(Mode(fault)), Succeeded(\"wait_call\"))))",
        "Always(Implies(Rose(Running(\"{n}\")), ForAtLeast(duration_s: 0.01, holds: Not(Mode(fault)))))",
        "Always(Implies(Running(\"{n}\"), Force(below_n: 40.0)))",
    ];
    let mut out = String::new();
    for (t, tpl) in templates.iter().enumerate() {
        for i in 0..5 {
            let n = nodes[(t * 5 + i) % nodes.len()];
            out.push_str(&format!(
                "Property(name: \"bench_{t}_{i}\", doc: \"benchmark\", check: {}),\n",
                tpl.replace("{n}", n)
            ));
        }
    }
    out
}

fn record(root: &Path, task: &Path) -> Recorded {
    let scenario = Scenario::load(&root.join("tasks/co_carry.scenario.ron"))
        .unwrap_or_else(|e| fail(format!("{e:?}")));
    let mut run = SimRun::new(task, scenario, &RunOptions::moca(root))
        .unwrap_or_else(|e| fail(format!("{e}")));
    let mut frames = Vec::with_capacity(40_000);
    while !run.done() {
        run.step();
        if let Some((m, s)) = run.observed() {
            frames.push(Frame {
                m: *m,
                s: *s,
                out: run.tree.out,
                tree: run.tree.state.clone(),
                bb: run.tree.bb.clone(),
                finished: run.status != Status::Running,
            });
        }
    }
    if run.status != Status::Success {
        fail(format!("the co_carry run ended {:?}", run.status));
    }
    Recorded {
        spec: run.spec().clone(),
        params: run.supervisor_params().clone(),
        frames,
    }
}

fn observe_all(r: &Recorded, mon: &mut PropertyMonitor) {
    for f in &r.frames {
        black_box(mon.observe(
            &r.params, &r.spec, &f.tree, &f.bb, &f.m, &f.s, &f.out, f.finished,
        ));
    }
}

fn bench(name: &str, r: &Recorded, set: &PropertySet, rounds: usize) {
    let n = r.frames.len();
    // Warm-up round; its verdicts are reported.
    let mut mon = PropertyMonitor::new(set.clone());
    observe_all(r, &mut mon);
    let violated = mon.violations().len();
    let mut per_call: Vec<f64> = (0..rounds)
        .map(|_| {
            let mut mon = PropertyMonitor::new(set.clone());
            let t0 = Instant::now();
            observe_all(r, &mut mon);
            t0.elapsed().as_nanos() as f64 / n as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    let mut mon = PropertyMonitor::new(set.clone());
    let mut each: Vec<u64> = r
        .frames
        .iter()
        .map(|f| {
            let t0 = Instant::now();
            black_box(mon.observe(
                &r.params, &r.spec, &f.tree, &f.bb, &f.m, &f.s, &f.out, f.finished,
            ));
            t0.elapsed().as_nanos() as u64
        })
        .collect();
    each.sort_unstable();
    let q = |p: f64| each[((n as f64 - 1.0) * p).round() as usize];
    println!(
        "{{\"set\": \"{name}\", \"properties\": {}, \"steps\": {n}, \"rounds\": {rounds}, \"ns_per_call_median\": {:.0}, \"ns_per_call_min\": {:.0}, \"ns_per_call_max\": {:.0}, \"single_call_p50_ns\": {}, \"single_call_p99_ns\": {}, \"single_call_max_ns\": {}, \"violated\": {violated}}}",
        set.len(),
        per_call[rounds / 2],
        per_call[0],
        per_call[rounds - 1],
        q(0.5),
        q(0.99),
        each[n - 1],
    );
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut rounds = 15usize;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--rounds")
        && let Some(v) = args.get(i + 1).and_then(|v| v.parse().ok())
    {
        rounds = v;
    }
    let rounds = rounds.max(1);
    let fifteen = record(root, &root.join("tasks/co_carry.ron"));
    let set15 = mocaman_props::properties_of(&fifteen.spec).unwrap_or_else(|d| fail(&d[0]));
    let none = PropertySet::compile(Vec::new(), Vec::new(), &|_| String::new());
    bench("none (the frame alone)", &fifteen, &none, rounds);
    bench("co_carry", &fifteen, &set15, rounds);
    let fifty = record(root, &co_carry_with(root, &thirty_five(), "50"));
    let set50 = mocaman_props::properties_of(&fifty.spec).unwrap_or_else(|d| fail(&d[0]));
    bench("co_carry + 35", &fifty, &set50, rounds);
}
