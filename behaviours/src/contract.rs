//! The abstract contract of each leaf: what it commands and when it may finish, in terms of a few
//! discrete facts about the world. The model checker (`verify/`) runs the tree engine's own tick
//! and the supervisor's own step with leaves that follow these contracts instead of the real
//! behaviours (whose trajectories, ramps and timers are continuous); each leaf file declares its
//! contract in its [`crate::leaf::Leaf`], next to its manifest.
//!
//! A contract over-approximates its behaviour: a `May` outcome can happen at any tick its facts
//! hold (a trajectory's end, a hand's timeout), a `Must` outcome happens at the first tick its facts
//! hold. `behaviours/tests/contracts.rs` checks every status and every command of the real leaves
//! on a table of worlds against their contracts; `verify/tests/monitor_in_sim.rs` checks, over
//! whole simulated runs of the shipped tasks, that every status the real behaviours return is one
//! their contract allows in that world.

/// A discrete fact about the world at a tick, as the leaf sees it (its [`crate::goal::Snapshot`], its
/// parameters and ports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fact {
    /// Always true.
    Always,
    /// The gesture named by the leaf's `gesture` parameter arrived this tick.
    GestureArrived,
    /// The supervisor's debounced clamp switch reads closed.
    ClampClosed,
    /// The switch reads open.
    ClampOpen,
    /// The supervisor is in conjoined mode.
    Conjoined,
    /// It is not.
    NotConjoined,
    /// The supervisor is autonomous.
    Autonomous,
    /// It is neither autonomous nor in a fault (hold, or conjoined).
    Waiting,
    /// It is in a fault.
    Fault,
    /// It is not.
    NotFault,
    /// The hand reports closed.
    HandClosed,
    /// The hand does not report closed.
    HandNotClosed,
    /// The hand reports open.
    HandOpen,
    /// The hand does not report open.
    HandNotOpen,
    /// Conjoined mode ended because the switch opened and the leaf's `on_unclamp` is `success`.
    UnclampAccepted,
    /// The key bound to port `key` holds the leaf's `expect` parameter.
    KeyIsExpected,
    /// It does not (or is not set).
    KeyIsNotExpected,
    /// The leaf's optional `duration_s` parameter is given.
    HasDuration,
    /// The leaf's `duration_s` has passed since it started (false when it has none).
    DurationElapsed,
    /// The leaf's `ramp_s` has passed since it started (true when it has none).
    RampElapsed,
    /// The leaf's timeout (`close_timeout_s`, `open_timeout_s`) has passed since it started
    /// (false when it has none).
    TimedOut,
}

/// A rule for one outcome: `Must` when every fact holds, or `May` when every fact holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rule {
    /// The outcome happens at the first tick its facts all hold.
    Must(&'static [Fact]),
    /// The outcome may happen at any tick its facts all hold.
    May(&'static [Fact]),
}

/// What a leaf writes to the task goal or the blackboard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Set {
    /// Mode request: hold still.
    ModeHold,
    /// Mode request: autonomous motion.
    ModeAutonomous,
    /// Mode request: autonomous motion that uses the human's pose (the approach).
    ModeAutonomousHuman,
    /// Mode request: conjoined.
    ModeConjoined,
    /// Priority: the leaf's `priority` parameter.
    PriorityFromParam,
    /// Reference: hold the current pose.
    ReferenceHold,
    /// Reference: a trajectory.
    ReferenceTrajectory,
    /// Reference: follow the admittance model.
    ReferenceFollow,
    /// Hand: close.
    HandClose,
    /// Hand: open.
    HandOpen,
    /// Stiffness: a ramp to the leaf's `stiffness_z_n_per_m`.
    StiffnessRamp,
    /// Tare the FT sensor before conjoined mode (part of the mode request).
    TareFt,
    /// Blackboard: the leaf's `value` parameter to the key bound to port `key`.
    PortFromParam,
    /// Blackboard: a measured value to the leaf's output port.
    PortMeasured,
}

impl Set {
    /// The resource (manifest `resources`) this command writes; `None` for the blackboard.
    pub fn resource(self) -> Option<&'static str> {
        use crate::resource::*;
        Some(match self {
            Set::ModeHold
            | Set::ModeAutonomous
            | Set::ModeAutonomousHuman
            | Set::ModeConjoined
            | Set::TareFt => MODE,
            Set::PriorityFromParam => PRIORITY,
            Set::ReferenceHold | Set::ReferenceTrajectory | Set::ReferenceFollow => REFERENCE,
            Set::HandClose | Set::HandOpen => HAND,
            Set::StiffnessRamp => STIFFNESS,
            Set::PortFromParam | Set::PortMeasured => return None,
        })
    }
}

/// A command, applied when every fact in `when` holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Command {
    /// The facts that must hold.
    pub when: &'static [Fact],
    /// What is written.
    pub set: Set,
}

impl Command {
    /// A command applied every time.
    pub const fn always(set: Set) -> Self {
        Self { when: &[], set }
    }
    /// A command applied when `when` holds.
    pub const fn when(when: &'static [Fact], set: Set) -> Self {
        Self { when, set }
    }
}

/// A leaf's contract.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Contract {
    /// Commands when it starts.
    pub on_start: &'static [Command],
    /// Commands on every tick, before the outcome.
    pub on_tick: &'static [Command],
    /// Commands when it is halted.
    pub on_halt: &'static [Command],
    /// When it succeeds.
    pub success: &'static [Rule],
    /// When it fails (with its manifest's first failure reason).
    pub failure: &'static [Rule],
}

impl Contract {
    /// What a contract leaves out when it writes `..Contract::NONE`: it commands nothing and
    /// never succeeds or fails.
    pub const NONE: Self = Self {
        on_start: &[],
        on_tick: &[],
        on_halt: &[],
        success: &[],
        failure: &[],
    };
}

/// The world as a contract sees it at a tick (from a [`crate::goal::Snapshot`] on the robot, from the
/// abstract world in the model checker).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct World {
    /// The gesture that arrived this tick.
    pub gesture: Option<mocaman_human::Gesture>,
    /// The supervisor's debounced switch.
    pub clamp_closed: bool,
    /// The supervisor's mode.
    pub mode: mocaman_safety::Mode,
    /// The hand reports closed.
    pub hand_closed: bool,
    /// The hand reports open.
    pub hand_open: bool,
    /// Why conjoined mode last ended.
    pub conjoined_end: Option<mocaman_safety::EndReason>,
    /// Time since the leaf started (ns): 0 at the tick it starts in. Read by the facts of its
    /// timers ([`Fact::DurationElapsed`], [`Fact::RampElapsed`], [`Fact::TimedOut`]).
    pub elapsed_ns: u64,
}

impl World {
    /// From a leaf's snapshot (the hand's thresholds are Grasp's and Release's), `elapsed_ns`
    /// after the leaf started.
    pub fn of(s: &crate::goal::Snapshot, elapsed_ns: u64) -> Self {
        Self {
            gesture: s.gesture,
            clamp_closed: s.clamp_closed,
            mode: s.mode,
            hand_closed: s.hand_closed(),
            hand_open: s.hand_open(),
            conjoined_end: s.conjoined_end,
            elapsed_ns,
        }
    }
}

/// A leaf's parameters and ports, as its contract's facts read them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafFacts {
    /// The `gesture` parameter.
    pub gesture: Option<mocaman_human::Gesture>,
    /// `on_unclamp: success`.
    pub unclamp_ok: bool,
    /// The key bound to port `key`.
    pub key: Option<mocaman_tree::KeyId>,
    /// The `expect` parameter.
    pub expect: bool,
    /// `duration_s` is given.
    pub has_duration: bool,
    /// `duration_s` (ns), if given.
    pub duration_ns: Option<u64>,
    /// `ramp_s` (ns), if the leaf has it.
    pub ramp_ns: Option<u64>,
    /// The timeout (`close_timeout_s` or `open_timeout_s`, ns), if the leaf has one.
    pub timeout_ns: Option<u64>,
}

impl LeafFacts {
    /// From a loaded leaf.
    pub fn of(l: &mocaman_tree::LeafSpec) -> Self {
        Self {
            gesture: l.choice("gesture").and_then(mocaman_human::Gesture::parse),
            unclamp_ok: l.choice("on_unclamp") == Some("success"),
            key: l.port("key"),
            expect: l.bool("expect").unwrap_or(true),
            has_duration: l.float("duration_s").is_some(),
            duration_ns: l.float("duration_s").map(secs_to_ns),
            ramp_ns: l.float("ramp_s").map(secs_to_ns),
            timeout_ns: l
                .float("close_timeout_s")
                .or_else(|| l.float("open_timeout_s"))
                .map(secs_to_ns),
        }
    }

    /// The leaf's timers (ns after its start at which a fact of its contract may change): its
    /// duration, ramp and timeout, those it has.
    pub fn timers_ns(&self) -> impl Iterator<Item = u64> + '_ {
        [self.duration_ns, self.ramp_ns, self.timeout_ns]
            .into_iter()
            .flatten()
    }

    /// Whether fact `f` can ever hold for this leaf (its parameters allow it): a rule that needs
    /// one that cannot never fires.
    pub fn can_hold(&self, f: Fact) -> bool {
        match f {
            Fact::HasDuration | Fact::DurationElapsed => self.duration_ns.is_some(),
            Fact::UnclampAccepted => self.unclamp_ok,
            Fact::TimedOut => self.timeout_ns.is_some(),
            _ => true,
        }
    }
}

/// Seconds to nanoseconds (negative: zero).
pub(crate) fn secs_to_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9).round() as u64
}

/// Whether fact `f` holds.
pub fn holds(f: Fact, w: &World, l: &LeafFacts, bb: &mocaman_tree::Blackboard) -> bool {
    let conj = w.mode.is_conjoined();
    match f {
        Fact::Always => true,
        Fact::GestureArrived => w.gesture.is_some() && w.gesture == l.gesture,
        Fact::ClampClosed => w.clamp_closed,
        Fact::ClampOpen => !w.clamp_closed,
        Fact::Conjoined => conj,
        Fact::NotConjoined => !conj,
        Fact::Autonomous => w.mode == mocaman_safety::Mode::Autonomous,
        Fact::Fault => matches!(w.mode, mocaman_safety::Mode::Fault(_)),
        Fact::Waiting => !matches!(
            w.mode,
            mocaman_safety::Mode::Autonomous | mocaman_safety::Mode::Fault(_)
        ),
        Fact::NotFault => !matches!(w.mode, mocaman_safety::Mode::Fault(_)),
        Fact::HandClosed => w.hand_closed,
        Fact::HandNotClosed => !w.hand_closed,
        Fact::HandOpen => w.hand_open,
        Fact::HandNotOpen => !w.hand_open,
        Fact::UnclampAccepted => {
            l.unclamp_ok && w.conjoined_end == Some(mocaman_safety::EndReason::SwitchOpened)
        }
        Fact::KeyIsExpected => l.key.and_then(|k| bb.bool(k)) == Some(l.expect),
        Fact::KeyIsNotExpected => l.key.and_then(|k| bb.bool(k)) != Some(l.expect),
        Fact::HasDuration => l.has_duration,
        Fact::DurationElapsed => l.duration_ns.is_some_and(|d| w.elapsed_ns >= d),
        Fact::RampElapsed => l.ramp_ns.is_none_or(|d| w.elapsed_ns >= d),
        Fact::TimedOut => l.timeout_ns.is_some_and(|d| w.elapsed_ns >= d),
    }
}

/// What a contract allows at a tick: the outcome forced by a `Must` rule, or the outcomes left
/// to choose from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Allowed {
    /// Forced: `Some(true)` success, `Some(false)` failure.
    pub forced: Option<bool>,
    /// Running allowed (when not forced).
    pub running: bool,
    /// Success allowed (when not forced).
    pub success: bool,
    /// Failure allowed (when not forced).
    pub failure: bool,
}

impl Allowed {
    /// Whether the contract allows a leaf status.
    pub fn allows(&self, s: mocaman_tree::LeafStatus) -> bool {
        use mocaman_tree::LeafStatus;
        match (self.forced, s) {
            (Some(true), LeafStatus::Success) | (Some(false), LeafStatus::Failure(_)) => true,
            (Some(_), _) => false,
            (None, LeafStatus::Running) => self.running,
            (None, LeafStatus::Success) => self.success,
            (None, LeafStatus::Failure(_)) => self.failure,
        }
    }
}

/// What contract `c` (of a leaf with `outcomes`) allows in world `w`. Call after its `on_tick`
/// commands have been applied (they may write the blackboard).
pub fn allowed(
    c: &Contract,
    outcomes: mocaman_tree::manifest::Outcomes,
    w: &World,
    l: &LeafFacts,
    bb: &mocaman_tree::Blackboard,
) -> Allowed {
    let all = |f: &[Fact]| f.iter().all(|x| holds(*x, w, l, bb));
    let must = |rules: &[Rule]| rules.iter().any(|r| matches!(r, Rule::Must(f) if all(f)));
    let may = |rules: &[Rule]| rules.iter().any(|r| matches!(r, Rule::May(f) if all(f)));
    let forced = if must(c.success) {
        Some(true)
    } else if must(c.failure) {
        Some(false)
    } else {
        None
    };
    Allowed {
        forced,
        running: outcomes.running,
        success: outcomes.success && may(c.success),
        failure: outcomes.failure && may(c.failure),
    }
}

fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(ch.to_lowercase());
        } else {
            out.push(ch);
        }
    }
    out
}

fn facts(f: &[Fact]) -> String {
    if f.is_empty() || f == [Fact::Always] {
        return "always".into();
    }
    f.iter()
        .map(|x| snake(&format!("{x:?}")))
        .collect::<Vec<_>>()
        .join(" and ")
}

fn commands(c: &[Command]) -> String {
    if c.is_empty() {
        return "nothing".into();
    }
    c.iter()
        .map(|x| {
            let what = snake(&format!("{:?}", x.set));
            if x.when.is_empty() {
                what
            } else {
                format!("{what} when {}", facts(x.when))
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn rules(r: &[Rule]) -> String {
    if r.is_empty() {
        return "never".into();
    }
    r.iter()
        .map(|x| match x {
            Rule::Must(f) if facts(f) == "always" => "at its first tick".to_string(),
            Rule::May(f) if facts(f) == "always" => "at any tick".to_string(),
            Rule::Must(f) => format!("at the first tick when {}", facts(f)),
            Rule::May(f) => format!("at any tick when {}", facts(f)),
        })
        .collect::<Vec<_>>()
        .join("; or ")
}

/// The contracts of the leaves `(name, contract)` as a Markdown section of the node reference.
pub fn markdown<'a>(contracts: impl IntoIterator<Item = (&'a str, &'a Contract)>) -> String {
    let mut s = String::from(
        "## Contracts (the leaves of the model checker)\n\n\
         `mocaman verify` runs each leaf as its contract (`behaviours/src/contract.rs`, declared next\n\
         to the manifest): what it commands, and when it succeeds or fails, in discrete facts of the\n\
         world. `behaviours/tests/contracts.rs` checks the real leaves' statuses and commands on a\n\
         table of worlds against these, `verify/tests/monitor_in_sim.rs` every status the real\n\
         behaviours return in simulated runs. See docs/verify.md.\n\n",
    );
    for (name, c) in contracts {
        s.push_str(&format!(
            "### {} (contract)\n\n- starts: {}\n- each tick: {}\n- halted: {}\n- succeeds: {}\n- fails: {}\n\n",
            name,
            commands(c.on_start),
            commands(c.on_tick),
            commands(c.on_halt),
            rules(c.success),
            rules(c.failure)
        ));
    }
    s
}
