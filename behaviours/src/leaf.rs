//! What a leaf is: the [`Behaviour`] it runs, and the [`Leaf`] entry its file exports, which
//! holds everything else known about it (manifest, contract, constructor). `lib.rs` lists the
//! entries once, in [`crate::LEAVES`]; nothing about a leaf is registered anywhere else.

use crate::contract::Contract;
use crate::goal::Ctx;
use mocaman_tree::{Blackboard, HaltProgress, LeafSpec, LeafStatus, Manifest};

/// A leaf behaviour. Calls never allocate, block or read a clock.
pub trait Behaviour: Send {
    /// The leaf starts (before its first tick after being idle or finished).
    fn start(&mut self, _cx: &mut Ctx, _bb: &Blackboard, _now_ns: u64) {}
    /// One tick.
    fn tick(&mut self, cx: &mut Ctx, bb: &mut Blackboard, now_ns: u64) -> LeafStatus;
    /// Halt while running; called again on the following ticks while it returns `Pending`.
    fn halt(&mut self, _cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> HaltProgress {
        HaltProgress::Done
    }
}

/// Makes a leaf's behaviour from the loaded leaf (its parameters and ports, checked by the loader
/// against the manifest); an error names what is missing.
pub type Make = fn(&LeafSpec) -> Result<Box<dyn Behaviour>, String>;

/// One leaf, as its file declares it.
#[derive(Clone, Copy, Debug)]
pub struct Leaf {
    /// What the loader, the checks, the reference and the verifier read.
    pub manifest: Manifest,
    /// What the model checker runs in its place (`contract.rs`).
    pub contract: Contract,
    /// The behaviour the runtime runs.
    pub make: Make,
}

/// The supervisor's priority named by a `priority` parameter (`arm` or `base`).
pub(crate) fn priority_of(name: &str) -> mocaman_safety::Priority {
    if name == "base" {
        mocaman_safety::Priority::Base
    } else {
        mocaman_safety::Priority::Arm
    }
}

/// Seconds to nanoseconds (negative: zero); in `contract.rs`, which reads the timers too.
pub(crate) use crate::contract::secs_to_ns;

/// A float parameter the manifest gives a default for (so the loader has set it).
pub(crate) fn need_f(leaf: &LeafSpec, name: &str) -> Result<f64, String> {
    leaf.float(name)
        .ok_or_else(|| format!("parameter `{name}` missing"))
}

/// A choice parameter.
pub(crate) fn need_choice(leaf: &LeafSpec, name: &str) -> Result<&'static str, String> {
    leaf.choice(name)
        .ok_or_else(|| format!("parameter `{name}` missing"))
}

/// A port.
pub(crate) fn need_port(leaf: &LeafSpec, name: &str) -> Result<mocaman_tree::KeyId, String> {
    leaf.port(name)
        .ok_or_else(|| format!("port `{name}` unbound"))
}
