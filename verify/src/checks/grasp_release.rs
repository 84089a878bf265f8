//! Every grasp is followed by a release before the task completes: each `Grasp` needs a
//! `Release` sequenced after it (their nearest common ancestor a `Sequence`, the release's branch
//! later). What happens when the task fails while holding is the runtime's safe stop; the model
//! checker's `not_holding_at_success` decides the exact question.

use super::common::{Finding, Severity, leaf, sequenced_before};
use mocaman_tree::{Kind, NodeId, TreeSpec};

fn named(spec: &TreeSpec, name: &str) -> Vec<NodeId> {
    (0..spec.nodes.len())
        .map(|i| NodeId(i as u16))
        .filter(|n| {
            matches!(spec.node(*n).kind, Kind::Leaf(_))
                && leaf(spec, *n).is_some_and(|l| l.manifest.name == name)
        })
        .collect()
}

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let releases = named(spec, "Release");
    named(spec, "Grasp")
        .into_iter()
        .filter(|g| !releases.iter().any(|r| sequenced_before(spec, *g, *r)))
        .map(|g| Finding {
            check: "grasp_release",
            severity: Severity::Error,
            node: g,
            message: format!(
                "`{}` closes the hand but no `Release` follows it in a sequence: the task can complete holding the object",
                spec.node(g).name
            ),
            help: Some("add a `Release` after it in the same sequence".into()),
        })
        .collect()
}
