//! mocaman-behaviours: the leaf behaviours of task trees, one file each.
//!
//! A leaf reads the [`Snapshot`] and the blackboard and writes the resources of the [`TaskGoal`]
//! its manifest names; it never computes torques. Each leaf file exports one [`Leaf`]: its
//! manifest, its contract for the model checker and its constructor. [`LEAVES`] lists them once;
//! everything else ([`Registry`], the catalogue the loader and the tools read; [`build`], which
//! makes a loaded tree's behaviours; [`contract_of`]; the reference) reads that table.
//!
//! The leaf files never refer to `lib.rs` (no import cycle: `tests/layout.rs`): what they share is
//! in [`leaf`] (the trait, the entry, the parameter helpers), [`goal`], [`contract`],
//! [`resource`] and [`pose`]; [`go_to`] and [`hand`] hold what two leaves share. [`driver`] runs
//! the behaviours for the tree engine; [`ideal`] is an ideal world for tests and benchmarks.

pub mod contract;
pub mod driver;
pub mod goal;
pub mod ideal;
pub mod leaf;
pub mod pose;
pub mod resource;

pub mod go_to;
pub mod hand;

pub mod approach;
pub mod check_bool;
pub mod clamp;
pub mod conjoined;
pub mod grasp;
pub mod hold;
pub mod is_conjoined;
pub mod move_to;
pub mod record_pose;
pub mod release;
pub mod script;
pub mod script_condition;
pub mod set_bool;
pub mod set_priority;
pub mod unclamp;
pub mod wait_gesture;

pub use driver::{Driver, GestureGate, LeafCall, Recorder};
pub use goal::{Ctx, HandCommand, ModeRequest, MotionGoal, Ramp, Snapshot, TaskGoal};
pub use leaf::{Behaviour, Leaf};
pub use pose::{pose_from_se3, se3_from_pose};

use contract::Contract;
use mocaman_tree::{BbType, Catalogue, LeafSpec, Manifest, TreeSpec};

/// Every leaf, in the order of the reference. A leaf file `snake_case(name).rs` exports its
/// entry as `LEAF` (`behaviours/tests/leaves.rs` checks the pattern).
pub const LEAVES: &[&Leaf] = &[
    &wait_gesture::LEAF,
    &approach::LEAF,
    &move_to::LEAF,
    &clamp::LEAF,
    &conjoined::LEAF,
    &set_priority::LEAF,
    &grasp::LEAF,
    &release::LEAF,
    &unclamp::LEAF,
    &hold::LEAF,
    &record_pose::LEAF,
    &is_conjoined::LEAF,
    &check_bool::LEAF,
    &set_bool::LEAF,
    &script::LEAF,
    &script_condition::LEAF,
];

/// Every leaf manifest, in the order of [`LEAVES`] (the [`Catalogue`] hands out a slice of them).
pub const MANIFESTS: [&Manifest; LEAVES.len()] = {
    let mut out = [&LEAVES[0].manifest; LEAVES.len()];
    let mut i = 0;
    while i < LEAVES.len() {
        out[i] = &LEAVES[i].manifest;
        i += 1;
    }
    out
};

/// External blackboard sources the runtime fills before every tick.
pub const EXTERNALS: &[(&str, BbType, &str)] = &[
    (
        "human_wrist",
        BbType::Pose,
        "`world_from_wrist` of the human from motion capture; not set while the capture is stale",
    ),
    (
        "ee_pose",
        BbType::Pose,
        "measured `world_from_ee` of the robot",
    ),
];

/// The catalogue of the shipped behaviours.
#[derive(Clone, Copy, Debug, Default)]
pub struct Registry;

impl Catalogue for Registry {
    fn manifests(&self) -> &[&'static Manifest] {
        &MANIFESTS
    }
    fn external_sources(&self) -> &[(&'static str, BbType, &'static str)] {
        EXTERNALS
    }
}

/// The entry of the leaf called `name`.
pub fn leaf(name: &str) -> Option<&'static Leaf> {
    LEAVES.iter().copied().find(|l| l.manifest.name == name)
}

/// The contract of the leaf called `name`.
pub fn contract_of(name: &str) -> Option<&'static Contract> {
    leaf(name).map(|l| &l.contract)
}

/// The node reference (Markdown) of every control node and shipped leaf, and the leaves'
/// contracts.
pub fn reference() -> String {
    let mut s = mocaman_tree::reference::markdown(&MANIFESTS, EXTERNALS);
    s.push_str(&contract::markdown(
        LEAVES.iter().map(|l| (l.manifest.name, &l.contract)),
    ));
    s
}

/// Make the behaviours of a loaded tree (one per leaf, in leaf order).
pub fn build(spec: &TreeSpec) -> Result<Vec<Box<dyn Behaviour>>, Vec<String>> {
    let mut out: Vec<Box<dyn Behaviour>> = Vec::with_capacity(spec.leaves.len());
    let mut errors = Vec::new();
    for l in &spec.leaves {
        match make(l) {
            Ok(b) => out.push(b),
            Err(e) => errors.push(format!(
                "{}: {}: {e}",
                spec.location(l.node),
                l.manifest.name
            )),
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}

fn make(l: &LeafSpec) -> Result<Box<dyn Behaviour>, String> {
    match leaf(l.manifest.name) {
        Some(entry) => (entry.make)(l),
        None => Err(format!(
            "no behaviour is registered for `{}`",
            l.manifest.name
        )),
    }
}
