//! Nodes: resolving a node's name, the control nodes and their children (sequences,
//! fallbacks, parallels).

use crate::spec::{Kind, NodeId, NodeSpec, Origin, ParallelPolicy};
use mocaman_input::diag::{did_you_mean, unit_mismatch};
use mocaman_input::ron_reader::{Field, Spanned, Val};

use super::{
    At, CONTROL_NODES, Fields, Loader, MAX_NODES, MAX_TREE_DEPTH, SYNONYMS, Scope, fields_pos,
    fmt_num,
};

impl<'c> Loader<'c> {
    pub(super) fn push_node(
        &mut self,
        kind: Kind,
        name: String,
        parent: Option<NodeId>,
        origin: Origin,
    ) -> Option<NodeId> {
        if self.nodes.len() >= MAX_NODES {
            // Not reached: `node` counts every node before it is pushed.
            self.stopped = true;
            return None;
        }
        self.nodes.push(NodeSpec {
            kind,
            name,
            children: Vec::new(),
            parent,
            origin,
        });
        Some(NodeId((self.nodes.len() - 1) as u16))
    }

    /// Give the node `id`, pushed as a placeholder before its children, its kind and children.
    pub(super) fn complete(
        &mut self,
        id: NodeId,
        kind: Kind,
        children: Vec<NodeId>,
    ) -> Option<NodeId> {
        let n = &mut self.nodes[id.0 as usize];
        n.kind = kind;
        n.children = children;
        Some(id)
    }

    /// Resolve `Param("x")` to the value bound in this scope.
    pub(super) fn resolve(&mut self, scope: &Scope, v: &Spanned) -> Option<(Spanned, u16)> {
        if let Val::NamedTuple(n, items) = &v.value
            && n == "Param"
        {
            {
                let Some(Spanned {
                    value: Val::Str(p), ..
                }) = items.first()
                else {
                    self.error(scope.file, v.pos, "write `Param(\"name\")`");
                    return None;
                };
                return match scope.params.get(p) {
                    Some(b) => Some((b.value.clone(), b.file)),
                    None => {
                        let help = did_you_mean(p, scope.params.keys().map(String::as_str));
                        self.error_help(
                            scope.file,
                            v.pos,
                            format!("no parameter `{p}` is declared in this tree's `params`"),
                            help,
                        );
                        None
                    }
                };
            }
        }
        Some((v.clone(), scope.file))
    }

    /// Load a node and its children. Every node met counts against [`MAX_NODES`] at once, so
    /// that an expansion that would exceed it stops there.
    pub(super) fn node(
        &mut self,
        v: &Spanned,
        scope: &Scope,
        parent: Option<NodeId>,
    ) -> Option<NodeId> {
        if self.stopped {
            return None;
        }
        self.visited += 1;
        if self.visited > MAX_NODES {
            self.stopped = true;
            let d = self
                .diag(scope.file, v.pos, format!("the tree has more than {MAX_NODES} nodes (counted while its subtrees are expanded)"))
                .help("a subtree included several times, directly or through other subtrees, multiplies its nodes");
            self.diags.push(d);
            return None;
        }
        if self.depth >= MAX_TREE_DEPTH {
            self.error_help(
                scope.file,
                v.pos,
                format!(
                    "nodes nested deeper than {MAX_TREE_DEPTH} levels (counted across subtrees)"
                ),
                Some("flatten the tree: a sequence of sequences is one sequence".into()),
            );
            return None;
        }
        self.depth += 1;
        let r = self.node_inner(v, scope, parent);
        self.depth -= 1;
        r
    }

    pub(super) fn node_inner(
        &mut self,
        v: &Spanned,
        scope: &Scope,
        parent: Option<NodeId>,
    ) -> Option<NodeId> {
        let file = scope.file;
        let (kind, fields): (&str, &[Field]) = match &v.value {
            Val::Struct(k, f) => (k, f),
            Val::Ident(k) => (k, &[]),
            Val::NamedTuple(k, items) if items.is_empty() => (k, &[]),
            Val::NamedTuple(k, _) => {
                self.error_help(
                    file,
                    v.pos,
                    format!("`{k}(...)` needs named fields"),
                    Some(format!("write `{k}(field: value, ...)`")),
                );
                return None;
            }
            other => {
                self.error(
                    file,
                    v.pos,
                    format!(
                        "expected a node (`Name(field: value, ...)`), found {}",
                        other.kind()
                    ),
                );
                return None;
            }
        };
        let mut f = Fields::new(fields);
        let given_name = match f.take("name") {
            Some(Spanned {
                value: Val::Str(s), ..
            }) => Some(s.clone()),
            Some(s) => {
                self.error(
                    file,
                    s.pos,
                    format!("`name` takes a string, found {}", s.value.kind()),
                );
                None
            }
            None => None,
        };
        let origin = Origin { file, pos: v.pos };
        if let Some(n) = &given_name
            && self.cat.manifest(kind).is_some()
        {
            let npos = fields_pos(&f, "name").unwrap_or(v.pos);
            match self.leaf_names.get(&(scope.instance, n.clone())) {
                Some((ffile, fpos)) => {
                    let first = (*ffile, *fpos);
                    let d = self
                        .twice(file, npos, format!("leaf name `{n}`"), first)
                        .help("scripts, traces and recordings name leaves: give each leaf its own `name:`");
                    self.diags.push(d);
                }
                None => {
                    self.leaf_names
                        .insert((scope.instance, n.clone()), (file, npos));
                }
            }
        }
        let at = At {
            scope,
            parent,
            origin,
            name: given_name.unwrap_or_else(|| kind.to_string()),
        };
        let r = match kind {
            "Sequence" | "Fallback" => self.composite(kind, &mut f, at),
            "Parallel" => self.parallel(&mut f, at),
            "Inverter" | "ForceSuccess" | "ForceFailure" | "Retry" | "Repeat" | "Timeout"
            | "Delay" | "RunOnce" => self.decorator(kind, &mut f, at),
            "Guard" => self.guard(&mut f, at),
            "Subtree" => return self.subtree(&mut f, scope, parent, origin),
            _ => match self.cat.manifest(kind) {
                Some(m) => self.leaf(m, &mut f, at),
                None => {
                    let help = match SYNONYMS.iter().find(|s| s.0 == kind) {
                        Some((_, instead)) => Some(format!("here that is `{instead}`")),
                        None => did_you_mean(
                            kind,
                            CONTROL_NODES
                                .iter()
                                .copied()
                                .chain(self.cat.manifests().iter().map(|m| m.name)),
                        )
                        .or(Some("`mocaman nodes` lists every node".into())),
                    };
                    self.error_help(file, v.pos, format!("unknown node `{kind}`"), help);
                    return None;
                }
            },
        };
        let allowed = self.allowed_fields(kind);
        for (n, p) in f.unused() {
            let mut help = did_you_mean(&n, allowed.iter().map(String::as_str));
            let names: Vec<&str> = allowed.iter().map(String::as_str).collect();
            if let Some((meant, factor)) = unit_mismatch(&n, names) {
                let val = fields
                    .iter()
                    .find(|x| x.name == n)
                    .and_then(|x| match x.value.value {
                        Val::Int(i) => Some(i as f64),
                        Val::Float(f) => Some(f),
                        _ => None,
                    });
                help = Some(match val {
                    Some(x) => format!(
                        "`{kind}` takes `{meant}` in SI units: write `{meant}: {}`",
                        fmt_num(x * factor)
                    ),
                    None => format!("`{kind}` takes `{meant}` in SI units"),
                });
            }
            if help.is_none() && (n == "children" || n == "child") {
                help = Some(if n == "children" {
                    format!("`{kind}` takes one `child`, not a list")
                } else {
                    format!("`{kind}` takes a list: `children: [...]`")
                });
            }
            self.error_help(file, p, format!("`{kind}` has no field `{n}`"), help);
        }
        r
    }

    pub(super) fn allowed_fields(&self, kind: &str) -> Vec<String> {
        let v: &[&str] = match kind {
            "Sequence" | "Fallback" => &["name", "memory", "children"],
            "Parallel" => &["name", "policy", "synchronise", "children"],
            "Inverter" | "ForceSuccess" | "ForceFailure" => &["name", "child"],
            "Retry" => &["name", "attempts", "child"],
            "Repeat" => &["name", "times", "child"],
            "Timeout" => &["name", "timeout_s", "child"],
            "Delay" => &["name", "delay_s", "child"],
            "RunOnce" => &["name", "on", "child"],
            "Guard" => &["name", "condition", "child"],
            _ => {
                let mut out = vec!["name".to_string(), "untimed".to_string()];
                if let Some(m) = self.cat.manifest(kind) {
                    out.extend(m.params.iter().map(|p| p.name.to_string()));
                    out.extend(m.ports.iter().map(|p| p.name.to_string()));
                }
                return out;
            }
        };
        v.iter().map(|s| s.to_string()).collect()
    }

    pub(super) fn required_bool(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        help: &str,
    ) -> Option<bool> {
        match f.take(field) {
            None => {
                self.error_help(
                    origin.file,
                    origin.pos,
                    format!("`{kind}` needs `{field}`"),
                    Some(help.to_string()),
                );
                None
            }
            Some(v) => {
                let (v, file) = self.resolve(scope, v)?;
                match v.value {
                    Val::Bool(b) => Some(b),
                    other => {
                        self.error(
                            file,
                            v.pos,
                            format!("`{field}` takes `true` or `false`, found {}", other.kind()),
                        );
                        None
                    }
                }
            }
        }
    }

    pub(super) fn children(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        id: Option<NodeId>,
    ) -> Option<Vec<NodeId>> {
        let Some(c) = f.take("children") else {
            let help = if f.take("child").is_some() {
                format!("`{kind}` takes a list: `children: [...]`")
            } else {
                "add `children: [...]`".into()
            };
            self.error_help(
                origin.file,
                origin.pos,
                format!("`{kind}` needs `children`"),
                Some(help),
            );
            return None;
        };
        let Val::List(items) = &c.value else {
            self.error(
                origin.file,
                c.pos,
                format!("`children` takes a list `[...]`, found {}", c.value.kind()),
            );
            return None;
        };
        if items.is_empty() {
            self.error_help(
                origin.file,
                c.pos,
                format!("`{kind}` has no children"),
                Some("give it at least one child".into()),
            );
            return None;
        }
        let mut out = Vec::new();
        let mut ok = true;
        for it in items {
            if self.stopped {
                return None;
            }
            match self.node(it, scope, id) {
                Some(n) => out.push(n),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    pub(super) fn composite(&mut self, kind: &str, f: &mut Fields, at: At) -> Option<NodeId> {
        let (scope, parent, origin, name) = at.parts();
        let memory = self.required_bool(
            f,
            scope,
            origin,
            kind,
            "memory",
            "say whether it resumes at the running child (`memory: true`) or re-checks earlier children every tick (`memory: false`)",
        );
        let placeholder = if kind == "Sequence" {
            Kind::Sequence { memory: false }
        } else {
            Kind::Fallback { memory: false }
        };
        let id = self.push_node(placeholder, name, parent, origin);
        let children = self.children(f, scope, origin, kind, id);
        let (id, memory, children) = (id?, memory?, children?);
        let k = if kind == "Sequence" {
            Kind::Sequence { memory }
        } else {
            Kind::Fallback { memory }
        };
        self.complete(id, k, children)
    }

    pub(super) fn parallel(&mut self, f: &mut Fields, at: At) -> Option<NodeId> {
        let (scope, parent, origin, name) = at.parts();
        let file = origin.file;
        let policy_v = f.take("policy").cloned();
        let sync_v = f.take("synchronise").cloned();
        let id = self.push_node(
            Kind::Parallel(ParallelPolicy::SuccessOnOne),
            name,
            parent,
            origin,
        );
        let children = self.children(f, scope, origin, "Parallel", id);
        let n = children.as_ref().map(|c| c.len()).unwrap_or(0);
        let sync = match &sync_v {
            None => None,
            Some(s) => match s.value {
                Val::Bool(b) => Some(b),
                ref other => {
                    self.error(
                        file,
                        s.pos,
                        format!(
                            "`synchronise` takes `true` or `false`, found {}",
                            other.kind()
                        ),
                    );
                    return None;
                }
            },
        };
        let policy = match &policy_v {
            None => {
                self.error_help(file, origin.pos, "`Parallel` needs `policy`", Some("`policy: SuccessOnAll`, `policy: SuccessOnOne` or `policy: Threshold(success: n, failure: m)`".into()));
                None
            }
            Some(p) => match &p.value {
                Val::Ident(s) if s == "SuccessOnAll" => Some(ParallelPolicy::SuccessOnAll {
                    synchronise: sync.unwrap_or(true),
                }),
                Val::Ident(s) if s == "SuccessOnOne" => {
                    if let Some(s) = &sync_v {
                        self.error(file, s.pos, "`synchronise` applies to `SuccessOnAll` only");
                    }
                    Some(ParallelPolicy::SuccessOnOne)
                }
                Val::Struct(s, tf) if s == "Threshold" => {
                    let mut tf = Fields::new(tf);
                    let mut get = |l: &mut Self, k: &str| match tf.take(k) {
                        Some(Spanned {
                            value: Val::Int(i),
                            pos,
                        }) => {
                            if *i < 1 || (n > 0 && *i as usize > n) {
                                l.error(
                                    file,
                                    *pos,
                                    format!("`{k}` must be in [1, {n}] (the number of children)"),
                                );
                                None
                            } else {
                                Some(*i as u16)
                            }
                        }
                        Some(o) => {
                            l.error(file, o.pos, format!("`{k}` takes an integer"));
                            None
                        }
                        None => {
                            l.error(file, p.pos, format!("`Threshold` needs `{k}`"));
                            None
                        }
                    };
                    let s = get(self, "success");
                    let fl = get(self, "failure");
                    for (u, up) in tf.unused() {
                        self.error(
                            file,
                            up,
                            format!(
                                "`Threshold` has no field `{u}` (it has `success` and `failure`)"
                            ),
                        );
                    }
                    if let Some(s) = &sync_v {
                        self.error(file, s.pos, "`synchronise` applies to `SuccessOnAll` only (a threshold parallel never re-ticks completed children)");
                    }
                    Some(ParallelPolicy::Threshold {
                        success: s?,
                        failure: fl?,
                    })
                }
                Val::Ident(s) | Val::Struct(s, _) | Val::NamedTuple(s, _) => {
                    let help = did_you_mean(s, ["SuccessOnAll", "SuccessOnOne", "Threshold"]);
                    self.error_help(file, p.pos, format!("unknown parallel policy `{s}`"), help);
                    None
                }
                other => {
                    self.error(
                        file,
                        p.pos,
                        format!("`policy` takes a policy name, found {}", other.kind()),
                    );
                    None
                }
            },
        };
        let (id, policy, children) = (id?, policy?, children?);
        self.complete(id, Kind::Parallel(policy), children)
    }

    pub(super) fn one_child(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        id: Option<NodeId>,
    ) -> Option<NodeId> {
        match f.take(field) {
            Some(c) => {
                if let Val::List(_) = c.value {
                    self.error_help(
                        origin.file,
                        c.pos,
                        format!("`{kind}` takes one `{field}`, found a list"),
                        Some("put the children under a `Sequence` or `Parallel`".into()),
                    );
                    return None;
                }
                self.node(c, scope, id)
            }
            None => {
                let help = if f.take("children").is_some() {
                    format!("`{kind}` takes one `{field}`, not `children`")
                } else {
                    format!("add `{field}: ...`")
                };
                self.error_help(
                    origin.file,
                    origin.pos,
                    format!("`{kind}` needs `{field}`"),
                    Some(help),
                );
                None
            }
        }
    }
}
