//! The one evaluator: a property set compiled to a flat program over one step's [`Frame`], with a
//! fixed-size memory ([`PropState`]). The model checker keeps the memory in its states (so it is
//! `Hash + Eq`, and its times can be shifted by the model's time abstraction), the run-time
//! monitor keeps one per run and steps it at the control rate without allocating.
//!
//! Semantics (finite traces, judged at the task's end; docs/verify.md §Language):
//! - state formulas are evaluated at every step, past-time operators over the steps so far;
//! - `Always(B)`: B holds at every step; a future form under `Always` (alone or as the consequence
//!   of an `Implies`) is an obligation started at every step where its condition holds;
//! - `Eventually(a)`, `Until(a, b)`: an obligation not met when the task ends is violated then;
//! - `Within(limit_s: d, holds: a)`: a at some step no later than d after the trigger;
//! - `ForAtLeast(duration_s: d, holds: a)`: a at every step earlier than d after the trigger.

use crate::lang::{Formula, HandIs, ModeIs, OnViolation, Prop, PropertyDef, RequestIs, Signal};
use mocaman_human::Gesture;
use mocaman_safety::{Mode, MotionPermission};
use mocaman_tree::{Blackboard, KeyId, Status, TreeState, Value};

/// "No time" in a time slot.
pub const NONE: u64 = u64::MAX;

/// What a blackboard reader answers (the runtime's [`Blackboard`], the model's abstract slots).
pub trait KeyRead {
    /// The key's value if it is a set boolean.
    fn key_bool(&self, k: KeyId) -> Option<bool>;
    /// The key has a value.
    fn key_set(&self, k: KeyId) -> bool;
}

impl KeyRead for Blackboard {
    fn key_bool(&self, k: KeyId) -> Option<bool> {
        match self.get(k) {
            Some(Value::Bool(b)) => Some(b),
            _ => None,
        }
    }
    fn key_set(&self, k: KeyId) -> bool {
        self.get(k).is_some()
    }
}

/// The measured signals of a run (none in the model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// |compensated interaction force at the FT sensor| (N).
    pub force_n: f64,
    /// |EE linear velocity| in the world (m/s).
    pub ee_speed_m_per_s: f64,
    /// |base planar velocity| in the world (m/s).
    pub base_speed_m_per_s: f64,
}

/// What one step shows, concrete (a run) or abstract (the model).
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    /// Time (ns).
    pub now_ns: u64,
    /// The tree's state after its latest tick (node statuses; node 0 is the task).
    pub tree: &'a TreeState,
    /// The blackboard.
    pub keys: &'a dyn KeyRead,
    /// The supervisor's mode after the step.
    pub mode: Mode,
    /// The tree's mode request.
    pub request: RequestIs,
    /// The clamp's switch (true = closed).
    pub clamp_closed: bool,
    /// The hand.
    pub hand: HandIs,
    /// The tree commands the hand closed.
    pub hand_close_commanded: bool,
    /// The hand reports closed on the object.
    pub holding: bool,
    /// The gesture recognised at this step.
    pub gesture: Option<Gesture>,
    /// What the supervisor lets the controller do.
    pub motion: MotionPermission,
    /// The wrench the supervisor read is above the clamp's capacity.
    pub force_over: bool,
    /// Some resource is commanded by two running leaves.
    pub contended: bool,
    /// The run's signals; `None` in the model.
    pub signals: Option<Signals>,
    /// The task has ended (success or failure) at this step: pending obligations are judged.
    pub finished: bool,
}

/// The memory of a property set: one slot per past-time operator and per obligation.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PropState {
    /// Slots (flags 0/1, or times in ns with [`NONE`]).
    pub mem: Vec<u64>,
}

/// What a memory slot holds (how the model's time abstraction treats it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    /// 0 or 1.
    Flag,
    /// A start time read only for messages (the model keeps whether it is set).
    Stamp,
    /// A start time read against a duration (ns): older than that reads the same.
    Since(u64),
    /// A deadline in the future.
    Deadline,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Prop(Prop),
    Not(u16),
    And(u16, u16),
    Or(u16, u16),
    Implies(u16, u16),
    Previous { a: u16, slot: u16 },
    Since { a: u16, b: u16, slot: u16 },
    Once { a: u16, slot: u16 },
    Held { a: u16, ns: u64, slot: u16 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Trigger {
    /// The first step only (a pattern at the top of `check`).
    Start { slot: u16 },
    /// Every step where the value holds.
    Every(u16),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Ob {
    Now(u16),
    Eventually { a: u16, slot: u16 },
    Within { a: u16, ns: u64, slot: u16 },
    Until { a: u16, b: u16, slot: u16 },
    ForAtLeast { a: u16, ns: u64, slot: u16 },
}

#[derive(Clone, Debug, PartialEq)]
struct Check {
    trigger: Trigger,
    ob: Ob,
    /// The proposition ops it reads (for the message of a violation).
    atoms: Vec<u16>,
}

/// Why a step violated a property.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Why {
    /// The formula required at this step is false.
    False,
    /// `Within`: the limit passed (the trigger's time, ns).
    Late {
        /// When the obligation started (ns).
        since_ns: u64,
    },
    /// `ForAtLeast`: broken before the duration passed.
    TooShort {
        /// When the obligation ends (ns).
        until_ns: u64,
    },
    /// `Until`: the left side failed before the right side held.
    Broken,
    /// The task ended with the obligation pending (`Eventually`, `Until`, `Within`).
    NotBeforeEnd {
        /// When it started (ns; [`NONE`] in the model, which keeps no such times).
        since_ns: u64,
    },
}

/// A compiled property set.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertySet {
    defs: Vec<PropertyDef>,
    ops: Vec<Op>,
    /// The text of each proposition op (for messages).
    op_text: Vec<String>,
    checks: Vec<Check>,
    slots: Vec<SlotKind>,
    monitored_only: Vec<bool>,
    /// The leaves of each behaviour an `AnyRunning` names.
    kinds: Vec<Vec<mocaman_tree::NodeId>>,
}

struct Compiler<'n> {
    ops: Vec<Op>,
    op_text: Vec<String>,
    slots: Vec<SlotKind>,
    atoms: Vec<u16>,
    names: &'n dyn Fn(&Prop) -> String,
}

impl Compiler<'_> {
    fn push(&mut self, op: Op, text: String) -> u16 {
        self.ops.push(op);
        self.op_text.push(text);
        (self.ops.len() - 1) as u16
    }
    fn slot(&mut self, k: SlotKind) -> u16 {
        self.slots.push(k);
        (self.slots.len() - 1) as u16
    }
    fn state(&mut self, f: &Formula) -> u16 {
        match f {
            Formula::Prop(p) => {
                let t = (self.names)(p);
                let i = self.push(Op::Prop(*p), t);
                self.atoms.push(i);
                i
            }
            Formula::Not(a) => {
                let a = self.state(a);
                self.push(Op::Not(a), String::new())
            }
            Formula::And(v) | Formula::Or(v) => {
                let and = matches!(f, Formula::And(_));
                let mut it = v.iter();
                let Some(first) = it.next() else {
                    return self.push(Op::Prop(Prop::Const(and)), String::new());
                };
                let mut acc = self.state(first);
                for g in it {
                    let b = self.state(g);
                    acc = self.push(
                        if and { Op::And(acc, b) } else { Op::Or(acc, b) },
                        String::new(),
                    );
                }
                acc
            }
            Formula::Implies(a, b) => {
                let (a, b) = (self.state(a), self.state(b));
                self.push(Op::Implies(a, b), String::new())
            }
            Formula::Previous(a) => {
                let a = self.state(a);
                let slot = self.slot(SlotKind::Flag);
                self.push(Op::Previous { a, slot }, String::new())
            }
            Formula::Since(a, b) => {
                let (a, b) = (self.state(a), self.state(b));
                let slot = self.slot(SlotKind::Flag);
                self.push(Op::Since { a, b, slot }, String::new())
            }
            Formula::Once(a) => {
                let a = self.state(a);
                let slot = self.slot(SlotKind::Flag);
                self.push(Op::Once { a, slot }, String::new())
            }
            Formula::Held(ns, a) => {
                let a = self.state(a);
                let slot = self.slot(SlotKind::Since(*ns));
                self.push(Op::Held { a, ns: *ns, slot }, String::new())
            }
            // The parser admits temporal forms only at the top (`Compiler::check`).
            _ => self.push(Op::Prop(Prop::Const(false)), String::new()),
        }
    }
    fn future(&mut self, f: &Formula) -> Ob {
        match f {
            Formula::Eventually(a) => {
                let a = self.state(a);
                Ob::Eventually {
                    a,
                    slot: self.slot(SlotKind::Stamp),
                }
            }
            Formula::Until(a, b) => {
                let (a, b) = (self.state(a), self.state(b));
                Ob::Until {
                    a,
                    b,
                    slot: self.slot(SlotKind::Stamp),
                }
            }
            Formula::Within(ns, a) => {
                let a = self.state(a);
                Ob::Within {
                    a,
                    ns: *ns,
                    slot: self.slot(SlotKind::Deadline),
                }
            }
            Formula::ForAtLeast(ns, a) => {
                let a = self.state(a);
                Ob::ForAtLeast {
                    a,
                    ns: *ns,
                    slot: self.slot(SlotKind::Deadline),
                }
            }
            other => Ob::Now(self.state(other)),
        }
    }
    fn check(&mut self, f: &Formula) -> Check {
        self.atoms.clear();
        let (trigger, ob) = match f {
            Formula::Always(b) => match &**b {
                Formula::Implies(c, r) if r.is_future() => {
                    let c = self.state(c);
                    (Trigger::Every(c), self.future(r))
                }
                b if b.is_future() => {
                    let t = self.push(Op::Prop(Prop::Const(true)), String::new());
                    (Trigger::Every(t), self.future(b))
                }
                b => {
                    let t = self.push(Op::Prop(Prop::Const(true)), String::new());
                    (Trigger::Every(t), Ob::Now(self.state(b)))
                }
            },
            Formula::Never(a) => {
                let a = self.state(a);
                let n = self.push(Op::Not(a), String::new());
                let t = self.push(Op::Prop(Prop::Const(true)), String::new());
                (Trigger::Every(t), Ob::Now(n))
            }
            f => {
                let slot = self.slot(SlotKind::Flag);
                (Trigger::Start { slot }, self.future(f))
            }
        };
        let mut atoms = std::mem::take(&mut self.atoms);
        atoms.dedup();
        Check { trigger, ob, atoms }
    }
}

impl PropertySet {
    /// Compile `defs`; `names` gives a proposition's text (node names need the tree).
    pub fn compile(
        defs: Vec<PropertyDef>,
        kinds: Vec<Vec<mocaman_tree::NodeId>>,
        names: &dyn Fn(&Prop) -> String,
    ) -> Self {
        let mut c = Compiler {
            ops: Vec::new(),
            op_text: Vec::new(),
            slots: Vec::new(),
            atoms: Vec::new(),
            names,
        };
        let checks = defs.iter().map(|d| c.check(&d.check)).collect();
        let monitored_only = defs
            .iter()
            .map(|d| {
                let mut p = Vec::new();
                d.check.props(&mut p);
                p.iter().any(|p| !p.decidable_in_model())
            })
            .collect();
        Self {
            defs,
            ops: c.ops,
            op_text: c.op_text,
            checks,
            slots: c.slots,
            monitored_only,
            kinds,
        }
    }

    /// The properties, in order.
    pub fn defs(&self) -> &[PropertyDef] {
        &self.defs
    }
    /// How many.
    pub fn len(&self) -> usize {
        self.defs.len()
    }
    /// None.
    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }
    /// Property `i` reads a signal: the model checker cannot decide it.
    pub fn monitored_only(&self, i: usize) -> bool {
        self.monitored_only.get(i).copied().unwrap_or(false)
    }
    /// The index of the property called `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.defs.iter().position(|d| d.name == name)
    }
    /// The scratch buffer [`PropertySet::step`] needs (one value per op).
    pub fn scratch(&self) -> Vec<bool> {
        vec![false; self.ops.len()]
    }
    /// The memory before the first step.
    pub fn initial(&self) -> PropState {
        PropState {
            mem: self
                .slots
                .iter()
                .map(|k| match k {
                    SlotKind::Flag => 0,
                    _ => NONE,
                })
                .collect(),
        }
    }
    /// The kinds of the memory's slots.
    pub fn slot_kinds(&self) -> &[SlotKind] {
        &self.slots
    }

    /// Evaluate one step: `v` is the scratch (from [`PropertySet::scratch`]); `violated` is called
    /// with each property violated at this step (index, why, the step's values for
    /// [`PropertySet::message`]). Allocates nothing.
    pub fn step(
        &self,
        st: &mut PropState,
        f: &Frame,
        v: &mut [bool],
        mut violated: impl FnMut(usize, Why, &[bool]),
    ) {
        let now = f.now_ns;
        let mem = &mut st.mem;
        for (i, op) in self.ops.iter().enumerate() {
            let x = match *op {
                Op::Prop(p) => prop(&p, f, &self.kinds),
                Op::Not(a) => !v[a as usize],
                Op::And(a, b) => v[a as usize] && v[b as usize],
                Op::Or(a, b) => v[a as usize] || v[b as usize],
                Op::Implies(a, b) => !v[a as usize] || v[b as usize],
                Op::Previous { a, slot } => {
                    let was = mem[slot as usize] == 1;
                    mem[slot as usize] = v[a as usize] as u64;
                    was
                }
                Op::Since { a, b, slot } => {
                    let s = v[b as usize] || (v[a as usize] && mem[slot as usize] == 1);
                    mem[slot as usize] = s as u64;
                    s
                }
                Op::Once { a, slot } => {
                    let s = v[a as usize] || mem[slot as usize] == 1;
                    mem[slot as usize] = s as u64;
                    s
                }
                Op::Held { a, ns, slot } => {
                    if v[a as usize] {
                        let start = match mem[slot as usize] {
                            NONE => now,
                            t => t,
                        };
                        mem[slot as usize] = start;
                        now.saturating_sub(start) >= ns
                    } else {
                        mem[slot as usize] = NONE;
                        false
                    }
                }
            };
            v[i] = x;
        }
        for (k, c) in self.checks.iter().enumerate() {
            let fire = match c.trigger {
                Trigger::Start { slot } => {
                    let first = mem[slot as usize] == 0;
                    mem[slot as usize] = 1;
                    first
                }
                Trigger::Every(t) => v[t as usize],
            };
            match c.ob {
                Ob::Now(a) => {
                    if fire && !v[a as usize] {
                        violated(k, Why::False, v);
                    }
                }
                Ob::Eventually { a, slot } => {
                    let s = &mut mem[slot as usize];
                    if v[a as usize] {
                        *s = NONE;
                    } else if fire && *s == NONE {
                        *s = now;
                    }
                    if f.finished && *s != NONE {
                        violated(k, Why::NotBeforeEnd { since_ns: *s }, v);
                        *s = NONE;
                    }
                }
                Ob::Until { a, b, slot } => {
                    let s = &mut mem[slot as usize];
                    if v[b as usize] {
                        *s = NONE;
                    } else if fire || *s != NONE {
                        if !v[a as usize] {
                            violated(k, Why::Broken, v);
                            *s = NONE;
                        } else if *s == NONE {
                            *s = now;
                        }
                    }
                    if f.finished && *s != NONE {
                        violated(k, Why::NotBeforeEnd { since_ns: *s }, v);
                        *s = NONE;
                    }
                }
                Ob::Within { a, ns, slot } => {
                    let s = &mut mem[slot as usize];
                    if v[a as usize] {
                        *s = NONE;
                    } else {
                        if fire && *s == NONE {
                            *s = now.saturating_add(ns);
                        }
                        if *s != NONE && now > *s {
                            violated(
                                k,
                                Why::Late {
                                    since_ns: s.saturating_sub(ns),
                                },
                                v,
                            );
                            *s = NONE;
                        }
                    }
                    if f.finished && *s != NONE {
                        violated(
                            k,
                            Why::NotBeforeEnd {
                                since_ns: s.saturating_sub(ns),
                            },
                            v,
                        );
                        *s = NONE;
                    }
                }
                Ob::ForAtLeast { a, ns, slot } => {
                    let s = &mut mem[slot as usize];
                    if fire {
                        let end = now.saturating_add(ns);
                        *s = if *s == NONE { end } else { (*s).max(end) };
                    }
                    if *s != NONE && now >= *s {
                        *s = NONE;
                    }
                    if *s != NONE && !v[a as usize] {
                        violated(k, Why::TooShort { until_ns: *s }, v);
                        *s = NONE;
                    }
                }
            }
        }
    }

    /// The times after `now_ns` at which the memory makes something happen by itself (a `Held`
    /// becomes true, a `Within` limit passes one `period_ns` later, a `ForAtLeast` ends): the
    /// model checker's deadlines.
    pub fn deadlines(&self, st: &PropState, period_ns: u64, mut put: impl FnMut(u64)) {
        for op in &self.ops {
            if let Op::Held { ns, slot, .. } = *op
                && let Some(&t) = st.mem.get(slot as usize)
                && t != NONE
            {
                put(t.saturating_add(ns));
            }
        }
        for c in &self.checks {
            match c.ob {
                Ob::Within { slot, .. } => {
                    if let Some(&t) = st.mem.get(slot as usize)
                        && t != NONE
                    {
                        put(t.saturating_add(period_ns));
                    }
                }
                Ob::ForAtLeast { slot, .. } => {
                    if let Some(&t) = st.mem.get(slot as usize)
                        && t != NONE
                    {
                        put(t);
                    }
                }
                _ => {}
            }
        }
    }

    /// The model's time abstraction on the memory: every time shifted back by `dt_ns` (the state
    /// is then at `base_ns` again), a `Held` start older than its duration read as that old, and
    /// message-only stamps collapsed to `base_ns` (the model keeps only that they are set).
    pub fn shift(&self, st: &mut PropState, dt_ns: u64, base_ns: u64) {
        for (m, k) in st.mem.iter_mut().zip(&self.slots) {
            if *m == NONE {
                continue;
            }
            *m = match k {
                SlotKind::Flag => *m,
                SlotKind::Stamp => base_ns,
                SlotKind::Since(ns) => m.saturating_sub(dt_ns).max(base_ns.saturating_sub(*ns)),
                SlotKind::Deadline => m.saturating_sub(dt_ns),
            };
        }
    }

    /// The memory with every time forgotten (set or not kept), to compare two states but for time.
    pub fn timeless(&self, st: &PropState) -> PropState {
        PropState {
            mem: st
                .mem
                .iter()
                .zip(&self.slots)
                .map(|(m, k)| match k {
                    SlotKind::Flag => *m,
                    _ if *m == NONE => NONE,
                    _ => 0,
                })
                .collect(),
        }
    }

    /// What the property's propositions were at the step whose values are `v`
    /// (`Mode(conjoined)=true, Clamp(open)=true`).
    pub fn describe(&self, k: usize, v: &[bool]) -> String {
        let Some(c) = self.checks.get(k) else {
            return String::new();
        };
        let mut seen: Vec<&str> = Vec::new();
        let mut out: Vec<String> = Vec::new();
        for &a in &c.atoms {
            let t = self.op_text[a as usize].as_str();
            if t.is_empty() || seen.contains(&t) {
                continue;
            }
            seen.push(t);
            out.push(format!(
                "{t}={}",
                v.get(a as usize).copied().unwrap_or(false)
            ));
        }
        out.join(", ")
    }

    /// One line on a violation: the property, why, what its propositions were.
    pub fn message(&self, k: usize, why: Why, v: &[bool]) -> String {
        let name = self.defs.get(k).map_or("?", |d| d.name.as_str());
        let why = match why {
            Why::False => "its formula is false".to_string(),
            Why::Late { since_ns } => format!(
                "the limit passed (started at {:.3} s)",
                since_ns as f64 * 1e-9
            ),
            Why::TooShort { until_ns } => format!("broken before {:.3} s", until_ns as f64 * 1e-9),
            Why::Broken => "the condition before `until` failed first".to_string(),
            Why::NotBeforeEnd { since_ns } if since_ns == NONE => {
                "the task ended with it pending".to_string()
            }
            Why::NotBeforeEnd { since_ns } => format!(
                "the task ended with it pending since {:.3} s",
                since_ns as f64 * 1e-9
            ),
        };
        let seen = self.describe(k, v);
        if seen.is_empty() {
            format!("{name}: {why}")
        } else {
            format!("{name}: {why}; {seen}")
        }
    }

    /// The runtime's reaction to property `k`.
    pub fn on_violation(&self, k: usize) -> OnViolation {
        self.defs
            .get(k)
            .map_or(OnViolation::Report, |d| d.on_violation)
    }
}

fn prop(p: &Prop, f: &Frame, kinds: &[Vec<mocaman_tree::NodeId>]) -> bool {
    match *p {
        Prop::AnyRunning(i) => kinds.get(i as usize).is_some_and(|v| {
            v.iter().any(|n| {
                f.tree
                    .nodes
                    .get(n.0 as usize)
                    .is_some_and(|x| x.status == Status::Running)
            })
        }),
        Prop::Const(b) => b,
        Prop::Node(n, s) => f
            .tree
            .nodes
            .get(n.0 as usize)
            .is_some_and(|x| x.status == s),
        Prop::Task(s) => f.tree.nodes.first().is_some_and(|x| x.status == s),
        Prop::Mode(m) => matches!(
            (m, f.mode),
            (ModeIs::Startup, Mode::Startup)
                | (ModeIs::Autonomous, Mode::Autonomous)
                | (ModeIs::Conjoined, Mode::Conjoined(_))
                | (ModeIs::Hold, Mode::Hold)
                | (ModeIs::Fault, Mode::Fault(_))
        ),
        Prop::Priority(p) => f.mode == Mode::Conjoined(p),
        Prop::Request(r) => f.request == r,
        Prop::Clamp(closed) => f.clamp_closed == closed,
        Prop::Hand(h) => f.hand == h,
        Prop::HandCommand(close) => f.hand_close_commanded == close,
        Prop::Holding => f.holding,
        Prop::Gesture(g) => f.gesture == Some(g),
        Prop::Motion(m) => f.motion == m,
        Prop::ForceOver => f.force_over,
        Prop::Contended => f.contended,
        Prop::KeyBool(k, b) => f.keys.key_bool(k) == Some(b),
        Prop::KeySet(k) => f.keys.key_set(k),
        Prop::Signal(s, above, x) => f.signals.is_some_and(|sig| {
            let y = match s {
                Signal::ForceN => sig.force_n,
                Signal::EeSpeedMPerS => sig.ee_speed_m_per_s,
                Signal::BaseSpeedMPerS => sig.base_speed_m_per_s,
            };
            if above { y > x } else { y < x }
        }),
    }
}
