//! The properties that restate the supervisor's rules can fail: with one rule switched off (the
//! `seeded-faults` feature of mocaman-safety, test builds only), the model checker finds exactly
//! the property that restates it, with a counterexample that replays.

use mocaman_behaviours::Registry;
use mocaman_safety::supervisor::seeded;
use mocaman_safety::{SupervisorConfig, SupervisorParams};
use mocaman_verify::{Model, explore, trace};
use std::path::Path;

/// co_carry, or with `then_moves` a co_carry that goes on autonomously after the unclamp (an
/// approach to the worker's wrist again: MOCA leaving for its next job).
fn violated_with(fault: u8, then_moves: bool) -> Vec<String> {
    seeded::set(fault);
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tasks"));
    let mut src =
        std::fs::read_to_string(dir.join("co_carry.ron")).unwrap_or_else(|e| panic!("{e}"));
    if then_moves {
        let end = "            Unclamp(name: \"wait_unclamp\"),\n        ]),\n";
        assert!(src.contains(end));
        src = src.replacen(
            end,
            &format!("{end}        Approach(name: \"next_job\", target: \"human_wrist\"),\n"),
            1,
        );
    }
    let spec = mocaman_tree::load_str("co_carry.ron", &src, dir, &Registry)
        .unwrap_or_else(|e| panic!("{e:?}"));
    let params =
        SupervisorParams::new(&SupervisorConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let model = Model::new(&spec, params).unwrap_or_else(|e| panic!("{e}"));
    let r = explore(&model, 2_000_000);
    assert!(!r.truncated);
    for cex in r
        .violations
        .iter()
        .filter(|c| !c.property.is_reachability())
    {
        assert!(
            trace::reproduces(&model, cex),
            "{}",
            model.name(cex.property)
        );
    }
    seeded::set(seeded::NONE);
    r.violations
        .iter()
        .filter(|c| !c.property.is_reachability())
        .map(|c| model.name(c.property).to_string())
        .collect()
}

#[test]
fn each_rule_switched_off_is_caught_by_the_property_that_restates_it() {
    assert_eq!(violated_with(seeded::NONE, false), Vec::<String>::new());
    assert_eq!(violated_with(seeded::NONE, true), Vec::<String>::new());
    // Still conjoined after the unclamp, so the final `Unclamp`'s autonomous request comes while
    // conjoined: co_carry's own `no_autonomous_request_while_conjoined` fires too.
    assert_eq!(
        violated_with(seeded::KEEP_CONJOINED_UNCLAMPED, false),
        vec![
            "never_conjoined_unclamped",
            "no_autonomous_request_while_conjoined"
        ]
    );
    assert_eq!(
        violated_with(seeded::IGNORE_FORCE_OVER, false),
        vec!["force_ends_conjoined"]
    );
    // In co_carry the task ends at the unclamp (and the runtime then holds): the rule matters to a
    // task that moves on.
    assert_eq!(
        violated_with(seeded::NO_HOLD_AFTER_CONJOINED, false),
        Vec::<String>::new()
    );
    assert_eq!(
        violated_with(seeded::NO_HOLD_AFTER_CONJOINED, true),
        vec!["no_motion_after_unclamp"]
    );
}
