//! A `Timeout` above a holding phase whose `Release` lies outside it: when the timeout fires after
//! the grasp, the `Timeout` fails, the task fails with the object in the hand (and, in a conjoined
//! task, the worker clamped), and the release that would have followed never runs. One of the
//! mistakes the library knows (docs/verify.md §Library).

use super::common::{Finding, Severity, ancestors, leaf, leaves_under, sequenced_before};
use mocaman_tree::{Kind, NodeId, TreeSpec};

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let mut out = Vec::new();
    let is = |n: NodeId, name: &str| leaf(spec, n).is_some_and(|l| l.manifest.name == name);
    let releases: Vec<NodeId> = (0..spec.nodes.len())
        .map(|i| NodeId(i as u16))
        .filter(|n| is(*n, "Release"))
        .collect();
    for (i, node) in spec.nodes.iter().enumerate() {
        if !matches!(node.kind, Kind::Timeout { .. }) {
            continue;
        }
        let t = NodeId(i as u16);
        for g in leaves_under(spec, t)
            .into_iter()
            .filter(|g| is(*g, "Grasp"))
        {
            let outside = releases
                .iter()
                .find(|r| sequenced_before(spec, g, **r) && !ancestors(spec, **r).contains(&t));
            let inside = releases
                .iter()
                .any(|r| sequenced_before(spec, g, *r) && ancestors(spec, *r).contains(&t));
            if let (Some(r), false) = (outside, inside) {
                out.push(Finding {
                    check: "timeout_over_holding",
                    severity: Severity::Warning,
                    node: t,
                    message: format!(
                        "when `{}` times out after `{}` has closed the hand, the task fails with the object in the hand and the worker clamped: `{}` lies outside it and never runs",
                        node.name,
                        spec.node(g).name,
                        spec.node(*r).name
                    ),
                    help: Some(
                        "put the Timeout around the wait for the cue only, or the Release inside it"
                            .into(),
                    ),
                });
            }
        }
    }
    out
}
