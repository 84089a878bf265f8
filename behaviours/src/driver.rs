//! Running the leaves for the tree engine: the [`Driver`] of the real behaviours, the
//! [`Recorder`] that keeps every call (for checking the leaves against their contracts), and the
//! [`GestureGate`] both share.

use crate::goal::{Ctx, Snapshot};
use crate::leaf::Behaviour;
use mocaman_human::Gesture;
use mocaman_tree::{Blackboard, HaltProgress, LeafDriver, LeafStatus};

/// One gesture is one event for the tree: it counts for the leaves that were already running
/// when it arrived, not for a leaf that starts in the tick it arrives (else two phases in a row
/// that each wait for a wave would both end on one wave). The drivers of the real leaves, of
/// the recorded ones and of the model checker's abstract ones all hide a tick's gesture from
/// the leaf that starts in it through this gate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GestureGate {
    started: Option<u16>,
}

impl GestureGate {
    /// `leaf` starts in this tick (its first tick follows).
    pub fn start(&mut self, leaf: u16) {
        self.started = Some(leaf);
    }
    /// The gesture `leaf` sees on its tick: none on the tick it started in.
    pub fn visible(&self, leaf: u16, gesture: Option<Gesture>) -> Option<Gesture> {
        if self.started == Some(leaf) {
            None
        } else {
            gesture
        }
    }
}

/// Runs a tree's behaviours against a context, for [`mocaman_tree::TreeState::tick`].
pub struct Driver<'a> {
    /// The behaviours, in leaf order.
    pub leaves: &'a mut [Box<dyn Behaviour>],
    /// What they read and write.
    pub cx: &'a mut Ctx,
    /// Hides a gesture from the leaf that starts in its tick.
    pub gate: GestureGate,
}

impl<'a> Driver<'a> {
    /// The driver of one tick.
    pub fn new(leaves: &'a mut [Box<dyn Behaviour>], cx: &'a mut Ctx) -> Self {
        Self {
            leaves,
            cx,
            gate: GestureGate::default(),
        }
    }
}

impl LeafDriver for Driver<'_> {
    fn start(&mut self, leaf: u16, bb: &Blackboard, now_ns: u64) {
        self.gate.start(leaf);
        if let Some(b) = self.leaves.get_mut(leaf as usize) {
            b.start(self.cx, bb, now_ns);
        }
    }
    fn tick(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        let gesture = self.cx.snapshot.gesture;
        self.cx.snapshot.gesture = self.gate.visible(leaf, gesture);
        let status = match self.leaves.get_mut(leaf as usize) {
            Some(b) => b.tick(self.cx, bb, now_ns),
            None => LeafStatus::Failure("no behaviour for this leaf"),
        };
        self.cx.snapshot.gesture = gesture;
        status
    }
    fn halt(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> HaltProgress {
        match self.leaves.get_mut(leaf as usize) {
            Some(b) => b.halt(self.cx, bb, now_ns),
            None => HaltProgress::Done,
        }
    }
}

/// One call of a leaf, as [`Recorder`] saw it (for checking the leaves against their contracts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafCall {
    /// The leaf.
    pub leaf: u16,
    /// The snapshot it was given.
    pub snapshot: Snapshot,
    /// The tick's time (ns).
    pub now_ns: u64,
    /// What it returned (`None` for a start).
    pub status: Option<LeafStatus>,
}

/// A [`LeafDriver`] that records every tick of the driver it wraps (tools and tests only: it
/// allocates).
pub struct Recorder<'a, D> {
    /// The driver.
    pub inner: D,
    /// The calls.
    pub calls: &'a mut Vec<LeafCall>,
    /// The snapshot of the tick.
    pub snapshot: Snapshot,
    /// The same gate as the wrapped driver's: the snapshot recorded is the one the leaf saw.
    pub gate: GestureGate,
}

impl<'a, D> Recorder<'a, D> {
    /// Record the calls of `inner` in a tick whose snapshot is `snapshot`.
    pub fn new(inner: D, calls: &'a mut Vec<LeafCall>, snapshot: Snapshot) -> Self {
        Self {
            inner,
            calls,
            snapshot,
            gate: GestureGate::default(),
        }
    }
}

impl<D: LeafDriver> LeafDriver for Recorder<'_, D> {
    fn start(&mut self, leaf: u16, bb: &Blackboard, now_ns: u64) {
        self.gate.start(leaf);
        self.inner.start(leaf, bb, now_ns);
        self.calls.push(LeafCall {
            leaf,
            snapshot: self.snapshot,
            now_ns,
            status: None,
        });
    }
    fn tick(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        let status = self.inner.tick(leaf, bb, now_ns);
        let mut snapshot = self.snapshot;
        snapshot.gesture = self.gate.visible(leaf, snapshot.gesture);
        self.calls.push(LeafCall {
            leaf,
            snapshot,
            now_ns,
            status: Some(status),
        });
        status
    }
    fn halt(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> HaltProgress {
        self.inner.halt(leaf, bb, now_ns)
    }
}
