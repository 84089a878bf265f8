//! What the checks share: the finding they report and the questions they ask of a tree
//! (leaves under a node, ancestors, what can run at the same time, what comes before what).

use mocaman_tree::{Kind, NodeId, TreeSpec};

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Printed; the tree still passes.
    Warning,
    /// The tree fails the check.
    Error,
}

/// One finding.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// The check's name.
    pub check: &'static str,
    /// How bad.
    pub severity: Severity,
    /// The node it is about.
    pub node: NodeId,
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: Option<String>,
}

impl Finding {
    /// `file:line:col: error[check]: message` (and `help:` on the next line).
    pub fn render(&self, spec: &TreeSpec) -> String {
        let sev = match self.severity {
            Severity::Warning => "warning",
            Severity::Error => "error",
        };
        let mut s = format!(
            "{}: {sev}[{}]: {}",
            spec.location(self.node),
            self.check,
            self.message
        );
        if let Some(h) = &self.help {
            s.push_str(&format!("\n  help: {h}"));
        }
        s
    }
}

/// The leaves under `n` (including `n`), in depth-first order.
pub fn leaves_under(spec: &TreeSpec, n: NodeId) -> Vec<NodeId> {
    let mut out = Vec::new();
    let mut stack = vec![n];
    while let Some(x) = stack.pop() {
        let node = spec.node(x);
        if matches!(node.kind, Kind::Leaf(_)) {
            out.push(x);
        }
        stack.extend(node.children.iter().rev().copied());
    }
    out
}

/// The leaf spec of a leaf node.
pub fn leaf(spec: &TreeSpec, n: NodeId) -> Option<&mocaman_tree::LeafSpec> {
    match spec.node(n).kind {
        Kind::Leaf(l) => spec.leaves.get(l as usize),
        _ => None,
    }
}

/// The ancestors of `n`, nearest first (not `n` itself).
pub fn ancestors(spec: &TreeSpec, n: NodeId) -> Vec<NodeId> {
    let mut out = Vec::new();
    let mut at = spec.node(n).parent;
    while let Some(p) = at {
        out.push(p);
        at = spec.node(p).parent;
    }
    out
}

/// Pairs of leaves that can run at the same time: under different children of a `Parallel`
/// (a guard's condition is instantaneous and never runs alongside its child). Each pair once,
/// with the parallel.
pub fn concurrent_pairs(spec: &TreeSpec) -> Vec<(NodeId, NodeId, NodeId)> {
    let mut out = Vec::new();
    for (i, node) in spec.nodes.iter().enumerate() {
        if !matches!(node.kind, Kind::Parallel(_)) {
            continue;
        }
        let groups: Vec<Vec<NodeId>> = node
            .children
            .iter()
            .map(|c| leaves_under(spec, *c))
            .collect();
        for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                for x in &groups[a] {
                    for y in &groups[b] {
                        out.push((NodeId(i as u16), *x, *y));
                    }
                }
            }
        }
    }
    out
}

/// One finding for each item (a resource commanded, a key written) that two leaves able to run at
/// the same time (see [`concurrent_pairs`]) share: `items` lists a leaf's items, `verb` says what
/// both do with it ("command", "write key").
pub fn concurrent_conflicts(
    spec: &TreeSpec,
    check: &'static str,
    items: impl Fn(&mocaman_tree::LeafSpec) -> Vec<String>,
    verb: &str,
    help: &str,
) -> Vec<Finding> {
    let mut out = Vec::new();
    for (par, a, b) in concurrent_pairs(spec) {
        let (Some(la), Some(lb)) = (leaf(spec, a), leaf(spec, b)) else {
            continue;
        };
        let ib = items(lb);
        for item in items(la).into_iter().filter(|i| ib.contains(i)) {
            out.push(Finding {
                check,
                severity: Severity::Error,
                node: b,
                message: format!(
                    "`{}` and `{}` (at {}) can run at the same time under parallel `{}` and both {verb} `{item}`",
                    spec.node(b).name,
                    spec.node(a).name,
                    spec.location(a),
                    spec.node(par).name
                ),
                help: Some(help.to_string()),
            });
        }
    }
    out
}

/// Whether `earlier` is ordered before `later` under a sequence: their nearest common ancestor is
/// a `Sequence` and `earlier`'s branch comes first.
pub fn sequenced_before(spec: &TreeSpec, earlier: NodeId, later: NodeId) -> bool {
    let mut chain_e = vec![earlier];
    chain_e.extend(ancestors(spec, earlier));
    let mut chain_l = vec![later];
    chain_l.extend(ancestors(spec, later));
    for (ie, a) in chain_e.iter().enumerate().skip(1) {
        if let Some(il) = chain_l.iter().position(|x| x == a) {
            if il == 0 {
                return false;
            }
            if !matches!(spec.node(*a).kind, Kind::Sequence { .. }) {
                return false;
            }
            let (be, bl) = (chain_e[ie - 1], chain_l[il - 1]);
            let kids = &spec.node(*a).children;
            let pe = kids.iter().position(|k| *k == be);
            let pl = kids.iter().position(|k| *k == bl);
            return matches!((pe, pl), (Some(x), Some(y)) if x < y);
        }
    }
    false
}
