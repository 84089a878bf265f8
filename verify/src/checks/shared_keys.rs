//! No blackboard key written by leaves in two branches that can run at the same time (the
//! leaves' output ports, over every pair under different children of a `Parallel`).

use super::common::{Finding, concurrent_conflicts};
use mocaman_tree::TreeSpec;
use mocaman_tree::manifest::Direction;

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    concurrent_conflicts(
        spec,
        "shared_keys",
        |l| {
            l.manifest
                .ports
                .iter()
                .zip(&l.ports)
                .filter(|(p, _)| p.dir == Direction::Out)
                .filter_map(|(_, k)| *k)
                .filter_map(|k| spec.keys.get(k.0 as usize).map(|k| k.name.clone()))
                .collect()
        },
        "write key",
        "give each branch its own key",
    )
}
