//! The tick: one pass over the tree at time `now_ns`, allocation-free.
//!
//! The rules follow py_trees 2.6 (`composites.py`, `decorators.py`) node for node, so that the
//! status traces agree (checked by `tests/semantics/pytrees_crosscheck.py`); where we differ, it
//! is on purpose and written in `docs/tree.md`:
//! - halting is a protocol, not a call: a leaf may need several ticks to halt (its manifest gives
//!   the bound); while any halt is pending, the next ticks only drive the halts, then the tree;
//! - `Parallel` also has a threshold policy, `Delay` exists, and time is an input, never a clock.

use crate::blackboard::Blackboard;
use crate::spec::{Kind, NodeId, ParallelPolicy, RunOncePolicy, TreeSpec};

/// A node's status. `Idle` is py_trees' INVALID: not started, or halted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Status {
    /// Not started, or halted.
    #[default]
    Idle,
    /// Started and not finished.
    Running,
    /// Finished, succeeded.
    Success,
    /// Finished, failed.
    Failure,
}

impl Status {
    /// Upper-case name, as in py_trees traces.
    pub fn name(self) -> &'static str {
        match self {
            Status::Idle => "IDLE",
            Status::Running => "RUNNING",
            Status::Success => "SUCCESS",
            Status::Failure => "FAILURE",
        }
    }
}

/// Why a node failed: the node where the failure started and a fixed text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Reason {
    /// The node that first failed (a leaf, or a decorator such as `Timeout`).
    pub node: NodeId,
    /// What happened.
    pub text: &'static str,
}

/// What a leaf's tick returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LeafStatus {
    /// Not finished.
    Running,
    /// Finished, succeeded.
    Success,
    /// Finished, failed, with a reason from the leaf's manifest.
    Failure(&'static str),
}

/// Whether a halt has finished.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HaltProgress {
    /// Halted.
    Done,
    /// Needs more ticks.
    Pending,
}

/// Runs the leaves. The tree engine knows nothing of what they do.
pub trait LeafDriver {
    /// The leaf starts (py_trees `initialise`): called before its first tick after being idle or
    /// finished.
    fn start(&mut self, leaf: u16, bb: &Blackboard, now_ns: u64);
    /// One tick of the leaf.
    fn tick(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> LeafStatus;
    /// Halt the running leaf; called again on each following tick while it returns `Pending`.
    fn halt(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> HaltProgress;
}

/// What happened during a tick, for traces and logs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Event {
    /// A node was ticked and ended the tick with this status.
    Tick {
        /// The node.
        node: NodeId,
        /// Its status after the tick.
        status: Status,
    },
    /// A running leaf was asked to halt.
    Halt {
        /// The leaf's node.
        node: NodeId,
    },
    /// A leaf's halt needs more ticks.
    HaltPending {
        /// The leaf's node.
        node: NodeId,
    },
    /// A pending halt finished.
    HaltDone {
        /// The leaf's node.
        node: NodeId,
    },
    /// A leaf took longer to halt than its manifest allows; it is dropped (and the runtime must
    /// treat this as a fault).
    HaltOverrun {
        /// The leaf's node.
        node: NodeId,
    },
}

/// Receives events. `()` ignores them; `Vec<Event>` collects them (tools only: it allocates).
pub trait Sink {
    /// One event.
    fn event(&mut self, e: Event);
}

impl Sink for () {
    fn event(&mut self, _: Event) {}
}

impl Sink for Vec<Event> {
    fn event(&mut self, e: Event) {
        self.push(e);
    }
}

/// The run-time state of one node: plain data, `Copy + Hash` (the model checker stores it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct NodeState {
    /// Status after its last tick or halt.
    pub status: Status,
    /// Composites: index of the current child (`u16::MAX`: none).
    pub current: u16,
    /// Retry: failures so far; Repeat: successes so far.
    pub count: u32,
    /// Timeout: deadline (ns); Delay: start time (ns).
    pub time_ns: u64,
    /// RunOnce: the latched status.
    pub latched: Option<Status>,
    /// The reason of the last failure.
    pub reason: Option<Reason>,
}

/// A leaf whose halt is pending, and the ticks it has taken so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PendingHalt {
    /// The leaf's node.
    pub node: NodeId,
    /// The leaf.
    pub leaf: u16,
    /// Ticks spent halting after the tick that asked.
    pub ticks: u32,
}

/// What one tick returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TickResult {
    /// The root's status (`Running` while halts are pending).
    pub status: Status,
    /// Why the root failed.
    pub reason: Option<Reason>,
    /// Halts still pending after this tick (the tree itself was not ticked if true at the start).
    pub halting: bool,
}

/// The run-time state of a tree (its definition is the [`TreeSpec`]).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TreeState {
    /// One entry per node of the spec.
    pub nodes: Vec<NodeState>,
    /// Halts in progress (capacity: the number of leaves, so pushing never allocates).
    pub pending: Vec<PendingHalt>,
}

const NONE: u16 = u16::MAX;

impl TreeState {
    /// All nodes idle.
    pub fn new(spec: &TreeSpec) -> Self {
        let init = NodeState {
            current: NONE,
            ..NodeState::default()
        };
        Self {
            nodes: vec![init; spec.nodes.len()],
            pending: Vec::with_capacity(spec.leaves.len()),
        }
    }

    /// The status of a node.
    pub fn status(&self, n: NodeId) -> Status {
        self.nodes[n.0 as usize].status
    }

    /// The running leaves of `spec` (node indices, ascending): where a model checker's state and
    /// a simulated run's are compared.
    pub fn running_leaves(&self, spec: &TreeSpec) -> Vec<usize> {
        spec.nodes
            .iter()
            .enumerate()
            .filter(|(i, n)| {
                matches!(n.kind, Kind::Leaf(_))
                    && self
                        .nodes
                        .get(*i)
                        .is_some_and(|x| x.status == Status::Running)
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// One tick at `now_ns`: first drive pending halts; if none remain, tick the root.
    pub fn tick<D: LeafDriver, S: Sink>(
        &mut self,
        spec: &TreeSpec,
        bb: &mut Blackboard,
        driver: &mut D,
        now_ns: u64,
        sink: &mut S,
    ) -> TickResult {
        let mut cx = Cx {
            spec,
            st: self,
            bb,
            driver,
            now: now_ns,
            sink,
        };
        if cx.drive_halts() {
            return TickResult {
                status: Status::Running,
                reason: None,
                halting: true,
            };
        }
        let status = cx.tick(TreeSpec::ROOT);
        let reason = if status == Status::Failure {
            cx.st.nodes[0].reason
        } else {
            None
        };
        TickResult {
            status,
            reason,
            halting: !cx.st.pending.is_empty(),
        }
    }

    /// Halt the whole tree (every running node, children first). Pending halts are driven by the
    /// following ticks, or by [`TreeState::drive_halts`].
    pub fn halt<D: LeafDriver, S: Sink>(
        &mut self,
        spec: &TreeSpec,
        bb: &mut Blackboard,
        driver: &mut D,
        now_ns: u64,
        sink: &mut S,
    ) {
        let mut cx = Cx {
            spec,
            st: self,
            bb,
            driver,
            now: now_ns,
            sink,
        };
        cx.stop(TreeSpec::ROOT, Status::Idle);
    }

    /// Drive pending halts once; true while some remain.
    pub fn drive_halts<D: LeafDriver, S: Sink>(
        &mut self,
        spec: &TreeSpec,
        bb: &mut Blackboard,
        driver: &mut D,
        now_ns: u64,
        sink: &mut S,
    ) -> bool {
        let mut cx = Cx {
            spec,
            st: self,
            bb,
            driver,
            now: now_ns,
            sink,
        };
        cx.drive_halts()
    }
}

struct Cx<'a, D, S> {
    spec: &'a TreeSpec,
    st: &'a mut TreeState,
    bb: &'a mut Blackboard,
    driver: &'a mut D,
    now: u64,
    sink: &'a mut S,
}

impl<D: LeafDriver, S: Sink> Cx<'_, D, S> {
    fn s(&mut self, n: NodeId) -> &mut NodeState {
        &mut self.st.nodes[n.0 as usize]
    }
    fn status(&self, n: NodeId) -> Status {
        self.st.nodes[n.0 as usize].status
    }
    fn child(&self, n: NodeId, i: usize) -> NodeId {
        self.spec.nodes[n.0 as usize].children[i]
    }
    fn nchildren(&self, n: NodeId) -> usize {
        self.spec.nodes[n.0 as usize].children.len()
    }

    fn drive_halts(&mut self) -> bool {
        let mut i = 0;
        while i < self.st.pending.len() {
            let p = self.st.pending[i];
            match self.driver.halt(p.leaf, self.bb, self.now) {
                HaltProgress::Done => {
                    self.st.pending.swap_remove(i);
                    self.sink.event(Event::HaltDone { node: p.node });
                }
                HaltProgress::Pending => {
                    let bound = self.spec.leaves[p.leaf as usize].manifest.halt_ticks;
                    self.st.pending[i].ticks += 1;
                    if self.st.pending[i].ticks >= bound {
                        self.st.pending.swap_remove(i);
                        self.sink.event(Event::HaltOverrun { node: p.node });
                    } else {
                        i += 1;
                    }
                }
            }
        }
        !self.st.pending.is_empty()
    }

    fn finish(&mut self, n: NodeId, status: Status) -> Status {
        self.s(n).status = status;
        self.sink.event(Event::Tick { node: n, status });
        status
    }

    /// Tick node `n` (py_trees `tick()`); returns its new status.
    fn tick(&mut self, n: NodeId) -> Status {
        let kind = self.spec.nodes[n.0 as usize].kind;
        match kind {
            Kind::Leaf(leaf) => self.tick_leaf(n, leaf),
            Kind::Sequence { memory } => self.tick_sequence(n, memory),
            Kind::Fallback { memory } => self.tick_fallback(n, memory),
            Kind::Parallel(policy) => self.tick_parallel(n, policy),
            Kind::Guard => self.tick_guard(n),
            Kind::Delay { delay_ns } => self.tick_delay(n, delay_ns),
            Kind::RunOnce(_) if self.st.nodes[n.0 as usize].latched.is_some() => {
                let latched = self.st.nodes[n.0 as usize]
                    .latched
                    .unwrap_or(Status::Failure);
                self.stop_decorator(n, latched);
                self.finish(n, latched)
            }
            _ => self.tick_decorator(n, kind),
        }
    }

    fn tick_leaf(&mut self, n: NodeId, leaf: u16) -> Status {
        if self.status(n) != Status::Running {
            self.driver.start(leaf, self.bb, self.now);
        }
        let s = match self.driver.tick(leaf, self.bb, self.now) {
            LeafStatus::Running => Status::Running,
            LeafStatus::Success => Status::Success,
            LeafStatus::Failure(text) => {
                self.s(n).reason = Some(Reason { node: n, text });
                Status::Failure
            }
        };
        self.finish(n, s)
    }

    fn tick_sequence(&mut self, n: NodeId, memory: bool) -> Status {
        let len = self.nchildren(n);
        let mut index = 0usize;
        if self.status(n) != Status::Running {
            self.s(n).current = 0;
            self.reset_children(n, 0..len);
        } else if memory && self.st.nodes[n.0 as usize].current != NONE {
            index = self.st.nodes[n.0 as usize].current as usize;
        } else {
            self.s(n).current = 0;
        }
        let mut i = index;
        while i < len {
            let c = self.child(n, i);
            let s = self.tick(c);
            if s != Status::Success {
                if !memory {
                    self.reset_children(n, i + 1..len);
                }
                if s == Status::Failure {
                    let r = self.st.nodes[c.0 as usize].reason;
                    self.s(n).reason = r;
                    self.stop_composite(n, s);
                }
                return self.finish(n, s);
            }
            if i + 1 < len {
                self.s(n).current = (i + 1) as u16;
            }
            i += 1;
        }
        self.stop_composite(n, Status::Success);
        self.finish(n, Status::Success)
    }

    fn tick_fallback(&mut self, n: NodeId, memory: bool) -> Status {
        let len = self.nchildren(n);
        if self.status(n) != Status::Running {
            self.s(n).current = 0;
        }
        let index = if memory {
            let cur = self.st.nodes[n.0 as usize].current as usize;
            self.reset_children(n, 0..cur.min(len));
            cur
        } else {
            0
        };
        let previous = self.st.nodes[n.0 as usize].current;
        for i in index..len {
            let c = self.child(n, i);
            let s = self.tick(c);
            if s == Status::Running || s == Status::Success {
                self.s(n).current = i as u16;
                if previous != i as u16 {
                    self.reset_children(n, i + 1..len);
                }
                if s == Status::Success {
                    self.stop_composite(n, s);
                }
                return self.finish(n, s);
            }
        }
        let last = self.child(n, len - 1);
        let r = self.st.nodes[last.0 as usize].reason;
        self.s(n).reason = r;
        self.stop_composite(n, Status::Failure);
        self.s(n).current = (len - 1) as u16;
        self.finish(n, Status::Failure)
    }

    fn tick_parallel(&mut self, n: NodeId, policy: ParallelPolicy) -> Status {
        let len = self.nchildren(n);
        if self.status(n) != Status::Running {
            self.reset_children(n, 0..len);
            self.s(n).current = NONE;
        }
        for i in 0..len {
            let c = self.child(n, i);
            let skip = match policy {
                ParallelPolicy::SuccessOnAll { synchronise } => {
                    synchronise && self.status(c) == Status::Success
                }
                ParallelPolicy::SuccessOnOne => false,
                ParallelPolicy::Threshold { .. } => {
                    matches!(self.status(c), Status::Success | Status::Failure)
                }
            };
            if !skip {
                self.tick(c);
            }
        }
        let (mut ok, mut failed, mut first_failed) = (0usize, 0usize, None);
        for i in 0..len {
            let c = self.child(n, i);
            match self.status(c) {
                Status::Success => ok += 1,
                Status::Failure => {
                    failed += 1;
                    first_failed = first_failed.or(Some(c));
                }
                _ => {}
            }
        }
        let new = match policy {
            ParallelPolicy::SuccessOnAll { .. } | ParallelPolicy::SuccessOnOne if failed > 0 => {
                Status::Failure
            }
            ParallelPolicy::SuccessOnAll { .. } if ok == len => Status::Success,
            ParallelPolicy::SuccessOnOne if ok > 0 => Status::Success,
            ParallelPolicy::Threshold { success, .. } if ok >= success as usize => Status::Success,
            ParallelPolicy::Threshold { success, failure }
                if failed >= failure as usize || len - failed < success as usize =>
            {
                Status::Failure
            }
            _ => Status::Running,
        };
        if new == Status::Failure {
            let r = first_failed.and_then(|c| self.st.nodes[c.0 as usize].reason);
            self.s(n).reason = r.or(Some(Reason {
                node: n,
                text: "too many children failed",
            }));
        }
        if new != Status::Running {
            self.stop_parallel(n, new);
        }
        self.finish(n, new)
    }

    fn tick_guard(&mut self, n: NodeId) -> Status {
        let cond = self.child(n, 0);
        let c = self.tick(cond);
        if c != Status::Success {
            let r = self.st.nodes[cond.0 as usize].reason;
            self.s(n).reason = Some(r.unwrap_or(Reason {
                node: cond,
                text: "guard condition is false",
            }));
            self.stop_decorator(n, Status::Failure);
            return self.finish(n, Status::Failure);
        }
        let body = self.child(n, 1);
        self.pass_through(n, body)
    }

    /// Tick child `c` and end `n`'s tick with the child's status (and reason).
    fn pass_through(&mut self, n: NodeId, c: NodeId) -> Status {
        let s = self.tick(c);
        if s == Status::Failure {
            let r = self.st.nodes[c.0 as usize].reason;
            self.s(n).reason = r;
        }
        if s != Status::Running {
            self.stop_decorator(n, s);
        }
        self.finish(n, s)
    }

    fn tick_delay(&mut self, n: NodeId, delay_ns: u64) -> Status {
        if self.status(n) != Status::Running {
            let now = self.now;
            self.s(n).time_ns = now;
        }
        if self.now < self.st.nodes[n.0 as usize].time_ns.saturating_add(delay_ns) {
            return self.finish(n, Status::Running);
        }
        let c = self.child(n, 0);
        self.pass_through(n, c)
    }

    fn tick_decorator(&mut self, n: NodeId, kind: Kind) -> Status {
        if self.status(n) != Status::Running {
            let now = self.now;
            let st = self.s(n);
            st.count = 0;
            if let Kind::Timeout { timeout_ns } = kind {
                st.time_ns = now.saturating_add(timeout_ns);
            }
        }
        let c = self.child(n, 0);
        let cs = self.tick(c);
        let child_reason = self.st.nodes[c.0 as usize].reason;
        let (new, reason) = match kind {
            Kind::Inverter => match cs {
                Status::Success => (
                    Status::Failure,
                    Some(Reason {
                        node: n,
                        text: "inverted: the child succeeded",
                    }),
                ),
                Status::Failure => (Status::Success, None),
                s => (s, None),
            },
            Kind::ForceSuccess => match cs {
                Status::Failure => (Status::Success, None),
                s => (s, None),
            },
            Kind::ForceFailure => match cs {
                Status::Success => (
                    Status::Failure,
                    Some(Reason {
                        node: n,
                        text: "forced failure",
                    }),
                ),
                s => (s, child_reason),
            },
            Kind::Retry { attempts } => match cs {
                Status::Failure => {
                    self.s(n).count += 1;
                    if self.st.nodes[n.0 as usize].count < attempts {
                        (Status::Running, None)
                    } else {
                        (Status::Failure, child_reason)
                    }
                }
                s => (s, None),
            },
            Kind::Repeat { times } => match cs {
                Status::Failure => (Status::Failure, child_reason),
                Status::Success => {
                    self.s(n).count += 1;
                    if times == Some(self.st.nodes[n.0 as usize].count) {
                        (Status::Success, None)
                    } else {
                        (Status::Running, None)
                    }
                }
                s => (s, None),
            },
            Kind::Timeout { .. } => {
                if cs == Status::Running && self.now > self.st.nodes[n.0 as usize].time_ns {
                    self.stop(c, Status::Idle);
                    (
                        Status::Failure,
                        Some(Reason {
                            node: n,
                            text: "timed out",
                        }),
                    )
                } else {
                    (cs, child_reason)
                }
            }
            Kind::RunOnce(_) => (cs, child_reason),
            _ => (cs, child_reason),
        };
        if new == Status::Failure {
            self.s(n).reason = reason;
        }
        if new != Status::Running {
            self.stop_decorator(n, new);
        }
        self.finish(n, new)
    }

    /// py_trees `stop(new_status)`: `Idle` halts (children first, depth first); `Success` and
    /// `Failure` end the node's own run.
    fn stop(&mut self, n: NodeId, new: Status) {
        match self.spec.nodes[n.0 as usize].kind {
            Kind::Leaf(leaf) => {
                if new == Status::Idle && self.status(n) == Status::Running {
                    self.sink.event(Event::Halt { node: n });
                    if self.driver.halt(leaf, self.bb, self.now) == HaltProgress::Pending {
                        if self.spec.leaves[leaf as usize].manifest.halt_ticks == 0 {
                            self.sink.event(Event::HaltOverrun { node: n });
                        } else {
                            self.sink.event(Event::HaltPending { node: n });
                            self.st.pending.push(PendingHalt {
                                node: n,
                                leaf,
                                ticks: 0,
                            });
                        }
                    }
                }
                self.s(n).status = new;
            }
            Kind::Sequence { .. } | Kind::Fallback { .. } => self.stop_composite(n, new),
            Kind::Parallel(_) => self.stop_parallel(n, new),
            _ => self.stop_decorator(n, new),
        }
    }

    fn stop_composite(&mut self, n: NodeId, new: Status) {
        if new == Status::Idle {
            self.s(n).current = NONE;
            let len = self.nchildren(n);
            self.reset_children(n, 0..len);
        }
        self.s(n).status = new;
    }

    /// py_trees' `child.stop(INVALID)` for every child in `range` that is not idle (a running one
    /// is halted, a finished one reset).
    fn reset_children(&mut self, n: NodeId, range: std::ops::Range<usize>) {
        for i in range {
            let c = self.child(n, i);
            if self.status(c) != Status::Idle {
                self.stop(c, Status::Idle);
            }
        }
    }

    fn stop_parallel(&mut self, n: NodeId, new: Status) {
        for i in 0..self.nchildren(n) {
            let c = self.child(n, i);
            if self.status(c) == Status::Running {
                self.stop(c, Status::Idle);
            }
        }
        self.stop_composite(n, new);
    }

    fn stop_decorator(&mut self, n: NodeId, new: Status) {
        if let Kind::RunOnce(policy) = self.spec.nodes[n.0 as usize].kind {
            let latch = match policy {
                RunOncePolicy::Completion => matches!(new, Status::Success | Status::Failure),
                RunOncePolicy::Success => new == Status::Success,
            };
            if self.st.nodes[n.0 as usize].latched.is_none() && latch {
                self.s(n).latched = Some(new);
            }
        }
        for i in 0..self.nchildren(n) {
            let c = self.child(n, i);
            if (new == Status::Idle && self.status(c) != Status::Idle)
                || self.status(c) == Status::Running
            {
                self.stop(c, Status::Idle);
            }
        }
        self.s(n).status = new;
    }
}
