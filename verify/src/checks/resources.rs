//! No two leaves that can run at the same time command the same resource (arm/base reference,
//! priority, stiffness, hand, mode): the manifests' `resources`, over every pair of leaves under
//! different children of a `Parallel`.

use super::{Finding, Severity, concurrent_pairs, leaf};
use mocaman_tree::TreeSpec;

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let mut out = Vec::new();
    for (par, a, b) in concurrent_pairs(spec) {
        let (Some(la), Some(lb)) = (leaf(spec, a), leaf(spec, b)) else {
            continue;
        };
        for r in la.manifest.resources {
            if lb.manifest.resources.contains(r) {
                out.push(Finding {
                    check: "resources",
                    severity: Severity::Error,
                    node: b,
                    message: format!(
                        "`{}` and `{}` (at {}) can run at the same time under parallel `{}` and both command `{r}`",
                        spec.node(b).name,
                        spec.node(a).name,
                        spec.location(a),
                        spec.node(par).name
                    ),
                    help: Some(
                        "run them one after the other (a Sequence), or give the resource to one of them"
                            .into(),
                    ),
                });
            }
        }
    }
    out
}
