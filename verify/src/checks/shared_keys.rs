//! No blackboard key written by leaves in two branches that can run at the same time (the
//! leaves' output ports, over every pair under different children of a `Parallel`).

use super::{Finding, Severity, concurrent_pairs, leaf};
use mocaman_tree::TreeSpec;
use mocaman_tree::manifest::Direction;

fn writes(l: &mocaman_tree::LeafSpec) -> Vec<mocaman_tree::KeyId> {
    l.manifest
        .ports
        .iter()
        .zip(&l.ports)
        .filter(|(p, _)| p.dir == Direction::Out)
        .filter_map(|(_, k)| *k)
        .collect()
}

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let mut out = Vec::new();
    for (par, a, b) in concurrent_pairs(spec) {
        let (Some(la), Some(lb)) = (leaf(spec, a), leaf(spec, b)) else {
            continue;
        };
        let wb = writes(lb);
        for k in writes(la) {
            if wb.contains(&k) {
                let name = spec.keys.get(k.0 as usize).map_or("?", |k| k.name.as_str());
                out.push(Finding {
                    check: "shared_keys",
                    severity: Severity::Error,
                    node: b,
                    message: format!(
                        "`{}` and `{}` (at {}) can run at the same time under parallel `{}` and both write key `{name}`",
                        spec.node(b).name,
                        spec.node(a).name,
                        spec.location(a),
                        spec.node(par).name
                    ),
                    help: Some("give each branch its own key".into()),
                });
            }
        }
    }
    out
}
