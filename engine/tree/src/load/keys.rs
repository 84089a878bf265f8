//! Keys and data flow: the blackboard's declarations, their typed values, and the checks over
//! the whole tree (every key written before it is read, guard conditions instantaneous).

use crate::blackboard::{BbType, KeyId, PoseValue, Value};
use crate::manifest::Direction;
use crate::spec::{KeySpec, Kind, NodeId, Origin};
use mocaman_input::diag::{did_you_mean, unit_mismatch};
use mocaman_input::ron_reader::{Field, Pos, Spanned, Val};

use super::{Fields, IncludeArgs, Loader, MAX_KEYS, Scope, quat_from_rpy};

impl<'c> Loader<'c> {
    pub(super) fn declare_keys(
        &mut self,
        scope: &mut Scope,
        bb: Option<&Spanned>,
        args: Option<&IncludeArgs>,
        tree: &str,
        instance: usize,
    ) {
        let file = scope.file;
        let mut declared: Vec<(String, Pos, BbType)> = Vec::new();
        if let Some(b) = bb {
            let Val::Map(entries) = &b.value else {
                self.error(
                    file,
                    b.pos,
                    format!(
                        "`blackboard` takes a map of key declarations, found {}",
                        b.value.kind()
                    ),
                );
                return;
            };
            for (k, v) in entries {
                let Val::Str(key) = &k.value else {
                    self.error(file, k.pos, "blackboard keys are strings: `\"human_wrist\": Pose(external: \"human_wrist\")`");
                    continue;
                };
                if let Some(first) = declared.iter().find(|d| &d.0 == key) {
                    let d = self.twice(
                        file,
                        k.pos,
                        format!("blackboard key `{key}`"),
                        (file, first.1),
                    );
                    self.diags.push(d);
                    continue;
                }
                let Some((ty, init, external)) = self.key_decl(file, v) else {
                    continue;
                };
                declared.push((key.clone(), k.pos, ty));
                let remapped = args.and_then(|a| a.remap.iter().find(|r| &r.0 == key));
                let id = match remapped {
                    Some((_, outer, rpos)) => {
                        let o = &self.keys[outer.0 as usize];
                        if o.ty != ty {
                            let (oname, oty) = (o.name.clone(), o.ty);
                            let at = args.map(|a| a.at.0).unwrap_or(file);
                            self.error(at, *rpos, format!("remap `{key}` -> `{oname}`: the subtree's key is a {}, the outer key a {}", ty.name(), oty.name()));
                        }
                        *outer
                    }
                    None if self.keys.len() >= MAX_KEYS => {
                        if !self.stopped {
                            self.stopped = true;
                            self.error(
                                file,
                                k.pos,
                                format!("the tree has more than {MAX_KEYS} blackboard keys (each include of a subtree has its own)"),
                            );
                        }
                        continue;
                    }
                    None => {
                        let name = if instance == 0 {
                            key.clone()
                        } else {
                            format!("{tree}#{instance}/{key}")
                        };
                        self.keys.push(KeySpec {
                            name,
                            ty,
                            init,
                            external,
                            origin: Origin { file, pos: k.pos },
                        });
                        KeyId((self.keys.len() - 1) as u16)
                    }
                };
                scope.keys.insert(key.clone(), id);
            }
        }
        if let Some(a) = args {
            for (inner, _, rpos) in &a.remap {
                if !declared.iter().any(|d| &d.0 == inner) {
                    let help = did_you_mean(inner, declared.iter().map(|d| d.0.as_str()));
                    self.error_help(
                        a.at.0,
                        *rpos,
                        format!("remap of `{inner}`: the subtree declares no such blackboard key"),
                        help,
                    );
                }
            }
        }
    }

    pub(super) fn key_decl(
        &mut self,
        file: u16,
        v: &Spanned,
    ) -> Option<(BbType, Option<Value>, Option<&'static str>)> {
        let (tname, fields): (&str, &[Field]) = match &v.value {
            Val::Ident(t) => (t, &[]),
            Val::Struct(t, f) => (t, f),
            other => {
                self.error(
                    file,
                    v.pos,
                    format!(
                        "a key declaration is a type (`Pose`, `Bool(init: false)`), found {}",
                        other.kind()
                    ),
                );
                return None;
            }
        };
        let Some(ty) = BbType::from_name(tname) else {
            let help = did_you_mean(tname, BbType::ALL.iter().map(|t| t.name()));
            self.error_help(
                file,
                v.pos,
                format!("unknown blackboard type `{tname}`"),
                help.or(Some("types: Bool, Int, Float, Vec3, Pose".into())),
            );
            return None;
        };
        let mut f = Fields::new(fields);
        let mut init = None;
        let mut external = None;
        if let Some(i) = f.take("init") {
            init = self.value_of_type(file, i, ty);
        }
        if let Some(e) = f.take("external") {
            match &e.value {
                Val::Str(src) => match self.cat.external_sources().iter().find(|s| s.0 == src) {
                    Some((name, sty, _)) if *sty == ty => external = Some(*name),
                    Some((name, sty, _)) => self.error(
                        file,
                        e.pos,
                        format!(
                            "external source `{name}` gives a {}, not a {}",
                            sty.name(),
                            ty.name()
                        ),
                    ),
                    None => {
                        let help =
                            did_you_mean(src, self.cat.external_sources().iter().map(|s| s.0));
                        self.error_help(
                            file,
                            e.pos,
                            format!("unknown external source `{src}`"),
                            help,
                        );
                    }
                },
                other => self.error(
                    file,
                    e.pos,
                    format!("`external` takes a string, found {}", other.kind()),
                ),
            }
        }
        if init.is_some() && external.is_some() {
            self.error(
                file,
                v.pos,
                "a key has either an `init` value or an `external` source, not both",
            );
        }
        if let Some(d) = f.take("doc")
            && !matches!(d.value, Val::Str(_))
        {
            self.error(file, d.pos, "`doc` takes a string");
        }
        for (n, p) in f.unused() {
            let help = did_you_mean(&n, ["init", "external", "doc"]);
            self.error_help(
                file,
                p,
                format!("a key declaration has no field `{n}`"),
                help,
            );
        }
        Some((ty, init, external))
    }

    pub(super) fn value_of_type(&mut self, file: u16, v: &Spanned, ty: BbType) -> Option<Value> {
        let num = |x: &Val| match x {
            Val::Int(i) => Some(*i as f64),
            Val::Float(f) => Some(*f),
            _ => None,
        };
        let r = match (ty, &v.value) {
            (BbType::Bool, Val::Bool(b)) => Some(Value::Bool(*b)),
            (BbType::Int, Val::Int(i)) => Some(Value::Int(*i)),
            (BbType::Float, x) => num(x).map(Value::Float),
            (BbType::Vec3, Val::Tuple(items)) if items.len() == 3 => {
                let xs: Option<Vec<f64>> = items.iter().map(|i| num(&i.value)).collect();
                xs.map(|x| Value::Vec3([x[0], x[1], x[2]]))
            }
            (BbType::Pose, Val::Struct(n, fields)) if n == "Pose" => {
                return self.pose_value(file, v.pos, fields);
            }
            _ => None,
        };
        if r.is_none() {
            let expect = match ty {
                BbType::Bool => "`true` or `false`",
                BbType::Int => "an integer",
                BbType::Float => "a number",
                BbType::Vec3 => "`(x, y, z)`",
                BbType::Pose => "`Pose(xyz_m: (x, y, z), rpy_rad: (roll, pitch, yaw))`",
            };
            self.error(
                file,
                v.pos,
                format!(
                    "a {} value is {expect}, found {}",
                    ty.name(),
                    v.value.kind()
                ),
            );
        }
        r
    }

    pub(super) fn pose_value(&mut self, file: u16, pos: Pos, fields: &[Field]) -> Option<Value> {
        let mut f = Fields::new(fields);
        let mut get3 = |l: &mut Self, name: &str| -> Option<[f64; 3]> {
            match f.take(name) {
                Some(Spanned {
                    value: Val::Tuple(items),
                    ..
                }) if items.len() == 3 => {
                    let mut out = [0.0; 3];
                    for (o, i) in out.iter_mut().zip(items) {
                        *o = match i.value {
                            Val::Int(x) => x as f64,
                            Val::Float(x) => x,
                            _ => {
                                l.error(file, i.pos, "expected a number");
                                return None;
                            }
                        };
                    }
                    Some(out)
                }
                Some(s) => {
                    l.error(file, s.pos, format!("`{name}` takes `(x, y, z)`"));
                    None
                }
                None => {
                    l.error(file, pos, format!("a Pose needs `{name}`"));
                    None
                }
            }
        };
        let xyz = get3(self, "xyz_m");
        let rpy = get3(self, "rpy_rad");
        for (n, p) in f.unused() {
            let help = unit_mismatch(&n, ["xyz_m", "rpy_rad"])
                .map(|(p, _)| format!("write `{p}` (SI units)"))
                .or_else(|| did_you_mean(&n, ["xyz_m", "rpy_rad"]));
            self.error_help(file, p, format!("a Pose has no field `{n}`"), help);
        }
        let (xyz, rpy) = (xyz?, rpy?);
        Some(Value::Pose(PoseValue {
            xyz_m: xyz,
            quat_wxyz: quat_from_rpy(rpy),
        }))
    }

    /// A key is read only after something can have written it: an `init` value, an external
    /// source, or a writer earlier in depth-first order (the order in which a tick reaches leaves).
    pub(super) fn check_data_flow(&mut self) {
        // One pass over the leaves (in node order): the first writer and first reader of each key.
        let mut first_writer: Vec<Option<NodeId>> = vec![None; self.keys.len()];
        let mut first_reader: Vec<Option<NodeId>> = vec![None; self.keys.len()];
        for leaf in &self.leaves {
            for (pi, b) in leaf.ports.iter().enumerate() {
                let Some(k) = b else { continue };
                let slot = match leaf.manifest.ports[pi].dir {
                    Direction::Out => &mut first_writer[k.0 as usize],
                    Direction::In => &mut first_reader[k.0 as usize],
                };
                *slot = Some(slot.map_or(leaf.node, |w| w.min(leaf.node)));
            }
        }
        for (ki, key) in self.keys.iter().enumerate() {
            if key.init.is_some() || key.external.is_some() {
                continue;
            }
            let first_writer = first_writer[ki];
            let first_reader = first_reader[ki].map(|r| (r, ()));
            let Some((reader, _)) = first_reader else {
                continue;
            };
            let o = self.nodes[reader.0 as usize].origin;
            match first_writer {
                None => {
                    let d = self
                        .diag(o.file, o.pos, format!("reads key `{}`, which nothing writes", key.name))
                        .help("give it an `init:` value or an `external:` source, or add a leaf that writes it before this one")
                        .note("in a subtree file, the includer can `remap` it to one of its own keys");
                    self.diags.push(d);
                }
                Some(w) if w > reader => {
                    let wo = self.nodes[w.0 as usize].origin;
                    let d = self
                        .diag(
                            o.file,
                            o.pos,
                            format!("reads key `{}` before any leaf writes it", key.name),
                        )
                        .note(format!(
                            "the first writer comes later, at {}:{}:{}",
                            self.files[wo.file as usize].display, wo.pos.line, wo.pos.col
                        ))
                        .help(
                            "move the writer before the reader, or give the key an `init:` value",
                        );
                    self.diags.push(d);
                }
                Some(_) => {}
            }
        }
    }

    /// Whether each node completes in one tick, computed once, children before parents (a
    /// child's id is larger than its parent's).
    pub(super) fn instant_all(&self) -> Vec<bool> {
        let mut out = vec![false; self.nodes.len()];
        for i in (0..self.nodes.len()).rev() {
            let node = &self.nodes[i];
            out[i] = match node.kind {
                Kind::Leaf(l) => !self.leaves[l as usize].manifest.outcomes.running,
                Kind::Retry { .. } | Kind::Repeat { .. } | Kind::Delay { .. } => false,
                _ => node
                    .children
                    .iter()
                    .all(|c| out.get(c.0 as usize).copied().unwrap_or(false)),
            };
        }
        out
    }

    pub(super) fn check_guards(&mut self) {
        let instant = self.instant_all();
        for i in 0..self.nodes.len() {
            if self.nodes[i].kind == Kind::Guard && self.nodes[i].children.len() == 2 {
                let c = self.nodes[i].children[0];
                if !instant[c.0 as usize] {
                    let o = self.nodes[c.0 as usize].origin;
                    let d = self
                        .diag(o.file, o.pos, "a guard's condition must complete in one tick, but this node can return Running")
                        .help("use condition leaves (manifest without Running) and Sequence/Fallback/Inverter around them");
                    self.diags.push(d);
                }
            }
        }
    }
}
