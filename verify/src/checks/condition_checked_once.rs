//! A condition checked once: an instantaneous condition leaf (`IsConjoined`, `CheckBool`, a
//! `ScriptCondition`) as a child of a `Sequence` with `memory: true`, followed by a sibling that
//! runs for more than one tick. The memory sequence does not tick it again while the later
//! siblings run, so it does not guard them (a guard under a memory sequence); a `Guard` does.

use super::common::{Finding, Severity, leaf};
use super::outcomes::{analyse, of};
use mocaman_tree::{Kind, TreeSpec};

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let can = analyse(spec);
    let mut out = Vec::new();
    for node in &spec.nodes {
        if !matches!(node.kind, Kind::Sequence { memory: true }) {
            continue;
        }
        for (i, c) in node.children.iter().enumerate() {
            let Some(l) = leaf(spec, *c) else { continue };
            let condition = !l.manifest.outcomes.running
                && l.manifest.outcomes.failure
                && l.manifest.resources.is_empty()
                && l.manifest
                    .ports
                    .iter()
                    .all(|p| p.dir == mocaman_tree::manifest::Direction::In);
            if !condition {
                continue;
            }
            if let Some(later) = node.children[i + 1..].iter().find(|s| of(&can, **s).run) {
                out.push(Finding {
                    check: "condition_checked_once",
                    severity: Severity::Warning,
                    node: *c,
                    message: format!(
                        "`{}` is checked once: the memory sequence `{}` does not tick it again while `{}` runs",
                        spec.node(*c).name,
                        node.name,
                        spec.node(*later).name
                    ),
                    help: Some(format!(
                        "to keep it true while `{}` runs, use `Guard(condition: ..., child: ...)`, or `memory: false`",
                        spec.node(*later).name
                    )),
                });
            }
        }
    }
    out
}
