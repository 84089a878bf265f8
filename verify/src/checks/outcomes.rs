//! Which statuses each node can end a tick with, bottom up from the leaves' manifests and
//! contracts: the basis of the unreachable-children and wait checks.

use mocaman_behaviours::contract::{LeafFacts, Rule};
use mocaman_behaviours::contract_of;
use mocaman_tree::spec::ParallelPolicy;
use mocaman_tree::{Kind, NodeId, TreeSpec};

/// What a node can return.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Can {
    /// Running.
    pub run: bool,
    /// Success.
    pub success: bool,
    /// Failure.
    pub failure: bool,
}

fn leaf_can(spec: &TreeSpec, l: u16) -> Can {
    let Some(leaf) = spec.leaves.get(l as usize) else {
        return Can::default();
    };
    let o = leaf.manifest.outcomes;
    let facts = LeafFacts::of(leaf);
    // A rule can fire unless it needs a parameter the leaf does not have.
    let possible = |rules: &[Rule]| {
        rules.iter().any(|r| {
            let (Rule::Must(f) | Rule::May(f)) = r;
            f.iter().all(|x| facts.can_hold(*x))
        })
    };
    match contract_of(leaf.manifest.name) {
        Some(c) => Can {
            run: o.running,
            success: o.success && possible(c.success),
            failure: o.failure && possible(c.failure),
        },
        None => Can {
            run: o.running,
            success: o.success,
            failure: o.failure,
        },
    }
}

/// What every node can return, by node index.
pub fn analyse(spec: &TreeSpec) -> Vec<Can> {
    let mut can = vec![Can::default(); spec.nodes.len()];
    // Depth-first order: children come after their parent, so go backwards.
    for i in (0..spec.nodes.len()).rev() {
        let n = &spec.nodes[i];
        let k: Vec<Can> = n.children.iter().map(|c| can[c.0 as usize]).collect();
        let any = |f: fn(&Can) -> bool| k.iter().any(f);
        let all = |f: fn(&Can) -> bool| k.iter().all(f);
        let c0 = k.first().copied().unwrap_or_default();
        can[i] = match n.kind {
            Kind::Leaf(l) => leaf_can(spec, l),
            Kind::Sequence { .. } => Can {
                run: any(|c| c.run),
                success: all(|c| c.success),
                failure: any(|c| c.failure),
            },
            Kind::Fallback { .. } => Can {
                run: any(|c| c.run),
                success: any(|c| c.success),
                failure: all(|c| c.failure),
            },
            Kind::Parallel(p) => match p {
                ParallelPolicy::SuccessOnAll { .. } => Can {
                    run: true,
                    success: all(|c| c.success),
                    failure: any(|c| c.failure),
                },
                ParallelPolicy::SuccessOnOne => Can {
                    run: true,
                    success: any(|c| c.success),
                    failure: any(|c| c.failure),
                },
                ParallelPolicy::Threshold { success, .. } => {
                    let s = k.iter().filter(|c| c.success).count();
                    Can {
                        run: true,
                        success: s >= success as usize,
                        failure: any(|c| c.failure) || s < success as usize,
                    }
                }
            },
            Kind::Inverter => Can {
                run: c0.run,
                success: c0.failure,
                failure: c0.success,
            },
            Kind::ForceSuccess => Can {
                run: c0.run,
                success: c0.success || c0.failure,
                failure: false,
            },
            Kind::ForceFailure => Can {
                run: c0.run,
                success: false,
                failure: c0.success || c0.failure,
            },
            Kind::Retry { .. } => Can {
                run: c0.run || c0.failure,
                ..c0
            },
            Kind::Repeat { times } => Can {
                run: true,
                success: c0.success && times.is_some(),
                failure: c0.failure,
            },
            Kind::Timeout { .. } => Can {
                run: c0.run,
                success: c0.success,
                failure: true,
            },
            Kind::Delay { .. } => Can { run: true, ..c0 },
            Kind::RunOnce(_) => c0,
            Kind::Guard => {
                let c1 = k.get(1).copied().unwrap_or_default();
                Can {
                    run: c1.run,
                    success: c0.success && c1.success,
                    failure: c0.failure || c1.failure,
                }
            }
        };
    }
    can
}

/// What node `n` can return.
pub fn of(can: &[Can], n: NodeId) -> Can {
    can.get(n.0 as usize).copied().unwrap_or_default()
}
