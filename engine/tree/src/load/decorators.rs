//! Decorators, guards and subtrees: the nodes with one child, their numeric fields, and the
//! inlining of a subtree with its parameters and remapped keys.

use crate::spec::{Kind, NodeId, Origin, RunOncePolicy};
use mocaman_input::diag::did_you_mean;
use mocaman_input::ron_reader::{Pos, Spanned, Val};
use std::path::PathBuf;

use super::{At, Fields, IncludeArgs, Loader, ParamBinding, Scope, fields_pos, fmt_num};

impl<'c> Loader<'c> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn number_field(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        min: f64,
        max: f64,
        unit: &str,
    ) -> Option<f64> {
        let Some(v) = f.take(field) else {
            self.error_help(
                origin.file,
                origin.pos,
                format!("`{kind}` needs `{field}`"),
                Some(format!("a number in [{min}, {max}] {unit}")),
            );
            return None;
        };
        let (v, file) = self.resolve(scope, v)?;
        let x = match v.value {
            Val::Int(i) => i as f64,
            Val::Float(x) => x,
            other => {
                self.error(
                    file,
                    v.pos,
                    format!("`{field}` takes a number ({unit}), found {}", other.kind()),
                );
                return None;
            }
        };
        if !(min..=max).contains(&x) {
            self.error(
                file,
                v.pos,
                format!(
                    "`{field}` = {} is out of range [{min}, {max}] {unit}",
                    fmt_num(x)
                ),
            );
            return None;
        }
        Some(x)
    }

    pub(super) fn decorator(&mut self, kind: &str, f: &mut Fields, at: At) -> Option<NodeId> {
        let (scope, parent, origin, name) = at.parts();
        let k = match kind {
            "Inverter" => Some(Kind::Inverter),
            "ForceSuccess" => Some(Kind::ForceSuccess),
            "ForceFailure" => Some(Kind::ForceFailure),
            "Retry" => self
                .number_field(f, scope, origin, kind, "attempts", 1.0, 1e6, "attempts")
                .and_then(|a| {
                    if a.fract() != 0.0 {
                        self.error(origin.file, origin.pos, "`attempts` must be a whole number");
                        None
                    } else {
                        Some(Kind::Retry { attempts: a as u32 })
                    }
                }),
            "Repeat" => match f.take("times") {
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Forever" => Some(Kind::Repeat { times: None }),
                Some(v) => {
                    let v = v.clone();
                    match self.resolve(scope, &v) {
                        Some((
                            Spanned {
                                value: Val::Int(i), ..
                            },
                            _,
                        )) if (1..=1_000_000).contains(&i) => Some(Kind::Repeat {
                            times: Some(i as u32),
                        }),
                        Some((s, file)) => {
                            self.error(file, s.pos, format!("`times` takes an integer in [1, 1000000] or `Forever`, found {}", s.value.kind()));
                            None
                        }
                        None => None,
                    }
                }
                None => {
                    self.error_help(
                        origin.file,
                        origin.pos,
                        "`Repeat` needs `times`",
                        Some("`times: 3` or `times: Forever`".into()),
                    );
                    None
                }
            },
            "Timeout" => self
                .number_field(f, scope, origin, kind, "timeout_s", 1e-3, 1e6, "s")
                .map(|s| Kind::Timeout {
                    timeout_ns: (s * 1e9).round() as u64,
                }),
            "Delay" => self
                .number_field(f, scope, origin, kind, "delay_s", 0.0, 1e6, "s")
                .map(|s| Kind::Delay {
                    delay_ns: (s * 1e9).round() as u64,
                }),
            "RunOnce" => match f.take("on") {
                None => Some(Kind::RunOnce(RunOncePolicy::Completion)),
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Completion" => Some(Kind::RunOnce(RunOncePolicy::Completion)),
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Success" => Some(Kind::RunOnce(RunOncePolicy::Success)),
                Some(v) => {
                    self.error(origin.file, v.pos, "`on` takes `Completion` or `Success`");
                    None
                }
            },
            _ => None,
        };
        let id = self.push_node(k.unwrap_or(Kind::Inverter), name, parent, origin);
        let child = self.one_child(f, scope, origin, kind, "child", id);
        let (id, k, child) = (id?, k?, child?);
        self.complete(id, k, vec![child])
    }

    pub(super) fn guard(&mut self, f: &mut Fields, at: At) -> Option<NodeId> {
        let (scope, parent, origin, name) = at.parts();
        let id = self.push_node(Kind::Guard, name, parent, origin);
        let cond = self.one_child(f, scope, origin, "Guard", "condition", id);
        let child = self.one_child(f, scope, origin, "Guard", "child", id);
        let (id, cond, child) = (id?, cond?, child?);
        self.complete(id, Kind::Guard, vec![cond, child])
    }

    pub(super) fn subtree(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
    ) -> Option<NodeId> {
        let file = origin.file;
        let path = match f.take("file") {
            Some(Spanned {
                value: Val::Str(p), ..
            }) => PathBuf::from(p),
            Some(o) => {
                self.error(
                    file,
                    o.pos,
                    format!("`file` takes a path string, found {}", o.value.kind()),
                );
                return None;
            }
            None => {
                self.error_help(
                    file,
                    origin.pos,
                    "`Subtree` needs `file`",
                    Some("`Subtree(file: \"subtrees/engage.ron\")`, relative to this file".into()),
                );
                return None;
            }
        };
        let at_pos = fields_pos(f, "file").unwrap_or(origin.pos);
        let mut params: Vec<(String, ParamBinding, Pos)> = Vec::new();
        if let Some(p) = f.take("params").cloned() {
            match &p.value {
                Val::Map(entries) => {
                    for (k, v) in entries {
                        match &k.value {
                            Val::Str(name) => {
                                if let Some(first) = params.iter().find(|p| &p.0 == name) {
                                    let d = self.twice(
                                        file,
                                        k.pos,
                                        format!("parameter `{name}`"),
                                        (file, first.2),
                                    );
                                    self.diags.push(d);
                                    continue;
                                }
                                if let Some((val, vfile)) = self.resolve(scope, v) {
                                    params.push((
                                        name.clone(),
                                        ParamBinding {
                                            value: val,
                                            file: vfile,
                                        },
                                        k.pos,
                                    ));
                                }
                            }
                            _ => self.error(file, k.pos, "parameter names are strings"),
                        }
                    }
                }
                other => self.error(
                    file,
                    p.pos,
                    format!("`params` takes a map, found {}", other.kind()),
                ),
            }
        }
        let mut remap = Vec::new();
        if let Some(r) = f.take("remap").cloned() {
            match &r.value {
                Val::Map(entries) => {
                    let mut seen: Vec<(String, Pos)> = Vec::new();
                    for (k, v) in entries {
                        let (Val::Str(inner), Val::Str(outer)) = (&k.value, &v.value) else {
                            self.error(file, k.pos, "`remap` maps the subtree's key to this tree's key: `{\"target\": \"human_wrist\"}`");
                            continue;
                        };
                        if let Some((_, first)) = seen.iter().find(|r| &r.0 == inner) {
                            let d = self.twice(
                                file,
                                k.pos,
                                format!("remap of `{inner}`"),
                                (file, *first),
                            );
                            self.diags.push(d);
                            continue;
                        }
                        seen.push((inner.clone(), k.pos));
                        match scope.keys.get(outer) {
                            Some(id) => remap.push((inner.clone(), *id, k.pos)),
                            None => {
                                let help =
                                    did_you_mean(outer, scope.keys.keys().map(String::as_str));
                                self.error_help(file, v.pos, format!("remap to `{outer}`: no such key in this tree's `blackboard`"), help);
                            }
                        }
                    }
                }
                other => self.error(
                    file,
                    r.pos,
                    format!("`remap` takes a map, found {}", other.kind()),
                ),
            }
        }
        for (n, p) in f.unused() {
            let help = did_you_mean(&n, ["file", "params", "remap"]);
            self.error_help(file, p, format!("`Subtree` has no field `{n}`"), help);
        }
        self.instances += 1;
        let args = IncludeArgs {
            params,
            remap,
            at: (file, at_pos),
            instance: self.instances,
        };
        let dir = scope.dir.clone();
        let root = self.include(&path, Some(args), Some(&dir))?;
        self.nodes[root.0 as usize].parent = parent;
        Some(root)
    }
}
