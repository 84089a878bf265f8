//! The language: what a task file's `properties:` may say, parsed from the positioned RON value
//! and resolved against the tree (node names, blackboard keys) into a [`Formula`] per property.
//!
//! A property is `Property(name: "...", doc: "...", check: F, on_violation: report|hold,
//! consequence: "...")` or `Use("library_name")`. `check` is a temporal pattern over state
//! formulas (docs/verify.md §Language):
//! - at the top: `Always(B)`, `Never(S)`, `Eventually(S)`, `Until(S, S)`, `Within(..)`,
//!   `ForAtLeast(..)`, or a state formula `S` (true at the first step);
//! - under `Always`, `B` is a state formula, a future form, or `Implies(S, future form)`: the
//!   future form is an obligation started at every step where the condition holds;
//! - state formulas are propositions combined with `Not`, `And`, `Or`, `Implies` and the past-time
//!   operators `Previous`, `Since`, `Once`, `Held`, `Rose`, `Fell`.

use mocaman_human::Gesture;
use mocaman_input::diag::{Diagnostic, did_you_mean};
use mocaman_input::ron_reader::{Field, Pos, Spanned, Val};
use mocaman_safety::{MotionPermission, Priority};
use mocaman_tree::{KeyId, NodeId, Status, TreeSpec};

/// The supervisor's mode, as a proposition names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModeIs {
    /// `startup`.
    Startup,
    /// `autonomous`.
    Autonomous,
    /// `conjoined` (either priority).
    Conjoined,
    /// `hold`.
    Hold,
    /// `fault` (any fault).
    Fault,
}

/// The tree's mode request (its goal's `mode` resource).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RequestIs {
    /// `hold`.
    Hold,
    /// `autonomous` (with or without the worker's pose).
    Autonomous,
    /// `conjoined`.
    Conjoined,
}

impl From<mocaman_behaviours::ModeRequest> for RequestIs {
    /// The request as the properties see it (the worker's pose of `autonomous` dropped); one
    /// mapping for the model checker and the run-time monitor.
    fn from(r: mocaman_behaviours::ModeRequest) -> Self {
        match r {
            mocaman_behaviours::ModeRequest::Hold => RequestIs::Hold,
            mocaman_behaviours::ModeRequest::Autonomous { .. } => RequestIs::Autonomous,
            mocaman_behaviours::ModeRequest::Conjoined => RequestIs::Conjoined,
        }
    }
}

/// The SoftHand as the software sees it (closure thresholds of `mocaman_behaviours::HAND_CLOSED`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HandIs {
    /// `open`: reports open.
    Open,
    /// `closing`: commanded closed, not yet closed.
    Closing,
    /// `closed`: reports closed.
    Closed,
    /// `opening`: commanded open, not yet open.
    Opening,
}

/// A signal of a run. The model checker has none: a property that reads one is monitored only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// `Force`: the norm of the compensated interaction force at the FT sensor (N).
    ForceN,
    /// `EeSpeed`: the norm of the EE's linear velocity in the world (m/s).
    EeSpeedMPerS,
    /// `BaseSpeed`: the norm of the base's planar velocity in the world (m/s).
    BaseSpeedMPerS,
}

/// An atomic proposition: true or false at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prop {
    /// `true` / `false`.
    Const(bool),
    /// `Running("n")`, `Succeeded("n")`, `Failed("n")`, `Idle("n")`: a node's status.
    Node(NodeId, Status),
    /// `Task(running|succeeded|failed)`: the root's status.
    Task(Status),
    /// `Mode(..)`: the supervisor's mode after the step.
    Mode(ModeIs),
    /// `Priority(arm|base)`: conjoined with that priority.
    Priority(Priority),
    /// `Request(..)`: the tree's mode request.
    Request(RequestIs),
    /// `Clamp(closed|open)`: the clamp's switch (true = closed).
    Clamp(bool),
    /// `Hand(..)`.
    Hand(HandIs),
    /// `HandCommand(close|open)`: the tree commands the hand closed (true) or open.
    HandCommand(bool),
    /// `holding`: the hand reports closed (on the object; MOCA has no object sensor).
    Holding,
    /// `Gesture(g)`: the gesture recognised at this step (an edge event).
    Gesture(Gesture),
    /// `Motion(free|follow|hold|stop)`: what the supervisor lets the controller do.
    Motion(MotionPermission),
    /// `force_over`: the interaction wrench the supervisor read is above the clamp's capacity.
    ForceOver,
    /// `contended`: some resource is commanded by two running leaves.
    Contended,
    /// `AnyRunning("Unclamp")`: some leaf of that behaviour is running (index into
    /// `Parser::kinds`, the leaves of each behaviour named).
    AnyRunning(u16),
    /// `Key("k", true|false)`: a boolean key holds the value.
    KeyBool(KeyId, bool),
    /// `Key("k", set)`: the key has a value.
    KeySet(KeyId),
    /// `Force(above_n: x)`, `EeSpeed(below_m_per_s: x)`, ...: a signal above (true) or below
    /// (false) a threshold, in the signal's unit.
    Signal(Signal, bool, f64),
}

impl Prop {
    /// Whether the model checker can decide it (the signals are only measured on runs).
    pub fn decidable_in_model(&self) -> bool {
        !matches!(self, Prop::Signal(..))
    }
}

/// A state formula or a temporal form, resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// A proposition.
    Prop(Prop),
    /// `Not(a)`.
    Not(Box<Formula>),
    /// `And(a, b, ...)`.
    And(Vec<Formula>),
    /// `Or(a, b, ...)`.
    Or(Vec<Formula>),
    /// `Implies(a, b)`.
    Implies(Box<Formula>, Box<Formula>),
    /// `Previous(a)`: a held at the previous step (false at the first).
    Previous(Box<Formula>),
    /// `Since(a, b)`: b held at some step so far, and a at every step after it.
    Since(Box<Formula>, Box<Formula>),
    /// `Once(a)`: a held at some step so far.
    Once(Box<Formula>),
    /// `Held(duration_s: d, holds: a)`: a has held without a break for at least d (ns).
    Held(u64, Box<Formula>),
    /// `Always(b)`.
    Always(Box<Formula>),
    /// `Never(a)`.
    Never(Box<Formula>),
    /// `Eventually(a)`: a holds at some step before the task ends.
    Eventually(Box<Formula>),
    /// `Until(a, b)`: a at every step until b holds, and b before the task ends.
    Until(Box<Formula>, Box<Formula>),
    /// `Within(limit_s: d, holds: a)`: a holds at some step within d (ns).
    Within(u64, Box<Formula>),
    /// `ForAtLeast(duration_s: d, holds: a)`: a holds at every step for d (ns).
    ForAtLeast(u64, Box<Formula>),
}

impl Formula {
    /// A future (obligation) form.
    pub fn is_future(&self) -> bool {
        matches!(
            self,
            Formula::Eventually(_)
                | Formula::Until(..)
                | Formula::Within(..)
                | Formula::ForAtLeast(..)
        )
    }
    /// Every proposition in it.
    pub fn props(&self, out: &mut Vec<Prop>) {
        match self {
            Formula::Prop(p) => out.push(*p),
            Formula::And(v) | Formula::Or(v) => v.iter().for_each(|f| f.props(out)),
            Formula::Implies(a, b) | Formula::Since(a, b) | Formula::Until(a, b) => {
                a.props(out);
                b.props(out);
            }
            Formula::Not(a)
            | Formula::Previous(a)
            | Formula::Once(a)
            | Formula::Held(_, a)
            | Formula::Always(a)
            | Formula::Never(a)
            | Formula::Eventually(a)
            | Formula::Within(_, a)
            | Formula::ForAtLeast(_, a) => a.props(out),
        }
    }
}

/// What the runtime does when the property is violated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OnViolation {
    /// Report it (summary, exit code, recording).
    Report,
    /// Report it and make the supervisor hold the robot (on every backend).
    Hold,
}

/// One property, parsed and resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyDef {
    /// Its name (unique in the task's set).
    pub name: String,
    /// What it says.
    pub doc: String,
    /// What the robot would do if it were violated (the message of a mistake the library knows).
    pub consequence: Option<String>,
    /// The formula.
    pub check: Formula,
    /// The runtime's reaction.
    pub on_violation: OnViolation,
    /// Where it was written (`file:line:col`), or `library` for an entry of the library.
    pub origin: String,
}

/// Parses properties from one file's text.
pub(crate) struct Parser<'a> {
    pub(crate) spec: Option<&'a TreeSpec>,
    pub(crate) display: &'a str,
    pub(crate) src: &'a str,
    pub(crate) diags: Vec<Diagnostic>,
    /// The behaviours `AnyRunning` names, each with the tree's leaves of it.
    pub(crate) kinds: Vec<(String, Vec<NodeId>)>,
}

pub(crate) const PROPOSITIONS: &[&str] = &[
    "true",
    "false",
    "holding",
    "force_over",
    "contended",
    "Running",
    "Succeeded",
    "Failed",
    "Idle",
    "Task",
    "Mode",
    "Priority",
    "Request",
    "Clamp",
    "Hand",
    "HandCommand",
    "Gesture",
    "Motion",
    "Key",
    "AnyRunning",
    "Force",
    "EeSpeed",
    "BaseSpeed",
];
pub(crate) const OPERATORS: &[&str] = &[
    "Not",
    "And",
    "Or",
    "Implies",
    "Previous",
    "Since",
    "Once",
    "Held",
    "Rose",
    "Fell",
    "Always",
    "Never",
    "Eventually",
    "Until",
    "Within",
    "ForAtLeast",
];

/// Longest duration a time-bounded form accepts (s): an hour, the longest scenario.
pub const MAX_DURATION_S: f64 = 3600.0;

impl<'a> Parser<'a> {
    pub(crate) fn error(&mut self, pos: Pos, msg: impl Into<String>, help: Option<String>) {
        let mut d = Diagnostic::new(self.display, self.src, pos, msg);
        if let Some(h) = help {
            d = d.help(h);
        }
        self.diags.push(d);
    }

    /// An unknown `Name(...)`, with the nearest names of the language.
    pub(crate) fn unknown(&mut self, pos: Pos, name: &str) -> Option<Formula> {
        let help = did_you_mean(name, PROPOSITIONS.iter().chain(OPERATORS).copied());
        self.error(
            pos,
            format!("`{name}(...)` is not a proposition or an operator"),
            help,
        );
        None
    }

    /// One entry of a `properties` list: a property, or `Use("name")` (returned as `Err(name)`).
    pub(crate) fn entry(&mut self, v: &Spanned) -> Option<Result<PropertyDef, (String, Pos)>> {
        match &v.value {
            Val::NamedTuple(n, args) if n == "Use" => match args.as_slice() {
                [
                    Spanned {
                        value: Val::Str(s),
                        pos,
                    },
                ] => Some(Err((s.clone(), *pos))),
                _ => {
                    self.error(
                        v.pos,
                        "`Use` takes one string: the name of a library property",
                        None,
                    );
                    None
                }
            },
            Val::Struct(n, fields) if n == "Property" => self.property(v.pos, fields).map(Ok),
            other => {
                self.error(
                    v.pos,
                    format!(
                        "a property is `Property(name: ..., check: ...)` or `Use(\"name\")`, found {}",
                        other.kind()
                    ),
                    None,
                );
                None
            }
        }
    }

    fn property(&mut self, pos: Pos, fields: &[Field]) -> Option<PropertyDef> {
        let mut name = None;
        let mut doc = String::new();
        let mut consequence = None;
        let mut check = None;
        let mut on_violation = OnViolation::Report;
        let mut ok = true;
        for f in fields {
            match f.name.as_str() {
                "name" | "doc" | "consequence" => match &f.value.value {
                    Val::Str(s) => match f.name.as_str() {
                        "name" => {
                            if s.is_empty()
                                || !s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                            {
                                self.error(
                                    f.value.pos,
                                    format!("`name`: `{s}` is not a name (letters, digits, `_`)"),
                                    None,
                                );
                                ok = false;
                            }
                            name = Some(s.clone())
                        }
                        "doc" => doc = s.clone(),
                        _ => consequence = Some(s.clone()),
                    },
                    other => {
                        self.error(
                            f.value.pos,
                            format!("`{}` takes a string, found {}", f.name, other.kind()),
                            None,
                        );
                        ok = false;
                    }
                },
                "check" => check = self.top(&f.value),
                "on_violation" => match &f.value.value {
                    Val::Ident(s) if s == "report" => on_violation = OnViolation::Report,
                    Val::Ident(s) if s == "hold" => on_violation = OnViolation::Hold,
                    _ => {
                        self.error(f.value.pos, "`on_violation` is `report` or `hold`", None);
                        ok = false;
                    }
                },
                other => {
                    let help = did_you_mean(
                        other,
                        ["name", "doc", "check", "on_violation", "consequence"],
                    );
                    self.error(f.pos, format!("`Property` has no field `{other}`"), help);
                    ok = false;
                }
            }
        }
        let Some(name) = name else {
            self.error(pos, "`Property` needs a `name`", None);
            return None;
        };
        let Some(check) = check else {
            if !fields.iter().any(|f| f.name == "check") {
                self.error(
                    pos,
                    format!("property `{name}` needs a `check`"),
                    Some("for example `check: Never(And(Mode(conjoined), Clamp(open)))`".into()),
                );
            }
            return None;
        };
        ok.then(|| PropertyDef {
            origin: format!("{}:{}:{}", self.display, pos.line, pos.col),
            name,
            doc,
            consequence,
            check,
            on_violation,
        })
    }

    /// The top of a `check`: a temporal pattern.
    fn top(&mut self, v: &Spanned) -> Option<Formula> {
        match &v.value {
            Val::NamedTuple(n, args) if n == "Always" => {
                let [a] = self.args::<1>(v.pos, n, args)?;
                // Under `Always`: a state formula, a future form, or `Implies(state, future)`.
                let body = match &a.value {
                    Val::NamedTuple(m, b) if m == "Implies" => {
                        let [c, r] = self.args::<2>(a.pos, m, b)?;
                        let c = self.state(c)?;
                        let r = if self.is_future_form(r) {
                            self.future(r)?
                        } else {
                            self.state(r)?
                        };
                        Formula::Implies(Box::new(c), Box::new(r))
                    }
                    _ if self.is_future_form(a) => self.future(a)?,
                    _ => self.state(a)?,
                };
                Some(Formula::Always(Box::new(body)))
            }
            Val::NamedTuple(n, args) if n == "Never" => {
                let [a] = self.args::<1>(v.pos, n, args)?;
                Some(Formula::Never(Box::new(self.state(a)?)))
            }
            _ if self.is_future_form(v) => self.future(v),
            _ => self.state(v),
        }
    }

    fn is_future_form(&self, v: &Spanned) -> bool {
        match &v.value {
            Val::NamedTuple(n, _) => n == "Eventually" || n == "Until",
            Val::Struct(n, _) => n == "Within" || n == "ForAtLeast",
            _ => false,
        }
    }

    fn future(&mut self, v: &Spanned) -> Option<Formula> {
        match &v.value {
            Val::NamedTuple(n, args) if n == "Eventually" => {
                let [a] = self.args::<1>(v.pos, n, args)?;
                Some(Formula::Eventually(Box::new(self.state(a)?)))
            }
            Val::NamedTuple(n, args) if n == "Until" => {
                let [a, b] = self.args::<2>(v.pos, n, args)?;
                let (a, b) = (self.state(a), self.state(b));
                Some(Formula::Until(Box::new(a?), Box::new(b?)))
            }
            Val::Struct(n, fields) if n == "Within" => {
                let (ns, a) = self.timed(v.pos, n, fields, "limit_s")?;
                Some(Formula::Within(ns, Box::new(a)))
            }
            Val::Struct(n, fields) if n == "ForAtLeast" => {
                let (ns, a) = self.timed(v.pos, n, fields, "duration_s")?;
                Some(Formula::ForAtLeast(ns, Box::new(a)))
            }
            _ => self.state(v),
        }
    }

    /// `Name(<time field>: s, holds: formula)`.
    fn timed(
        &mut self,
        pos: Pos,
        n: &str,
        fields: &[Field],
        time_field: &str,
    ) -> Option<(u64, Formula)> {
        let mut t = None;
        let mut holds = None;
        let mut ok = true;
        for f in fields {
            if f.name == time_field {
                let s = match f.value.value {
                    Val::Float(x) => x,
                    Val::Int(i) => i as f64,
                    _ => f64::NAN,
                };
                if !(s.is_finite() && s > 0.0 && s <= MAX_DURATION_S) {
                    self.error(
                        f.value.pos,
                        format!("`{time_field}`: expected seconds in (0, {MAX_DURATION_S}]"),
                        None,
                    );
                    ok = false;
                } else {
                    t = Some((s * 1e9).round() as u64);
                }
            } else if f.name == "holds" {
                holds = self.state(&f.value);
                ok &= holds.is_some();
            } else {
                let help = did_you_mean(&f.name, [time_field, "holds"]);
                self.error(f.pos, format!("`{n}` has no field `{}`", f.name), help);
                ok = false;
            }
        }
        match (t, holds) {
            (Some(t), Some(h)) if ok => Some((t, h)),
            _ => {
                if ok {
                    self.error(
                        pos,
                        format!("`{n}` needs `{time_field}` and `holds`"),
                        Some(format!("`{n}({time_field}: 2.0, holds: Hand(closed))`")),
                    );
                }
                None
            }
        }
    }

    pub(crate) fn args<'v, const N: usize>(
        &mut self,
        pos: Pos,
        n: &str,
        args: &'v [Spanned],
    ) -> Option<[&'v Spanned; N]> {
        match <&[Spanned; N]>::try_from(args) {
            Ok(a) => Some(a.each_ref()),
            Err(_) => {
                self.error(
                    pos,
                    format!(
                        "`{n}` takes {N} argument{}, found {}",
                        if N == 1 { "" } else { "s" },
                        args.len()
                    ),
                    None,
                );
                None
            }
        }
    }

    /// A state formula: propositions and the boolean and past-time operators.
    pub(crate) fn state(&mut self, v: &Spanned) -> Option<Formula> {
        let pos = v.pos;
        match &v.value {
            Val::Bool(b) => Some(Formula::Prop(Prop::Const(*b))),
            Val::Ident(s) => match s.as_str() {
                "true" => Some(Formula::Prop(Prop::Const(true))),
                "false" => Some(Formula::Prop(Prop::Const(false))),
                "holding" => Some(Formula::Prop(Prop::Holding)),
                "force_over" => Some(Formula::Prop(Prop::ForceOver)),
                "contended" => Some(Formula::Prop(Prop::Contended)),
                other => {
                    let help = did_you_mean(other, PROPOSITIONS.iter().chain(OPERATORS).copied());
                    self.error(pos, format!("`{other}` is not a proposition"), help);
                    None
                }
            },
            Val::NamedTuple(n, args) => self.named(pos, n, args),
            Val::Struct(n, fields) => match n.as_str() {
                "Held" => {
                    let (ns, a) = self.timed(pos, n, fields, "duration_s")?;
                    Some(Formula::Held(ns, Box::new(a)))
                }
                "Force" => self.signal(pos, Signal::ForceN, fields, "_n"),
                "EeSpeed" => self.signal(pos, Signal::EeSpeedMPerS, fields, "_m_per_s"),
                "BaseSpeed" => self.signal(pos, Signal::BaseSpeedMPerS, fields, "_m_per_s"),
                "Within" | "ForAtLeast" => {
                    self.error(
                        pos,
                        format!("`{n}` is a future form: it may stand only at the top of a `check`, under `Always`, or as the consequence of an `Implies` under `Always`"),
                        None,
                    );
                    None
                }
                other => self.unknown(pos, other),
            },
            other => {
                self.error(
                    pos,
                    format!(
                        "expected a proposition or an operator, found {}",
                        other.kind()
                    ),
                    None,
                );
                None
            }
        }
    }
}
