//! The propositions of the language and the names they resolve (nodes, keys, behaviours): the
//! second half of [`crate::lang::Parser`].

use crate::lang::{Formula, HandIs, ModeIs, Parser, Prop, RequestIs, Signal};
use mocaman_human::Gesture;
use mocaman_input::diag::did_you_mean;
use mocaman_input::ron_reader::{Field, Pos, Spanned, Val};
use mocaman_safety::{MotionPermission, Priority};
use mocaman_tree::{KeyId, NodeId, Status};

impl Parser<'_> {
    pub(crate) fn signal(
        &mut self,
        pos: Pos,
        s: Signal,
        fields: &[Field],
        unit: &str,
    ) -> Option<Formula> {
        let (above, below) = (format!("above{unit}"), format!("below{unit}"));
        let [f] = fields else {
            self.error(
                pos,
                format!("write one threshold: `{above}: x` or `{below}: x`"),
                None,
            );
            return None;
        };
        let is_above = if f.name == above {
            true
        } else if f.name == below {
            false
        } else {
            let help = did_you_mean(&f.name, [above.as_str(), below.as_str()]);
            self.error(
                f.pos,
                format!("no field `{}` (the unit is in the name)", f.name),
                help,
            );
            return None;
        };
        let x = match f.value.value {
            Val::Float(x) => x,
            Val::Int(i) => i as f64,
            _ => f64::NAN,
        };
        if !x.is_finite() || x < 0.0 {
            self.error(
                f.value.pos,
                format!("`{}`: expected a finite number >= 0", f.name),
                None,
            );
            return None;
        }
        Some(Formula::Prop(Prop::Signal(s, is_above, x)))
    }

    fn ident_arg<'v>(
        &mut self,
        pos: Pos,
        n: &str,
        args: &'v [Spanned],
        choices: &[&str],
    ) -> Option<(&'v str, Pos)> {
        let [a] = self.args::<1>(pos, n, args)?;
        match &a.value {
            Val::Ident(s) if choices.contains(&s.as_str()) => Some((s.as_str(), a.pos)),
            Val::Ident(s) => {
                let help = did_you_mean(s, choices.iter().copied());
                self.error(
                    a.pos,
                    format!("`{n}`: `{s}` is not one of {}", choices.join(", ")),
                    help,
                );
                None
            }
            other => {
                self.error(
                    a.pos,
                    format!(
                        "`{n}` takes one of {}, found {}",
                        choices.join(", "),
                        other.kind()
                    ),
                    None,
                );
                None
            }
        }
    }

    pub(crate) fn named(&mut self, pos: Pos, n: &str, args: &[Spanned]) -> Option<Formula> {
        let p = |p: Prop| Some(Formula::Prop(p));
        match n {
            "Not" | "Previous" | "Once" | "Rose" | "Fell" => {
                let [a] = self.args::<1>(pos, n, args)?;
                let a = Box::new(self.state(a)?);
                Some(match n {
                    "Not" => Formula::Not(a),
                    "Previous" => Formula::Previous(a),
                    "Once" => Formula::Once(a),
                    "Rose" => Formula::And(vec![
                        (*a).clone(),
                        Formula::Not(Box::new(Formula::Previous(a))),
                    ]),
                    _ => Formula::And(vec![Formula::Not(a.clone()), Formula::Previous(a)]),
                })
            }
            "And" | "Or" => {
                if args.len() < 2 {
                    self.error(pos, format!("`{n}` takes two or more formulas"), None);
                    return None;
                }
                let v: Vec<Option<Formula>> = args.iter().map(|a| self.state(a)).collect();
                let v: Option<Vec<Formula>> = v.into_iter().collect();
                Some(if n == "And" {
                    Formula::And(v?)
                } else {
                    Formula::Or(v?)
                })
            }
            "Implies" | "Since" => {
                let [a, b] = self.args::<2>(pos, n, args)?;
                let (a, b) = (self.state(a), self.state(b));
                let (a, b) = (Box::new(a?), Box::new(b?));
                Some(if n == "Implies" {
                    Formula::Implies(a, b)
                } else {
                    Formula::Since(a, b)
                })
            }
            "Always" | "Never" | "Eventually" | "Until" => {
                self.error(
                    pos,
                    format!("`{n}` stands only at the top of a `check` (state formulas take `Not`, `And`, `Or`, `Implies`, `Previous`, `Since`, `Once`, `Held`, `Rose`, `Fell`)"),
                    None,
                );
                None
            }
            "Running" | "Succeeded" | "Failed" | "Idle" => {
                let [a] = self.args::<1>(pos, n, args)?;
                let Val::Str(name) = &a.value else {
                    self.error(
                        a.pos,
                        format!("`{n}` takes a node's name, as a string"),
                        None,
                    );
                    return None;
                };
                let status = match n {
                    "Running" => Status::Running,
                    "Succeeded" => Status::Success,
                    "Failed" => Status::Failure,
                    _ => Status::Idle,
                };
                let node = self.node(a.pos, name)?;
                p(Prop::Node(node, status))
            }
            "Task" => {
                let (s, _) = self.ident_arg(pos, n, args, &["running", "succeeded", "failed"])?;
                p(Prop::Task(match s {
                    "running" => Status::Running,
                    "succeeded" => Status::Success,
                    _ => Status::Failure,
                }))
            }
            "Mode" => {
                let (s, _) = self.ident_arg(
                    pos,
                    n,
                    args,
                    &["startup", "autonomous", "conjoined", "hold", "fault"],
                )?;
                p(Prop::Mode(match s {
                    "startup" => ModeIs::Startup,
                    "autonomous" => ModeIs::Autonomous,
                    "conjoined" => ModeIs::Conjoined,
                    "hold" => ModeIs::Hold,
                    _ => ModeIs::Fault,
                }))
            }
            "Priority" => {
                let (s, _) = self.ident_arg(pos, n, args, &["arm", "base"])?;
                p(Prop::Priority(if s == "arm" {
                    Priority::Arm
                } else {
                    Priority::Base
                }))
            }
            "Request" => {
                let (s, _) = self.ident_arg(pos, n, args, &["hold", "autonomous", "conjoined"])?;
                p(Prop::Request(match s {
                    "hold" => RequestIs::Hold,
                    "autonomous" => RequestIs::Autonomous,
                    _ => RequestIs::Conjoined,
                }))
            }
            "Clamp" => {
                let (s, _) = self.ident_arg(pos, n, args, &["closed", "open"])?;
                p(Prop::Clamp(s == "closed"))
            }
            "Hand" => {
                let (s, _) =
                    self.ident_arg(pos, n, args, &["open", "closing", "closed", "opening"])?;
                p(Prop::Hand(match s {
                    "open" => HandIs::Open,
                    "closing" => HandIs::Closing,
                    "closed" => HandIs::Closed,
                    _ => HandIs::Opening,
                }))
            }
            "HandCommand" => {
                let (s, _) = self.ident_arg(pos, n, args, &["close", "open"])?;
                p(Prop::HandCommand(s == "close"))
            }
            "Motion" => {
                let (s, _) = self.ident_arg(pos, n, args, &["free", "follow", "hold", "stop"])?;
                p(Prop::Motion(match s {
                    "free" => MotionPermission::Free,
                    "follow" => MotionPermission::Follow,
                    "hold" => MotionPermission::Hold,
                    _ => MotionPermission::Stop,
                }))
            }
            "Gesture" => {
                let [a] = self.args::<1>(pos, n, args)?;
                let g = match &a.value {
                    Val::Ident(s) => Gesture::parse(s),
                    _ => None,
                };
                match g {
                    Some(g) if g != Gesture::Rest => p(Prop::Gesture(g)),
                    _ => {
                        let names: Vec<&str> = Gesture::ALL
                            .iter()
                            .filter(|g| **g != Gesture::Rest)
                            .map(|g| g.name())
                            .collect();
                        self.error(
                            a.pos,
                            format!("`Gesture` takes one of {}", names.join(", ")),
                            None,
                        );
                        None
                    }
                }
            }
            "AnyRunning" => {
                let [a] = self.args::<1>(pos, n, args)?;
                let Val::Str(kind) = &a.value else {
                    self.error(
                        a.pos,
                        "`AnyRunning` takes a behaviour's name, as a string",
                        None,
                    );
                    return None;
                };
                if mocaman_behaviours::contract_of(kind).is_none() {
                    let names = mocaman_behaviours::LEAVES.iter().map(|l| l.manifest.name);
                    let help = did_you_mean(kind, names);
                    self.error(a.pos, format!("no behaviour is named `{kind}`"), help);
                    return None;
                }
                let nodes = self
                    .spec
                    .map(|s| {
                        s.leaves
                            .iter()
                            .filter(|l| l.manifest.name == kind)
                            .map(|l| l.node)
                            .collect()
                    })
                    .unwrap_or_default();
                let i = match self.kinds.iter().position(|(k, _)| k == kind) {
                    Some(i) => i,
                    None => {
                        self.kinds.push((kind.clone(), nodes));
                        self.kinds.len() - 1
                    }
                };
                p(Prop::AnyRunning(i as u16))
            }
            "Key" => {
                let [k, val] = self.args::<2>(pos, n, args)?;
                let Val::Str(name) = &k.value else {
                    self.error(k.pos, "`Key` takes the key's name, as a string", None);
                    return None;
                };
                let key = self.key(k.pos, name)?;
                match &val.value {
                    Val::Bool(b) => p(Prop::KeyBool(key, *b)),
                    Val::Ident(s) if s == "set" => p(Prop::KeySet(key)),
                    _ => {
                        self.error(
                            val.pos,
                            "`Key`'s second argument is `true`, `false` or `set`",
                            None,
                        );
                        None
                    }
                }
            }
            other => self.unknown(pos, other),
        }
    }

    fn node(&mut self, pos: Pos, name: &str) -> Option<NodeId> {
        let Some(spec) = self.spec else {
            self.error(pos, "a library property cannot name a node", None);
            return None;
        };
        let found: Vec<usize> = spec
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.name == name)
            .map(|(i, _)| i)
            .collect();
        match found.as_slice() {
            [i] => Some(NodeId(*i as u16)),
            [] => {
                let help = did_you_mean(name, spec.nodes.iter().map(|n| n.name.as_str()));
                self.error(pos, format!("no node is named `{name}`"), help);
                None
            }
            many => {
                let at: Vec<String> = many
                    .iter()
                    .map(|i| spec.location(NodeId(*i as u16)))
                    .collect();
                self.error(
                    pos,
                    format!(
                        "{} nodes are named `{name}` ({}): a property names one",
                        many.len(),
                        at.join(", ")
                    ),
                    Some("give the node a unique `name:`".into()),
                );
                None
            }
        }
    }

    fn key(&mut self, pos: Pos, name: &str) -> Option<KeyId> {
        let Some(spec) = self.spec else {
            self.error(pos, "a library property cannot name a key", None);
            return None;
        };
        match spec.key(name) {
            Some(k) => Some(k),
            None => {
                let help = did_you_mean(name, spec.keys.iter().map(|k| k.name.as_str()));
                self.error(pos, format!("no blackboard key is named `{name}`"), help);
                None
            }
        }
    }
}
