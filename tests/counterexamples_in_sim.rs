//! Counterexamples end to end (issue 16): every counterexample the model checker finds for a
//! seeded bug (tests/verify_mutants/) is replayed in the simulator on the mutant
//! (`mocaman_simrun::replay`, what `mocaman verify` does), and the run-time monitor reports the
//! same property; the scenario the replay writes, loaded back and run plainly (what `mocaman run
//! TASK --scenario FILE` does), reports it too. Two counterexamples run past a property marked
//! `on_violation: hold`, which the model does not model: there the hold must fire first
//! (`HELD_FIRST`).

use mocaman_behaviours::Registry;
use mocaman_runtime::RunOptions;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_sim::Scenario;
use mocaman_simrun::SimRun;
use mocaman_tree::load_file;
use mocaman_verify::{Model, explore, trace};
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Counterexamples that run past a property marked `on_violation: hold`: the model checker does
/// not model the runtime's hold, so its trace goes on where the robot would have been held. In
/// the simulator the hold property fires first and the robot is held (mutant, the counterexample's
/// property, the hold property).
const HELD_FIRST: &[(&str, &str, &str)] = &[
    (
        "drill_put_down_after_unclamp",
        "no_autonomous_motion_holding",
        "drill_put_down_before_unclamp",
    ),
    (
        "unclamp_before_release",
        "no_autonomous_motion_holding",
        "released_before_unclamp",
    ),
];

/// The properties a plain run of `task` on `sc` reports.
fn monitored(task: &Path, sc: Scenario) -> Vec<String> {
    let mut r = SimRun::new(task, sc, &RunOptions::moca(root()))
        .unwrap_or_else(|e| panic!("{}: {e}", task.display()));
    while !r.done() {
        r.step();
    }
    r.summary()
        .property_violations
        .into_iter()
        .map(|v| v.name)
        .collect()
}

#[test]
fn every_counterexample_of_a_seeded_bug_makes_the_monitor_report_its_property() {
    let params =
        SupervisorParams::new(&SupervisorConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("tests/verify_mutants"))
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    let dump = std::env::var("MOCAMAN_CEX_DIR").ok();
    let mut replayed = 0;
    let mut held_earlier = 0;
    let mut failures = Vec::new();
    let mut table = Vec::new();
    for f in &files {
        let stem = f
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let spec = load_file(f, &Registry).unwrap_or_else(|d| panic!("{}: {d:?}", f.display()));
        let base = if spec.name == "co_drill" {
            "tasks/co_drill.scenario.ron"
        } else {
            "tasks/co_carry.scenario.ron"
        };
        let base = Scenario::load(&root().join(base)).unwrap_or_else(|e| panic!("{e}"));
        let model = Model::new(&spec, params.clone()).unwrap_or_else(|e| panic!("{e}"));
        let r = explore(&model, 2_000_000);
        for cex in r
            .violations
            .iter()
            .filter(|c| !c.property.is_reachability())
        {
            let name = model.name(cex.property).to_string();
            let rep = mocaman_simrun::replay::replay(
                f,
                &base,
                &trace::driven(&model, cex),
                &name,
                &RunOptions::moca(root()),
            )
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
            let text = ron::ser::to_string_pretty(&rep.scenario, ron::ser::PrettyConfig::default())
                .unwrap_or_else(|e| panic!("{e}"));
            if let Some(dir) = &dump {
                let _ = std::fs::write(format!("{dir}/{stem}.{name}.scenario.ron"), &text);
            }
            // The scenario file, loaded back and run plainly.
            let sc = Scenario::parse("counterexample", &text).unwrap_or_else(|e| panic!("{e}"));
            let again = monitored(f, sc);
            let hit = rep.reported.iter().any(|(p, _)| *p == name);
            let hit_again = again.contains(&name);
            table.push(format!(
                "{stem:40} {name:40} replay {hit:5} file {hit_again:5} unmatched steps {:?}",
                rep.unmatched
            ));
            let held_first = HELD_FIRST
                .iter()
                .find(|(m, p, _)| *m == stem && *p == name)
                .map(|(_, _, h)| *h);
            if let Some(h) = held_first {
                // Not reached at run time: the hold property fired, held the robot, and the
                // tree left the model's trace.
                let held = rep.reported.iter().any(|(p, held)| p == h && *held);
                if hit || !held || !again.iter().any(|p| p == h) || rep.unmatched.is_empty() {
                    failures.push(format!(
                        "{stem}: {name} was expected to be cut short by the hold of {h}: replayed {:?}, unmatched steps {:?}, file {again:?}",
                        rep.reported, rep.unmatched
                    ));
                } else {
                    held_earlier += 1;
                }
            } else if hit && hit_again && rep.unmatched.is_empty() {
                replayed += 1;
            } else {
                failures.push(format!(
                    "{stem}: the counterexample of {name} replayed: {:?} (steps the simulator did not match: {:?}); its scenario file: {again:?}\n{}",
                    rep.reported,
                    rep.unmatched,
                    trace::render(&model, cex)
                ));
            }
        }
    }
    eprintln!("{}", table.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert_eq!(held_earlier, HELD_FIRST.len());
    assert!(replayed >= 23, "only {replayed} counterexamples replayed");
}
