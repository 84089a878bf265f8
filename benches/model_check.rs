//! Benchmark: the model checker on every shipped task (states, transitions, time, states per
//! second), and how the state count grows with tree size on generated trees of about 10 to 200
//! nodes. Run: `cargo bench --bench model_check`. One JSON line per tree.
//!
//! Each shipped task is checked three ways, side by side: with its properties (the library's
//! defaults and the task file's own, as `mocaman verify` checks it), with the defaults only (the
//! task file's `properties:` left out), and with no written property (the reachability search
//! alone: the model's state then holds no property memory).
//!
//! A generated tree is a task of the paper's shape: the call (with a timeout), the approach, the
//! clamp (with a timeout), `k` conjoined phases, each a `Parallel` of a `Conjoined` follow and a
//! sequence of two gesture waits (a cue, then a confirmation; base and arm priority alternate),
//! a grasp phase and a release phase, and the unclamp. Each phase adds 5 nodes.

use mocaman_behaviours::Registry;
use mocaman_props::PropertySet;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_verify::{Model, explore};
use std::path::Path;

fn generated(k: usize) -> String {
    let gestures = ["wave_in", "wave_out", "fingers_spread"];
    let mut phases = String::new();
    for i in 0..k {
        let (a, b) = (gestures[i % 3], gestures[(i + 1) % 3]);
        let prio = if i % 2 == 0 { "arm" } else { "base" };
        phases.push_str(&format!(
            "Parallel(name: \"phase{i}\", policy: SuccessOnOne, children: [
                Conjoined(name: \"follow{i}\", priority: {prio}),
                Sequence(name: \"cues{i}\", memory: true, children: [
                    WaitGesture(name: \"cue{i}\", gesture: {a}),
                    WaitGesture(name: \"confirm{i}\", gesture: {b}),
                ]),
            ]),\n"
        ));
    }
    format!(
        r#"Tree(name: "generated_{k}", blackboard: {{"human_wrist": Pose(external: "human_wrist")}},
root: Sequence(name: "task", memory: true, children: [
    Timeout(timeout_s: 120.0, child: WaitGesture(name: "call", gesture: double_tap)),
    Approach(name: "approach", target: "human_wrist"),
    Timeout(timeout_s: 60.0, child: Clamp(name: "clamp", priority: arm)),
    {phases}
    Parallel(name: "grasping", policy: SuccessOnOne, children: [
        Conjoined(name: "follow_grasp", priority: arm),
        Sequence(memory: true, children: [WaitGesture(gesture: fist), Grasp()]),
    ]),
    Parallel(name: "releasing", policy: SuccessOnOne, children: [
        Conjoined(name: "follow_release", priority: base),
        Sequence(memory: true, children: [WaitGesture(gesture: fist), Release()]),
    ]),
    Parallel(name: "unclamp", policy: SuccessOnAll, children: [
        Conjoined(name: "follow_until_unclamped", priority: base, on_unclamp: success),
        Unclamp(),
    ]),
]))"#
    )
}

/// Which written properties the model checks.
#[derive(Clone, Copy)]
enum Props {
    /// The task's (the defaults and the task file's).
    Task,
    /// The library's defaults only.
    Defaults,
    /// None.
    None,
}

fn report(name: &str, spec: &mocaman_tree::TreeSpec, props: Props) {
    let params = match SupervisorParams::new(&SupervisorConfig::default()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1)
        }
    };
    let mut defaults_only = spec.clone();
    defaults_only.properties = None;
    let (spec, label) = match props {
        Props::Task => (spec, "task"),
        Props::Defaults => (&defaults_only, "defaults"),
        Props::None => (spec, "none"),
    };
    let mut model = match Model::new(spec, params) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1)
        }
    };
    if let Props::None = props {
        model.props = PropertySet::compile(Vec::new(), Vec::new(), &|_| String::new());
    }
    let r = explore(&model, 5_000_000);
    println!(
        "{{\"tree\": \"{name}\", \"properties\": \"{label}\", \"written\": {}, \"nodes\": {}, \"states\": {}, \"transitions\": {}, \"steps\": {}, \"seconds\": {:.3}, \"states_per_s\": {:.0}, \"violations\": {}, \"truncated\": {}}}",
        model.props.len(),
        spec.nodes.len(),
        r.states,
        r.transitions,
        r.steps_computed,
        r.seconds,
        r.states as f64 / r.seconds.max(1e-9),
        r.violations.len(),
        r.truncated
    );
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for t in ["co_carry", "co_drill", "co_carry_recover"] {
        let p = root.join(format!("tasks/{t}.ron"));
        match mocaman_tree::load_file(&p, &Registry) {
            Ok(spec) => {
                for p in [Props::Task, Props::Defaults, Props::None] {
                    report(t, &spec, p);
                }
            }
            Err(d) => eprintln!("{}", d[0]),
        }
    }
    for k in [0usize, 2, 5, 10, 20, 38] {
        let src = generated(k);
        match mocaman_tree::load_str("generated.ron", &src, root, &Registry) {
            Ok(spec) => report(&spec.name.clone(), &spec, Props::Task),
            Err(d) => eprintln!("{}", d[0]),
        }
    }
}
