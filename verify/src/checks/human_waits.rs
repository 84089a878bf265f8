//! Every wait on the worker ends: a leaf whose contract waits on a gesture or on the clamp switch
//! needs a `Timeout` above it, or a sibling branch of a `Parallel` above it that ends by itself
//! (can fail, e.g. `Conjoined` when the worker unclamps), or a documented reason (`untimed:
//! "..."` on the leaf).

use super::common::{Finding, Severity, ancestors, leaf, leaves_under};
use super::outcomes::{Can, analyse, of};
use mocaman_behaviours::contract::{Fact, Rule};
use mocaman_behaviours::contract_of;
use mocaman_tree::{Kind, NodeId, TreeSpec};

fn waits_on_human(spec: &TreeSpec, n: NodeId) -> bool {
    let Some(l) = leaf(spec, n) else { return false };
    let Some(c) = contract_of(l.manifest.name) else {
        return false;
    };
    let human = |f: &&Fact| {
        matches!(
            f,
            Fact::GestureArrived | Fact::ClampClosed | Fact::ClampOpen
        )
    };
    c.on_tick.iter().any(|x| x.when.iter().any(|f| human(&f)))
        || c.success.iter().any(|r| {
            let (Rule::Must(f) | Rule::May(f)) = r;
            f.iter().any(|f| human(&f))
        })
}

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let can: Vec<Can> = analyse(spec);
    let mut out = Vec::new();
    for i in 0..spec.nodes.len() {
        let n = NodeId(i as u16);
        if !waits_on_human(spec, n) {
            continue;
        }
        if leaf(spec, n).is_some_and(|l| l.untimed.is_some()) {
            continue;
        }
        let chain = {
            let mut c = vec![n];
            c.extend(ancestors(spec, n));
            c
        };
        let bounded = chain.windows(2).any(|w| {
            let (below, a) = (w[0], w[1]);
            match spec.node(a).kind {
                Kind::Timeout { .. } => true,
                Kind::Parallel(_) => spec.node(a).children.iter().any(|s| {
                    *s != below
                        && of(&can, *s).failure
                        && !leaves_under(spec, *s)
                            .iter()
                            .any(|x| waits_on_human(spec, *x))
                }),
                _ => false,
            }
        });
        if !bounded {
            out.push(Finding {
                check: "human_waits",
                severity: Severity::Warning,
                node: n,
                message: format!(
                    "`{}` waits on the worker with no timeout and nothing that ends the wait",
                    spec.node(n).name
                ),
                help: Some("put it under a `Timeout`, or say why not: `untimed: \"...\"`".into()),
            });
        }
    }
    out
}
