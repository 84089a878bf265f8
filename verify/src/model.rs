//! The model: a state is the tree's own [`TreeState`], the blackboard, the supervisor's own
//! [`SupervisorState`], an abstract world and the task goal's discrete part; a step runs the
//! supervisor's own `step` and the engine's own `tick`, with leaves that follow their contracts
//! (`mocaman_behaviours::contract`).
//!
//! Each step the environment chooses: how far time advances (not at all, to one tree period before
//! the earliest pending deadline, or to it), a gesture (any gesture a leaf of the tree waits for),
//! whether the clamp switch changes, whether the FT sensor goes silent or comes back, whether the
//! interaction force is above the clamp capacity (when it can matter: conjoined or asking to be),
//! and whether a moving hand finishes. Each leaf ticked chooses any outcome its contract allows.
//!
//! Time is an abstraction of the real tree period: only the jumps to deadlines count. The steps
//! between two deadlines take no time in the model, so any number of events, in any order, can
//! happen between them (the real system spaces them by at least one 10 ms tick, a subset); a jump
//! lands at a deadline or one period before it, so that an event can come just before a timeout,
//! a hold's end, a debounce or a watchdog, or at it. Time is kept relative: a stored state is at
//! [`BASE_NS`], every stored time shifted so, and times nothing reads any more are forgotten. The
//! remaining times of the pending timers then take only values made of the tree's and the
//! supervisor's constants, so the number of states does not grow with the lengths of the timeouts.

use mocaman_behaviours::contract::{self as contract_mod, Command, Contract, LeafFacts, Set};
use mocaman_behaviours::{GestureGate, HandCommand, ModeRequest, contract_of};
use mocaman_human::Gesture;
use mocaman_safety::{
    EndReason, Event as SupEvent, Mode, Priority, SensorSample, SupervisorInput, SupervisorParams,
    SupervisorState, Verdict,
};
use mocaman_tree::{
    BbType, Blackboard, HaltProgress, KeyId, Kind, LeafDriver, LeafStatus, Sink, Status, TreeSpec,
    TreeState, Value,
};

use crate::props::{Observation, Property, commanders};
use mocaman_props::{Frame, HandIs, KeyRead, PropState, PropertySet, RequestIs};

/// The time of every stored state (ns): far from zero so that past times stay positive.
pub const BASE_NS: u64 = 1 << 50;

/// The SoftHand, abstractly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Hand {
    /// Open.
    Open,
    /// Closing (finishes when the environment says).
    Closing,
    /// Closed.
    Closed,
    /// Opening.
    Opening,
}

/// The abstract world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct World {
    /// The clamp's switch (true = closed).
    pub switch_closed: bool,
    /// The FT sensor is silent.
    pub ft_silent: bool,
    /// The hand.
    pub hand: Hand,
    /// The hand holds an object (it closed on one).
    pub holding: bool,
    /// Why conjoined mode last ended.
    pub conjoined_end: Option<EndReason>,
}

/// The discrete part of the task goal (what the supervisor and the world read).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GoalState {
    /// Mode request.
    pub mode: ModeRequest,
    /// Conjoined priority.
    pub priority: Priority,
    /// Hand command.
    pub hand: HandCommand,
}

/// A blackboard entry, abstractly (only booleans and integers are read by leaves' contracts).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    /// Not set.
    Unset,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// Set, value abstracted (float, vector, pose).
    Set,
}

/// A model state.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct State {
    /// The tree's run-time state.
    pub tree: TreeState,
    /// The blackboard.
    pub bb: Vec<Slot>,
    /// The supervisor.
    pub sup: SupervisorState,
    /// The world.
    pub world: World,
    /// The task goal.
    pub goal: GoalState,
    /// The written properties' memory (`mocaman_props::PropertySet::step`).
    pub props: PropState,
    /// Per leaf: when it started (ns), for a running leaf with timers (its `duration_s`, `ramp_s`,
    /// timeout: [`LeafFacts::timers_ns`]); 0 otherwise.
    pub clocks: Vec<u64>,
    /// The root's status after the last step.
    pub root: Status,
}

impl State {
    /// The task has finished (success or failure): no step follows.
    pub fn finished(&self) -> bool {
        matches!(self.root, Status::Success | Status::Failure)
    }
}

/// How far time advanced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Advance {
    /// The next tick; no time counted.
    Next,
    /// To one tree period before the earliest deadline.
    Before,
    /// To the earliest deadline.
    Deadline,
}

/// What the environment did in a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Env {
    /// How time advanced.
    pub advance: Advance,
    /// By how much (ns).
    pub dt_ns: u64,
    /// The gesture made, if any.
    pub gesture: Option<Gesture>,
    /// The switch changed.
    pub toggle_switch: bool,
    /// The FT sensor went silent or came back.
    pub toggle_ft: bool,
    /// The force was above the clamp capacity.
    pub force_over: bool,
    /// A moving hand finished.
    pub hand_done: bool,
}

impl Env {
    fn quiet(&self) -> bool {
        self.gesture.is_none()
            && !self.toggle_switch
            && !self.toggle_ft
            && !self.force_over
            && !self.hand_done
    }
}

/// Makes the choices of one step from a prefix, recording each choice point's arity, so that
/// every combination can be enumerated (an odometer over the choice points met).
#[derive(Debug, Default)]
pub struct Chooser {
    prefix: Vec<u8>,
    /// The choices made.
    pub taken: Vec<u8>,
    arity: Vec<u8>,
}

impl Chooser {
    /// Start with `prefix` (missing choices are 0).
    pub fn new(prefix: Vec<u8>) -> Self {
        Self {
            prefix,
            taken: Vec::new(),
            arity: Vec::new(),
        }
    }
    /// Choose among `n` options (n >= 1).
    pub fn choose(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let i = self.taken.len();
        let c = self.prefix.get(i).copied().unwrap_or(0).min(n as u8 - 1);
        self.taken.push(c);
        self.arity.push(n as u8);
        c as usize
    }
    /// The prefix of the next combination, or `None` when all have been made.
    pub fn next(&self) -> Option<Vec<u8>> {
        let i = (0..self.taken.len())
            .rev()
            .find(|&i| self.taken[i] + 1 < self.arity[i])?;
        let mut p = self.taken[..i].to_vec();
        p.push(self.taken[i] + 1);
        Some(p)
    }
}

/// One leaf, resolved for the model.
#[derive(Clone, Debug)]
struct LeafInfo {
    contract: &'static Contract,
    outcomes: mocaman_tree::manifest::Outcomes,
    facts: LeafFacts,
    priority: Priority,
    out_port: Option<KeyId>,
    value: bool,
    halt_ticks: u32,
    reason: &'static str,
}

/// The model of one tree.
pub struct Model<'a> {
    /// The tree.
    pub spec: &'a TreeSpec,
    /// The supervisor's settings.
    pub params: SupervisorParams,
    /// The tree period (ns).
    pub period_ns: u64,
    leaves: Vec<LeafInfo>,
    gestures: Vec<Gesture>,
    externals: Vec<KeyId>,
    key_types: Vec<BbType>,
    /// The task's written properties (the library's defaults and the task file's).
    pub props: PropertySet,
}

/// The result of one step.
#[derive(Clone, Debug)]
pub struct Step {
    /// The next state (canonical: at [`BASE_NS`]).
    pub next: State,
    /// What the environment did.
    pub env: Env,
    /// The supervisor's verdict.
    pub verdict: Verdict,
    /// What the monitor saw.
    pub observation: Observation,
    /// The properties violated in this step.
    pub violations: Vec<(Property, String)>,
    /// The step changed nothing but time (pruned by the search when the environment was quiet).
    pub idle: bool,
}

impl<'a> Model<'a> {
    /// The model of `spec`; errors name a leaf without a contract, or a property that does not
    /// compile (positioned in the task file).
    pub fn new(spec: &'a TreeSpec, params: SupervisorParams) -> Result<Self, String> {
        let props = mocaman_props::properties_of(spec).map_err(|d| {
            d.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        let mut leaves = Vec::with_capacity(spec.leaves.len());
        let mut gestures = Vec::new();
        for l in &spec.leaves {
            let c = contract_of(l.manifest.name).ok_or_else(|| {
                format!(
                    "{}: leaf `{}` has no contract: the model checker cannot run it",
                    spec.location(l.node),
                    l.manifest.name
                )
            })?;
            let facts = LeafFacts::of(l);
            if let Some(g) = facts.gesture
                && !gestures.contains(&g)
            {
                gestures.push(g);
            }
            let out_port = l
                .manifest
                .ports
                .iter()
                .enumerate()
                .find(|(_, p)| p.dir == mocaman_tree::manifest::Direction::Out)
                .and_then(|(i, _)| l.ports.get(i).copied().flatten());
            leaves.push(LeafInfo {
                contract: c,
                outcomes: l.manifest.outcomes,
                facts,
                priority: if l.choice("priority") == Some("base") {
                    Priority::Base
                } else {
                    Priority::Arm
                },
                out_port,
                value: l.bool("value").unwrap_or(false),
                halt_ticks: l.manifest.halt_ticks,
                reason: l
                    .manifest
                    .failure_reasons
                    .first()
                    .copied()
                    .unwrap_or("failed"),
            });
        }
        gestures.sort();
        let externals = spec
            .keys
            .iter()
            .enumerate()
            .filter(|(_, k)| k.external.is_some())
            .map(|(i, _)| KeyId(i as u16))
            .collect();
        Ok(Self {
            spec,
            params,
            period_ns: 10_000_000,
            leaves,
            gestures,
            externals,
            key_types: spec.key_types(),
            props,
        })
    }

    /// The gestures the environment may make (those a leaf waits for).
    pub fn gestures(&self) -> &[Gesture] {
        &self.gestures
    }

    /// The initial state: tree idle, supervisor starting, clamp open, hand open.
    pub fn initial(&self) -> State {
        let bb = self.spec.blackboard();
        State {
            tree: TreeState::new(self.spec),
            bb: self.slots(&bb),
            sup: SupervisorState::new(),
            world: World {
                switch_closed: false,
                ft_silent: false,
                hand: Hand::Open,
                holding: false,
                conjoined_end: None,
            },
            goal: GoalState {
                mode: ModeRequest::Hold,
                priority: Priority::Arm,
                hand: HandCommand::Open,
            },
            props: self.props.initial(),
            clocks: vec![0; self.leaves.len()],
            root: Status::Idle,
        }
    }

    fn slots(&self, bb: &Blackboard) -> Vec<Slot> {
        (0..bb.len())
            .map(|i| match bb.get(KeyId(i as u16)) {
                None => Slot::Unset,
                Some(Value::Bool(b)) => Slot::Bool(b),
                Some(Value::Int(v)) => Slot::Int(v),
                Some(_) => Slot::Set,
            })
            .collect()
    }

    fn blackboard(&self, slots: &[Slot]) -> Blackboard {
        let types = &self.key_types;
        let mut bb = Blackboard::new(types);
        for (i, (s, t)) in slots.iter().zip(types).enumerate() {
            let v = match s {
                Slot::Unset => continue,
                Slot::Bool(b) => Value::Bool(*b),
                Slot::Int(v) => Value::Int(*v),
                Slot::Set => Value::zero(*t),
            };
            bb.set(KeyId(i as u16), v);
        }
        bb
    }

    /// The earliest time after [`BASE_NS`] at which something pending happens by itself: a
    /// timeout fires, a delay ends, the supervisor's hold ends (long timers), the switch's
    /// debounce ends or the FT watchdog trips (short timers, tens of milliseconds). The flag is
    /// true when the earliest is a short timer.
    pub fn deadline(&self, s: &State) -> Option<(u64, bool)> {
        let mut d: Option<(u64, bool)> = None;
        let mut put = |t: u64, short: bool| {
            if t > BASE_NS && d.is_none_or(|(x, _)| t < x) {
                d = Some((t, short));
            }
        };
        for (i, n) in self.spec.nodes.iter().enumerate() {
            let ns = &s.tree.nodes[i];
            if ns.status != Status::Running {
                continue;
            }
            match n.kind {
                // A timeout fires at the first tick after its deadline: one period after it.
                Kind::Timeout { .. } => put(ns.time_ns.saturating_add(self.period_ns), false),
                Kind::Delay { delay_ns } => put(ns.time_ns.saturating_add(delay_ns), false),
                // A leaf's timers: its facts change when they pass.
                Kind::Leaf(l) => {
                    if let (Some(info), Some(&c)) =
                        (self.leaves.get(l as usize), s.clocks.get(l as usize))
                    {
                        for t in info.facts.timers_ns() {
                            put(c.saturating_add(t), false);
                        }
                    }
                }
                _ => {}
            }
        }
        if s.sup.mode == Mode::Hold {
            put(s.sup.hold_until_ns, false);
        }
        self.props
            .deadlines(&s.props, self.period_ns, |t| put(t, false));
        if s.world.switch_closed
            && !s.sup.switch_closed
            && let Some(t) = s.sup.switch_closed_since_ns
        {
            put(t.saturating_add(self.params.debounce_ns), true);
        }
        // In a fault (which stays) the watchdog changes nothing: not a deadline, or it would be
        // the earliest for ever and no long timer would ever be reached.
        if s.world.ft_silent
            && !matches!(s.sup.mode, Mode::Fault(_))
            && let Some(t) = s.sup.ft_stamp_ns
        {
            // The watchdog trips at the first tick after its timeout.
            put(
                t.saturating_add(self.params.ft_timeout_ns)
                    .saturating_add(self.period_ns),
                true,
            );
        }
        d
    }

    /// One step from `s` with the choices of `ch`; events of the tree tick go to `sink`.
    pub fn step<S: Sink>(&self, s: &State, ch: &mut Chooser, sink: &mut S) -> Step {
        let mut st = s.clone();
        // The environment.
        let deadline = self.deadline(s).map(|(d, short)| (d - BASE_NS, short));
        // At most three ways to advance the clock, on the stack (this runs for every combination
        // of choices of every state).
        let mut advances = [(Advance::Next, 0, false); 3];
        let mut n_advances = 1;
        if let Some((d, short)) = deadline {
            if !short && d > 2 * self.period_ns {
                advances[n_advances] = (Advance::Before, d - self.period_ns, false);
                n_advances += 1;
            }
            advances[n_advances] = (Advance::Deadline, d, short);
            n_advances += 1;
        }
        let (advance, dt, short) = advances[ch.choose(n_advances)];
        // A jump to a short timer's deadline does not age the long timers: tens of milliseconds
        // are nothing to a timeout or a hold, and counting them would make the long timers'
        // remaining times take a new value at every switch bounce.
        let dt_long = if short { 0 } else { dt };
        let now = BASE_NS + dt;
        let g = ch.choose(self.gestures.len() + 1);
        let gesture = (g > 0).then(|| self.gestures[g - 1]);
        let toggle_switch = ch.choose(2) == 1;
        // In a fault (which stays: no leaf asks for a reset) the FT sensor and the force no longer
        // matter.
        let faulted = matches!(s.sup.mode, Mode::Fault(_));
        let toggle_ft = !faulted && ch.choose(2) == 1;
        let force_can_matter =
            !faulted && (s.sup.mode.is_conjoined() || s.goal.mode == ModeRequest::Conjoined);
        let force_over = force_can_matter && ch.choose(2) == 1;
        let moving = matches!(st.world.hand, Hand::Closing | Hand::Opening);
        let hand_done = moving && ch.choose(2) == 1;
        let env = Env {
            advance,
            dt_ns: dt,
            gesture,
            toggle_switch,
            toggle_ft,
            force_over,
            hand_done,
        };
        let w = &mut st.world;
        if toggle_switch {
            w.switch_closed = !w.switch_closed;
        }
        if toggle_ft {
            w.ft_silent = !w.ft_silent;
        }
        if hand_done {
            match w.hand {
                Hand::Closing => {
                    w.hand = Hand::Closed;
                    w.holding = true;
                }
                Hand::Opening => {
                    w.hand = Hand::Open;
                    w.holding = false;
                }
                _ => {}
            }
        }
        // The supervisor's own step.
        let fresh = SensorSample {
            stamp_ns: now,
            finite: true,
        };
        let over = self.params.force_limit_n * 1.5;
        let input = SupervisorInput {
            now_ns: now,
            switch_closed: st.world.switch_closed,
            ft_stamp_ns: if st.world.ft_silent {
                st.sup.ft_stamp_ns.unwrap_or(0)
            } else {
                now
            },
            ft_raw: [0.0; 6],
            wrench_sensor: if force_over {
                [over, 0.0, 0.0, 0.0, 0.0, 0.0]
            } else {
                [0.0; 6]
            },
            joints: fresh,
            human_pose: Some(fresh),
            request: match st.goal.mode {
                ModeRequest::Hold => mocaman_safety::Request::Hold,
                ModeRequest::Autonomous { uses_human_pose } => {
                    mocaman_safety::Request::Autonomous { uses_human_pose }
                }
                ModeRequest::Conjoined => mocaman_safety::Request::Conjoined(st.goal.priority),
            },
        };
        let mode_before = st.sup.mode;
        let verdict = st.sup.step(&self.params, &input);
        if let Some(SupEvent::ConjoinedEnded(r)) = verdict.event {
            st.world.conjoined_end = Some(r);
        }
        // The engine's own tick, with the contracts as leaves.
        if !s.finished() {
            let mut bb = self.blackboard(&st.bb);
            for k in &self.externals {
                if let Some(t) = self.spec.keys.get(k.0 as usize).map(|k| k.ty) {
                    bb.set(*k, Value::zero(t));
                }
            }
            let mut driver = AbstractLeaves {
                model: self,
                ch: &mut *ch,
                world: contract_mod::World {
                    gesture,
                    clamp_closed: st.sup.switch_closed,
                    mode: verdict.mode,
                    hand_closed: st.world.hand == Hand::Closed,
                    hand_open: st.world.hand == Hand::Open,
                    conjoined_end: st.world.conjoined_end,
                    elapsed_ns: 0,
                },
                goal: &mut st.goal,
                clocks: &mut st.clocks,
                gate: GestureGate::default(),
            };
            let r = st.tree.tick(self.spec, &mut bb, &mut driver, now, sink);
            st.root = r.status;
            st.bb = self.slots(&bb);
        }
        // The hand follows its command.
        match (st.goal.hand, st.world.hand) {
            (HandCommand::Close, Hand::Open | Hand::Opening) => st.world.hand = Hand::Closing,
            (HandCommand::Open, Hand::Closed | Hand::Closing) => st.world.hand = Hand::Opening,
            _ => {}
        }
        let observation = Observation {
            now_ns: now,
            switch_closed: st.world.switch_closed,
            mode_before,
            mode_after: verdict.mode,
            force_over,
            motion: verdict.motion,
            root: st.root,
            holding: st.world.holding,
            commanders: commanders(self.spec, &st.tree),
        };
        let frame = Frame {
            now_ns: now,
            tree: &st.tree,
            keys: &Slots(&st.bb),
            mode: verdict.mode,
            request: RequestIs::from(st.goal.mode),
            clamp_closed: st.world.switch_closed,
            hand: match st.world.hand {
                Hand::Open => HandIs::Open,
                Hand::Closing => HandIs::Closing,
                Hand::Closed => HandIs::Closed,
                Hand::Opening => HandIs::Opening,
            },
            hand_close_commanded: st.goal.hand == HandCommand::Close,
            holding: st.world.holding,
            gesture,
            motion: verdict.motion,
            force_over,
            contended: observation.commanders.iter().any(|n| *n > 1),
            signals: None,
            finished: st.finished() && !s.finished(),
        };
        let mut values = self.props.scratch();
        let mut violations: Vec<(Property, String)> = Vec::new();
        let props = &self.props;
        props.step(&mut st.props, &frame, &mut values, |k, why, v| {
            if !props.monitored_only(k) {
                violations.push((Property::Written(k as u16), props.message(k, why, v)));
            }
        });
        self.canonicalise(&mut st, dt, dt_long);
        let idle =
            advance == Advance::Next && env.quiet() && self.timeless(&st) == self.timeless(s);
        Step {
            next: st,
            env,
            verdict,
            observation,
            violations,
            idle,
        }
    }

    /// Shift every stored time back by `dt` (the state is then at [`BASE_NS`] again), the long
    /// timers' by `dt_long`, and forget times nothing reads any more.
    fn canonicalise(&self, s: &mut State, dt: u64, dt_long: u64) {
        let back = |t: u64| t.saturating_sub(dt);
        let back_long = |t: u64| t.saturating_sub(dt_long);
        for (i, n) in self.spec.nodes.iter().enumerate() {
            let ns = &mut s.tree.nodes[i];
            if let Kind::Leaf(l) = n.kind
                && let (Some(info), Some(c)) =
                    (self.leaves.get(l as usize), s.clocks.get_mut(l as usize))
            {
                // A clock older than the leaf's longest timer reads as that old: its facts are the
                // same.
                *c = match info.facts.timers_ns().max() {
                    Some(longest) if ns.status == Status::Running => {
                        back_long(*c).max(BASE_NS - longest)
                    }
                    _ => 0,
                };
            }
            if ns.status == Status::Running {
                match n.kind {
                    Kind::Timeout { .. } => ns.time_ns = back_long(ns.time_ns),
                    // A delay that has passed reads the same however long ago it passed.
                    Kind::Delay { delay_ns } => {
                        ns.time_ns = back_long(ns.time_ns).max(BASE_NS - delay_ns)
                    }
                    _ => {}
                }
            } else {
                // Read again only after a restart, which resets them (engine/tree/src/tick.rs).
                ns.time_ns = 0;
                if matches!(n.kind, Kind::Retry { .. } | Kind::Repeat { .. }) {
                    ns.count = 0;
                }
            }
            // A count nothing compares with: a `Repeat` forever never reads its own.
            if matches!(n.kind, Kind::Repeat { times: None }) {
                ns.count = 0;
                if matches!(n.kind, Kind::Sequence { .. } | Kind::Fallback { .. }) {
                    ns.current = 0;
                }
            }
            // A reason is read only from a node that has just failed, or from a latched failure.
            if ns.status != Status::Failure && ns.latched != Some(Status::Failure) {
                ns.reason = None;
            }
        }
        let sup = &mut s.sup;
        sup.last_now_ns = sup.last_now_ns.map(back);
        sup.hold_until_ns = if sup.mode == Mode::Hold {
            back_long(sup.hold_until_ns)
        } else {
            0
        };
        sup.switch_closed_since_ns = match sup.switch_closed_since_ns {
            Some(_) if sup.switch_closed => Some(0),
            t => t.map(back),
        };
        sup.ft_stamp_ns = sup.ft_stamp_ns.map(back);
        sup.joint_stamp_ns = sup.joint_stamp_ns.map(back);
        sup.human_stamp_ns = sup.human_stamp_ns.map(back);
        if matches!(sup.mode, Mode::Fault(_)) {
            // A fault stays (no leaf asks for a reset): the stamps no longer matter.
            sup.ft_stamp_ns = Some(BASE_NS);
        }
        self.props.shift(&mut s.props, dt_long, BASE_NS);
    }

    /// The state with every time forgotten (to see whether a step changed anything but time).
    fn timeless(&self, s: &State) -> State {
        let mut t = s.clone();
        for n in &mut t.tree.nodes {
            n.time_ns = 0;
        }
        t.sup.last_now_ns = None;
        t.sup.hold_until_ns = 0;
        t.sup.switch_closed_since_ns = t.sup.switch_closed_since_ns.map(|_| 0);
        t.sup.ft_stamp_ns = t.sup.ft_stamp_ns.map(|_| 0);
        t.sup.joint_stamp_ns = t.sup.joint_stamp_ns.map(|_| 0);
        t.sup.human_stamp_ns = t.sup.human_stamp_ns.map(|_| 0);
        t.props = self.props.timeless(&t.props);
        t.clocks.iter_mut().for_each(|c| *c = 0);
        t
    }

    /// Every property the model decides, in report order: the written ones (those that read a
    /// signal are monitored only, see [`Model::monitored_only`]), then the reachability ones.
    pub fn properties(&self) -> Vec<Property> {
        (0..self.props.len())
            .map(|i| Property::Written(i as u16))
            .chain(Property::REACHABILITY)
            .collect()
    }
    /// The property called `name`.
    pub fn property(&self, name: &str) -> Option<Property> {
        self.properties()
            .into_iter()
            .find(|p| self.name(*p) == name)
    }
    /// A property's name.
    pub fn name(&self, p: Property) -> &str {
        match p {
            Property::Written(i) => self
                .props
                .defs()
                .get(i as usize)
                .map_or("?", |d| d.name.as_str()),
            other => other.reachability_name().unwrap_or("?"),
        }
    }
    /// What it says (and, for a mistake the library knows, what the robot would do).
    pub fn doc(&self, p: Property) -> String {
        match p {
            Property::Written(i) => self
                .props
                .defs()
                .get(i as usize)
                .map_or(String::new(), |d| match &d.consequence {
                    Some(c) => format!("{}; else {c}", d.doc),
                    None => d.doc.clone(),
                }),
            other => other.reachability_doc().unwrap_or("").to_string(),
        }
    }
    /// A written property that reads a run's signal: the model cannot decide it.
    pub fn monitored_only(&self, p: Property) -> bool {
        matches!(p, Property::Written(i) if self.props.monitored_only(i as usize))
    }
}

/// The model's blackboard slots as the property evaluator reads them.
struct Slots<'a>(&'a [Slot]);

impl KeyRead for Slots<'_> {
    fn key_bool(&self, k: KeyId) -> Option<bool> {
        match self.0.get(k.0 as usize) {
            Some(Slot::Bool(b)) => Some(*b),
            _ => None,
        }
    }
    fn key_set(&self, k: KeyId) -> bool {
        self.0
            .get(k.0 as usize)
            .is_some_and(|s| !matches!(s, Slot::Unset))
    }
}

/// The leaves, as their contracts: outcomes chosen by the [`Chooser`].
struct AbstractLeaves<'m, 'a, 'c> {
    model: &'m Model<'a>,
    ch: &'c mut Chooser,
    world: contract_mod::World,
    goal: &'c mut GoalState,
    /// The leaves' start times ([`State::clocks`]).
    clocks: &'c mut Vec<u64>,
    /// The real drivers' rule: the leaf that starts in a tick does not see its gesture.
    gate: GestureGate,
}

impl AbstractLeaves<'_, '_, '_> {
    fn apply(
        &mut self,
        world: &contract_mod::World,
        leaf: &LeafInfo,
        bb: &mut Blackboard,
        cmds: &[Command],
    ) {
        for c in cmds {
            if !c
                .when
                .iter()
                .all(|f| contract_mod::holds(*f, world, &leaf.facts, bb))
            {
                continue;
            }
            let g = &mut *self.goal;
            match c.set {
                Set::ModeHold => g.mode = ModeRequest::Hold,
                Set::ModeAutonomous => {
                    g.mode = ModeRequest::Autonomous {
                        uses_human_pose: false,
                    }
                }
                Set::ModeAutonomousHuman => {
                    g.mode = ModeRequest::Autonomous {
                        uses_human_pose: true,
                    }
                }
                Set::ModeConjoined => g.mode = ModeRequest::Conjoined,
                Set::PriorityFromParam => g.priority = leaf.priority,
                Set::HandClose => g.hand = HandCommand::Close,
                Set::HandOpen => g.hand = HandCommand::Open,
                Set::ReferenceHold
                | Set::ReferenceTrajectory
                | Set::ReferenceFollow
                | Set::StiffnessRamp
                | Set::TareFt => {}
                Set::PortFromParam => {
                    if let Some(k) = leaf.facts.key {
                        bb.set(k, Value::Bool(leaf.value));
                    }
                }
                Set::PortMeasured => {
                    if let Some(k) = leaf.out_port {
                        let ty = self
                            .model
                            .spec
                            .keys
                            .get(k.0 as usize)
                            .map_or(BbType::Pose, |k| k.ty);
                        bb.set(k, Value::zero(ty));
                    }
                }
            }
        }
    }
}

impl LeafDriver for AbstractLeaves<'_, '_, '_> {
    fn start(&mut self, leaf: u16, bb: &Blackboard, now_ns: u64) {
        let Some(info) = self.model.leaves.get(leaf as usize).cloned() else {
            return;
        };
        self.gate.start(leaf);
        if info.facts.timers_ns().next().is_some()
            && let Some(c) = self.clocks.get_mut(leaf as usize)
        {
            *c = now_ns;
        }
        let mut b = bb.clone();
        let world = self.world;
        self.apply(&world, &info, &mut b, info.contract.on_start);
    }
    fn tick(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        let Some(info) = self.model.leaves.get(leaf as usize).cloned() else {
            return LeafStatus::Failure("no contract");
        };
        let mut world = self.world;
        world.elapsed_ns =
            now_ns.saturating_sub(self.clocks.get(leaf as usize).copied().unwrap_or(now_ns));
        world.gesture = self.gate.visible(leaf, world.gesture);
        self.apply(&world, &info, bb, info.contract.on_tick);
        let a = contract_mod::allowed(info.contract, info.outcomes, &world, &info.facts, bb);
        match a.forced {
            Some(true) => return LeafStatus::Success,
            Some(false) => return LeafStatus::Failure(info.reason),
            None => {}
        }
        let mut options = [LeafStatus::Running; 3];
        let mut n = 0;
        for (ok, s) in [
            (a.running, LeafStatus::Running),
            (a.success, LeafStatus::Success),
            (a.failure, LeafStatus::Failure(info.reason)),
        ] {
            if ok {
                options[n] = s;
                n += 1;
            }
        }
        if n == 0 {
            return LeafStatus::Failure("the contract allows no outcome here");
        }
        options[self.ch.choose(n)]
    }
    fn halt(&mut self, leaf: u16, bb: &mut Blackboard, _now_ns: u64) -> HaltProgress {
        let Some(info) = self.model.leaves.get(leaf as usize).cloned() else {
            return HaltProgress::Done;
        };
        let world = self.world;
        self.apply(&world, &info, bb, info.contract.on_halt);
        // A leaf may take up to its manifest's bound to halt, and longer (an overrun, which the
        // engine reports and drops).
        if info.halt_ticks > 0 && self.ch.choose(2) == 1 {
            HaltProgress::Pending
        } else {
            HaltProgress::Done
        }
    }
}
