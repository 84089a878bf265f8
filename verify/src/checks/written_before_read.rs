//! Every blackboard key a leaf reads is written on every path that reaches the read: by its
//! initial value, by the runtime (an external key), or by a leaf that has succeeded before it on
//! every way there. Sound across `Fallback` and `Parallel`, where the loader's check (a write
//! anywhere earlier in depth-first order) is not: a key written only in a `Fallback` branch that
//! may not run, or in a sibling branch of a `Parallel`, is not written before the read.
//!
//! What a node guarantees written when it succeeds: a leaf, its output ports; a `Sequence`, what
//! its children write; a `Fallback`, what every child that can succeed writes (only one of them
//! did); a `Parallel`, what all its children write if all must succeed, else what every child
//! that can succeed writes; `Inverter` and `ForceSuccess`, nothing (the child may have failed);
//! `Guard`, the condition's and the body's; the other decorators, their child's.

use super::common::{Finding, Severity};
use super::outcomes::{Can, analyse, of};
use mocaman_tree::manifest::Direction;
use mocaman_tree::spec::ParallelPolicy;
use mocaman_tree::{Kind, NodeId, TreeSpec};

type Keys = Vec<bool>;

/// The keys in every set (`None` for no set).
fn meet(sets: impl Iterator<Item = Keys>) -> Option<Keys> {
    sets.reduce(|a, b| a.iter().zip(&b).map(|(x, y)| *x && *y).collect())
}

struct Flow<'a> {
    spec: &'a TreeSpec,
    can: Vec<Can>,
    out: Vec<Finding>,
}

impl Flow<'_> {
    /// The keys written when `n` succeeds, given those written before it; records the reads of
    /// keys not written before.
    fn node(&mut self, n: NodeId, before: &Keys) -> Keys {
        let spec = self.spec;
        let node = spec.node(n);
        let kids = node.children.clone();
        let succeeding = |f: &Self, c: &NodeId| of(&f.can, *c).success;
        match node.kind {
            Kind::Leaf(l) => {
                let mut after = before.clone();
                let Some(leaf) = spec.leaves.get(l as usize) else {
                    return after;
                };
                for (p, k) in leaf.manifest.ports.iter().zip(&leaf.ports) {
                    let Some(k) = k else { continue };
                    let i = k.0 as usize;
                    match p.dir {
                        Direction::In if !before.get(i).copied().unwrap_or(true) => {
                            let key = spec.keys.get(i).map_or("?", |k| k.name.as_str());
                            self.out.push(Finding {
                                check: "written_before_read",
                                severity: Severity::Error,
                                node: n,
                                message: format!(
                                    "`{}` reads `{key}` (port `{}`), which is not written on every path to it: \
                                     only in a `Fallback` branch that may not run, a sibling branch of a \
                                     `Parallel`, under an `Inverter` or `ForceSuccess`, or nowhere before it",
                                    node.name, p.name
                                ),
                                help: Some(format!(
                                    "write `{key}` before the read on every path (or give it an initial value)"
                                )),
                            });
                        }
                        Direction::Out => {
                            if let Some(x) = after.get_mut(i) {
                                *x = true;
                            }
                        }
                        Direction::In => {}
                    }
                }
                after
            }
            Kind::Sequence { .. } => {
                let mut acc = before.clone();
                for c in &kids {
                    acc = self.node(*c, &acc);
                }
                acc
            }
            Kind::Fallback { .. } => {
                let all: Vec<(NodeId, Keys)> =
                    kids.iter().map(|c| (*c, self.node(*c, before))).collect();
                meet(
                    all.into_iter()
                        .filter(|(c, _)| succeeding(self, c))
                        .map(|(_, k)| k),
                )
                .unwrap_or_else(|| before.clone())
            }
            Kind::Parallel(p) => {
                let all: Vec<(NodeId, Keys)> =
                    kids.iter().map(|c| (*c, self.node(*c, before))).collect();
                if let ParallelPolicy::SuccessOnAll { .. } = p {
                    let mut acc = before.clone();
                    for (_, k) in &all {
                        for (a, x) in acc.iter_mut().zip(k) {
                            *a |= *x;
                        }
                    }
                    acc
                } else {
                    meet(
                        all.into_iter()
                            .filter(|(c, _)| succeeding(self, c))
                            .map(|(_, k)| k),
                    )
                    .unwrap_or_else(|| before.clone())
                }
            }
            Kind::Inverter | Kind::ForceSuccess | Kind::ForceFailure => {
                for c in &kids {
                    self.node(*c, before);
                }
                before.clone()
            }
            Kind::Guard => {
                let mut acc = before.clone();
                for c in &kids {
                    acc = self.node(*c, &acc);
                }
                acc
            }
            _ => match kids.first() {
                Some(c) => self.node(*c, before),
                None => before.clone(),
            },
        }
    }
}

/// The findings.
pub fn check(spec: &TreeSpec) -> Vec<Finding> {
    let initial: Keys = spec
        .keys
        .iter()
        .map(|k| k.init.is_some() || k.external.is_some())
        .collect();
    let mut f = Flow {
        spec,
        can: analyse(spec),
        out: Vec::new(),
    };
    f.node(TreeSpec::ROOT, &initial);
    f.out
}
