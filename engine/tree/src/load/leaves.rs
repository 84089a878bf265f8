//! Leaves: a leaf's manifest found in the catalogue, its ports bound to keys, and every
//! parameter value checked against its declared type, range and unit.

use crate::manifest::{Default as PDefault, Direction, Manifest, ParamType};
use crate::spec::{Kind, LeafSpec, NodeId, ParamValue, ScriptStatus};
use mocaman_input::diag::did_you_mean;
use mocaman_input::ron_reader::{Spanned, Val};

use super::{At, Fields, Loader, fmt_num};

impl<'c> Loader<'c> {
    pub(super) fn leaf(&mut self, m: &'static Manifest, f: &mut Fields, at: At) -> Option<NodeId> {
        let (scope, parent, origin, name) = at.parts();
        let file = origin.file;
        let mut ok = true;
        let untimed = match f.take("untimed") {
            None => None,
            Some(Spanned {
                value: Val::Str(s), ..
            }) if !s.trim().is_empty() => Some(s.clone()),
            Some(v) => {
                self.error_help(
                    file,
                    v.pos,
                    "`untimed` takes a non-empty string: why this wait needs no timeout",
                    Some("`untimed: \"the worker is clamped and leads the robot\"`".into()),
                );
                ok = false;
                None
            }
        };
        let mut params = Vec::with_capacity(m.params.len());
        for p in m.params {
            let v = match f.take(p.name) {
                Some(v) => {
                    let v = v.clone();
                    match self.resolve(scope, &v) {
                        Some((rv, rfile)) => {
                            let r = self.param_value(rfile, &rv, p.name, &p.ty, m.name);
                            ok &= r.is_some();
                            r
                        }
                        None => {
                            ok = false;
                            None
                        }
                    }
                }
                None => match p.default {
                    PDefault::Required => {
                        self.error_help(
                            file,
                            origin.pos,
                            format!("`{}` needs parameter `{}`", m.name, p.name),
                            Some(format!("{}: {}", p.ty.describe(), p.doc)),
                        );
                        ok = false;
                        None
                    }
                    PDefault::Optional => None,
                    PDefault::Float(x) => Some(ParamValue::Float(x)),
                    PDefault::Int(x) => Some(ParamValue::Int(x)),
                    PDefault::Bool(x) => Some(ParamValue::Bool(x)),
                    PDefault::Enum(x) => Some(ParamValue::Enum(x)),
                    PDefault::Vec3(x) => Some(ParamValue::Vec3(x)),
                },
            };
            params.push(v);
        }
        let mut ports = Vec::with_capacity(m.ports.len());
        for p in m.ports {
            let b = match f.take(p.name) {
                Some(v) => {
                    match &v.value {
                        Val::Str(key) => {
                            match scope.keys.get(key) {
                                Some(id) => {
                                    let k = &self.keys[id.0 as usize];
                                    if k.ty != p.ty {
                                        let msg = format!(
                                            "port `{}` of `{}` takes a {}, but key `{key}` is a {}",
                                            p.name,
                                            m.name,
                                            p.ty.name(),
                                            k.ty.name()
                                        );
                                        let note = format!(
                                            "`{key}` is declared at {}:{}:{}",
                                            self.files[k.origin.file as usize].display,
                                            k.origin.pos.line,
                                            k.origin.pos.col
                                        );
                                        let d = self.diag(file, v.pos, msg).note(note);
                                        self.diags.push(d);
                                        ok = false;
                                    }
                                    if p.dir == Direction::Out && k.external.is_some() {
                                        self.error(file, v.pos, format!("port `{}` writes key `{key}`, which the runtime fills from `{}`", p.name, k.external.unwrap_or("")));
                                        ok = false;
                                    }
                                    Some(*id)
                                }
                                None => {
                                    let help =
                                        did_you_mean(key, scope.keys.keys().map(String::as_str))
                                            .or_else(|| {
                                                Some(format!(
                                                    "declare it: `blackboard: {{\"{key}\": {}}}`",
                                                    p.ty.name()
                                                ))
                                            });
                                    self.error_help(file, v.pos, format!("key `{key}` is not declared in this tree's `blackboard`"), help);
                                    ok = false;
                                    None
                                }
                            }
                        }
                        other => {
                            self.error_help(
                                file,
                                v.pos,
                                format!(
                                    "port `{}` takes a blackboard key name, found {}",
                                    p.name,
                                    other.kind()
                                ),
                                Some(format!("`{}: \"key_name\"`", p.name)),
                            );
                            ok = false;
                            None
                        }
                    }
                }
                None => {
                    if p.required {
                        self.error_help(
                            file,
                            origin.pos,
                            format!(
                                "`{}` needs port `{}` ({} {})",
                                m.name,
                                p.name,
                                if p.dir == Direction::In {
                                    "reads a"
                                } else {
                                    "writes a"
                                },
                                p.ty.name()
                            ),
                            Some(format!("bind it to a key: `{}: \"key_name\"`", p.name)),
                        );
                        ok = false;
                    }
                    None
                }
            };
            ports.push(b);
        }
        if !ok {
            return None;
        }
        let id = self.push_node(Kind::Leaf(self.leaves.len() as u16), name, parent, origin)?;
        self.leaves.push(LeafSpec {
            node: id,
            manifest: m,
            params,
            ports,
            untimed,
        });
        Some(id)
    }

    pub(super) fn param_value(
        &mut self,
        file: u16,
        v: &Spanned,
        pname: &str,
        ty: &ParamType,
        node: &str,
    ) -> Option<ParamValue> {
        let num = |x: &Val| match x {
            Val::Int(i) => Some(*i as f64),
            Val::Float(f) => Some(*f),
            _ => None,
        };
        match ty {
            ParamType::Float { unit, min, max } => {
                let Some(x) = num(&v.value) else {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes a number ({unit}), found {}",
                            v.value.kind()
                        ),
                    );
                    return None;
                };
                if !(*min..=*max).contains(&x) {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` = {} is out of range [{min}, {max}] {unit}",
                            fmt_num(x)
                        ),
                    );
                    return None;
                }
                Some(ParamValue::Float(x))
            }
            ParamType::Int { min, max } => match v.value {
                Val::Int(i) if (*min..=*max).contains(&i) => Some(ParamValue::Int(i)),
                Val::Int(i) => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` = {i} is out of range [{min}, {max}]"),
                    );
                    None
                }
                ref o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes an integer, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Bool => match v.value {
                Val::Bool(b) => Some(ParamValue::Bool(b)),
                ref o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes `true` or `false`, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Enum(names) => match &v.value {
                Val::Ident(s) => match names.iter().find(|n| *n == s) {
                    Some(n) => Some(ParamValue::Enum(n)),
                    None => {
                        let help = did_you_mean(s, names.iter().copied())
                            .or_else(|| Some(format!("one of {}", names.join(", "))));
                        self.error_help(
                            file,
                            v.pos,
                            format!("`{s}` is not a value of `{pname}` of `{node}`"),
                            help,
                        );
                        None
                    }
                },
                Val::Str(s) => {
                    self.error_help(
                        file,
                        v.pos,
                        format!("`{pname}` takes a bare name, found the string \"{s}\""),
                        Some(format!("write `{pname}: {s}` without quotes")),
                    );
                    None
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes one of {}, found {}",
                            names.join(", "),
                            o.kind()
                        ),
                    );
                    None
                }
            },
            ParamType::Vec3 { unit, min, max } => match &v.value {
                Val::Tuple(items) if items.len() == 3 => {
                    let mut out = [0.0; 3];
                    for (o, i) in out.iter_mut().zip(items) {
                        match num(&i.value) {
                            Some(x) if (*min..=*max).contains(&x) => *o = x,
                            Some(x) => {
                                self.error(file, i.pos, format!("component {} of `{pname}` is out of range [{min}, {max}] {unit}", fmt_num(x)));
                                return None;
                            }
                            None => {
                                self.error(
                                    file,
                                    i.pos,
                                    format!("`{pname}` takes numbers ({unit})"),
                                );
                                return None;
                            }
                        }
                    }
                    Some(ParamValue::Vec3(out))
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes `(x, y, z)` in {unit}, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Statuses => match &v.value {
                Val::List(items) if !items.is_empty() => {
                    let mut out = Vec::new();
                    for i in items {
                        match &i.value {
                            Val::Ident(s) if s == "Running" => out.push(ScriptStatus::Running),
                            Val::Ident(s) if s == "Success" => out.push(ScriptStatus::Success),
                            Val::Ident(s) if s == "Failure" => out.push(ScriptStatus::Failure),
                            _ => {
                                let help = match &i.value {
                                    Val::Ident(s) => {
                                        did_you_mean(s, ["Running", "Success", "Failure"])
                                    }
                                    _ => None,
                                };
                                self.error_help(
                                    file,
                                    i.pos,
                                    "a status is `Running`, `Success` or `Failure`",
                                    help,
                                );
                                return None;
                            }
                        }
                    }
                    Some(ParamValue::Statuses(out))
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes a non-empty list of statuses, found {}",
                            o.kind()
                        ),
                    );
                    None
                }
            },
        }
    }
}
