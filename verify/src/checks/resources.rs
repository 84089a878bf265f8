//! No two leaves that can run at the same time command the same resource (arm/base reference,
//! priority, stiffness, hand, mode): the manifests' `resources`, over every pair of leaves under
//! different children of a `Parallel`.

use super::common::{Finding, concurrent_conflicts};
use mocaman_tree::TreeSpec;

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    concurrent_conflicts(
        spec,
        "resources",
        |l| l.manifest.resources.iter().map(|r| r.to_string()).collect(),
        "command",
        "run them one after the other (a Sequence), or give the resource to one of them",
    )
}
