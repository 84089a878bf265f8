//! mocaman-behaviours: the leaf behaviours of task trees, one file each with its manifest.
//!
//! A leaf reads the [`Snapshot`] and the blackboard and writes the resources of the [`TaskGoal`]
//! its manifest names; it never computes torques. [`Registry`] is the catalogue the loader and
//! the tools read; [`build`] turns a loaded tree's leaves into behaviours; [`Driver`] runs them
//! for the tree engine.

pub mod approach;
pub mod check_bool;
pub mod clamp;
pub mod conjoined;
pub mod contract;
pub mod goal;
pub mod grasp;
pub mod hold;
pub mod ideal;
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

pub use goal::{Ctx, HandCommand, ModeRequest, MotionGoal, Ramp, Snapshot, TaskGoal};

use mocaman_human::Gesture;
use mocaman_robot::Se3;
use mocaman_tree::{
    BbType, Blackboard, Catalogue, HaltProgress, LeafDriver, LeafSpec, LeafStatus, Manifest,
    PoseValue, TreeSpec,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The resources a leaf may command (manifest `resources`).
pub mod resource {
    /// The EE motion reference (hold, trajectory, follow).
    pub const REFERENCE: &str = "reference";
    /// The arm/base priority in conjoined mode.
    pub const PRIORITY: &str = "priority";
    /// The Cartesian stiffness.
    pub const STIFFNESS: &str = "stiffness";
    /// The SoftHand.
    pub const HAND: &str = "hand";
    /// The mode request to the supervisor.
    pub const MODE: &str = "mode";
    /// Every resource.
    pub const ALL: [&str; 5] = [REFERENCE, PRIORITY, STIFFNESS, HAND, MODE];
}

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

/// Every leaf manifest, in the order of the reference.
pub const MANIFESTS: &[&Manifest] = &[
    &wait_gesture::MANIFEST,
    &approach::APPROACH,
    &move_to::MANIFEST,
    &clamp::MANIFEST,
    &conjoined::MANIFEST,
    &set_priority::MANIFEST,
    &grasp::MANIFEST,
    &release::MANIFEST,
    &unclamp::MANIFEST,
    &hold::MANIFEST,
    &record_pose::MANIFEST,
    &is_conjoined::MANIFEST,
    &check_bool::MANIFEST,
    &set_bool::MANIFEST,
    &script::SCRIPT,
    &script_condition::MANIFEST,
];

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
        MANIFESTS
    }
    fn external_sources(&self) -> &[(&'static str, BbType, &'static str)] {
        EXTERNALS
    }
}

/// The node reference (Markdown) of every control node and shipped leaf, and the leaves'
/// contracts.
pub fn reference() -> String {
    let mut s = mocaman_tree::reference::markdown(MANIFESTS, EXTERNALS);
    s.push_str(&contract::markdown());
    s
}

/// Make the behaviours of a loaded tree (one per leaf, in leaf order).
pub fn build(spec: &TreeSpec) -> Result<Vec<Box<dyn Behaviour>>, Vec<String>> {
    let mut out: Vec<Box<dyn Behaviour>> = Vec::with_capacity(spec.leaves.len());
    let mut errors = Vec::new();
    for leaf in &spec.leaves {
        match make(leaf) {
            Ok(b) => out.push(b),
            Err(e) => errors.push(format!(
                "{}: {}: {e}",
                spec.location(leaf.node),
                leaf.manifest.name
            )),
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}

fn make(leaf: &LeafSpec) -> Result<Box<dyn Behaviour>, String> {
    Ok(match leaf.manifest.name {
        "WaitGesture" => Box::new(wait_gesture::WaitGesture::new(leaf)?),
        "Approach" => Box::new(approach::GoTo::new(leaf, true)?),
        "MoveTo" => Box::new(approach::GoTo::new(leaf, false)?),
        "Clamp" => Box::new(clamp::Clamp::new(leaf)?),
        "Conjoined" => Box::new(conjoined::Conjoined::new(leaf)?),
        "SetPriority" => Box::new(set_priority::SetPriority::new(leaf)?),
        "Grasp" => Box::new(grasp::Grasp::new(leaf)?),
        "Release" => Box::new(release::Release::new(leaf)?),
        "Unclamp" => Box::new(unclamp::Unclamp::new(leaf)?),
        "Hold" => Box::new(hold::Hold::new(leaf)?),
        "RecordPose" => Box::new(record_pose::RecordPose::new(leaf)?),
        "IsConjoined" => Box::new(is_conjoined::IsConjoined),
        "CheckBool" => Box::new(check_bool::CheckBool::new(leaf)?),
        "SetBool" => Box::new(set_bool::SetBool::new(leaf)?),
        "Script" | "ScriptCondition" => Box::new(script::Scripted::from_leaf(leaf)?),
        other => return Err(format!("no behaviour is registered for `{other}`")),
    })
}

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
    /// What it returned (`None` for a start or a halt).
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
    }
    fn tick(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> LeafStatus {
        let status = self.inner.tick(leaf, bb, now_ns);
        let mut snapshot = self.snapshot;
        snapshot.gesture = self.gate.visible(leaf, snapshot.gesture);
        self.calls.push(LeafCall {
            leaf,
            snapshot,
            status: Some(status),
        });
        status
    }
    fn halt(&mut self, leaf: u16, bb: &mut Blackboard, now_ns: u64) -> HaltProgress {
        self.inner.halt(leaf, bb, now_ns)
    }
}

/// `world_from_x` of a blackboard pose (the quaternion is normalised; None when not finite or zero).
pub fn se3_from_pose(p: &PoseValue) -> Option<Se3> {
    let [w, x, y, z] = p.quat_wxyz;
    if !p
        .xyz_m
        .iter()
        .chain(p.quat_wxyz.iter())
        .all(|v| v.is_finite())
    {
        return None;
    }
    let q = Quaternion::new(w, x, y, z);
    if q.norm() < 1e-9 {
        return None;
    }
    let r = UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner();
    Some(Se3 {
        rot: r,
        trans: Vector3::new(p.xyz_m[0], p.xyz_m[1], p.xyz_m[2]),
    })
}

/// The blackboard pose of `world_from_x`.
pub fn pose_from_se3(t: &Se3) -> PoseValue {
    let q = UnitQuaternion::from_matrix(&t.rot);
    PoseValue {
        xyz_m: [t.trans.x, t.trans.y, t.trans.z],
        quat_wxyz: [q.w, q.i, q.j, q.k],
    }
}

pub(crate) fn priority_of(name: &str) -> mocaman_safety::Priority {
    if name == "base" {
        mocaman_safety::Priority::Base
    } else {
        mocaman_safety::Priority::Arm
    }
}

pub(crate) fn secs_to_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9).round() as u64
}

pub(crate) fn need_f(leaf: &LeafSpec, name: &str) -> Result<f64, String> {
    leaf.float(name)
        .ok_or_else(|| format!("parameter `{name}` missing"))
}
