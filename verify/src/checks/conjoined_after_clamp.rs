//! Conjoined behaviours only after a clamp: each `Conjoined`, `SetPriority` and `Grasp` leaf (the
//! worker leads the hand to the object while clamped) needs a `Clamp` sequenced before it, or an
//! `IsConjoined` guard above it.

use super::common::{Finding, Severity, ancestors, leaf, sequenced_before};
use mocaman_tree::{Kind, NodeId, TreeSpec};

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let is = |n: NodeId, name: &str| leaf(spec, n).is_some_and(|l| l.manifest.name == name);
    let all: Vec<NodeId> = (0..spec.nodes.len()).map(|i| NodeId(i as u16)).collect();
    let clamps: Vec<NodeId> = all.iter().copied().filter(|n| is(*n, "Clamp")).collect();
    let mut out = Vec::new();
    for n in all.iter().copied() {
        if !(is(n, "Conjoined") || is(n, "SetPriority") || is(n, "Grasp")) {
            continue;
        }
        let guarded = ancestors(spec, n).iter().any(|a| {
            matches!(spec.node(*a).kind, Kind::Guard)
                && spec
                    .node(*a)
                    .children
                    .first()
                    .is_some_and(|c| is(*c, "IsConjoined"))
        });
        if guarded || clamps.iter().any(|c| sequenced_before(spec, *c, n)) {
            continue;
        }
        out.push(Finding {
            check: "conjoined_after_clamp",
            severity: Severity::Error,
            node: n,
            message: format!(
                "`{}` is a conjoined behaviour (the worker leads it) but no `Clamp` comes before it in a sequence",
                spec.node(n).name
            ),
            help: Some(
                "put a `Clamp` before it in the same sequence, or guard it with `IsConjoined`"
                    .into(),
            ),
        });
    }
    out
}
