//! Unreachable children: a sequence's children after one that can never succeed, a fallback's
//! after one that can never fail, a guard's child whose condition can never succeed.

use super::common::{Finding, Severity};
use super::outcomes::{analyse, of};
use mocaman_tree::{Kind, NodeId, TreeSpec};

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let can = analyse(spec);
    let mut out = Vec::new();
    for (i, node) in spec.nodes.iter().enumerate() {
        let kids = &node.children;
        let blocked = match node.kind {
            Kind::Sequence { .. } => kids
                .iter()
                .position(|c| !of(&can, *c).success)
                .map(|p| (p, "can never succeed")),
            Kind::Fallback { .. } => kids
                .iter()
                .position(|c| !of(&can, *c).failure)
                .map(|p| (p, "can never fail")),
            Kind::Guard => kids
                .first()
                .filter(|c| !of(&can, **c).success)
                .map(|_| (0, "can never succeed")),
            _ => None,
        };
        if let Some((p, why)) = blocked
            && let Some(next) = kids.get(p + 1)
        {
            out.push(Finding {
                check: "unreachable",
                severity: Severity::Warning,
                node: *next,
                message: format!(
                    "`{}` is never reached: `{}` before it in `{}` {why}",
                    spec.node(*next).name,
                    spec.node(kids[p]).name,
                    spec.nodes[i].name
                ),
                help: None,
            });
        }
        let _ = NodeId(i as u16);
    }
    out
}
