//! The tree definition (`TreeSpec`): immutable after loading, shared by every run of the tree.
//!
//! Subtrees are inlined at load time; blackboard keys and ports are resolved to indices.

use crate::blackboard::{BbType, KeyId, Value};
use crate::manifest::Manifest;
use mocaman_input::ron_reader::Pos;
use std::path::PathBuf;

/// Index of a node in [`TreeSpec::nodes`] (the root is node 0; nodes are in depth-first order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u16);

/// A status a scripted leaf returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScriptStatus {
    /// Running.
    Running,
    /// Success.
    Success,
    /// Failure.
    Failure,
}

/// When a [`Kind::Parallel`] completes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParallelPolicy {
    /// Success when every child has succeeded; failure as soon as one fails. With `synchronise`,
    /// a child that has succeeded is not ticked again until the parallel completes.
    SuccessOnAll {
        /// Skip children that already succeeded.
        synchronise: bool,
    },
    /// Success as soon as one child succeeds; failure as soon as one fails.
    SuccessOnOne,
    /// Success when at least `success` children have succeeded; failure when at least `failure`
    /// have failed, or when `success` can no longer be reached. Completed children are not ticked
    /// again until the parallel completes.
    Threshold {
        /// Successes needed.
        success: u16,
        /// Failures that fail the parallel.
        failure: u16,
    },
}

/// When a [`Kind::RunOnce`] latches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunOncePolicy {
    /// Latch the first completion, success or failure.
    Completion,
    /// Latch the first success only (a failure lets the child run again).
    Success,
}

/// What a node is. Composites and decorators are a closed set; capability comes from leaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// Ticks children in order; see the reference for the rules.
    Sequence {
        /// Resume at the running child (true) or re-check from the first child every tick (false).
        memory: bool,
    },
    /// Ticks children in order until one does not fail.
    Fallback {
        /// Resume at the running child (true) or re-check higher-priority children every tick (false).
        memory: bool,
    },
    /// Ticks every child every tick.
    Parallel(ParallelPolicy),
    /// Swaps success and failure.
    Inverter,
    /// Failure becomes success.
    ForceSuccess,
    /// Success becomes failure.
    ForceFailure,
    /// Runs the child again after a failure, up to `attempts` attempts in all.
    Retry {
        /// Attempts in all (>= 1).
        attempts: u32,
    },
    /// Runs the child again after a success, `times` successes in all (`None`: forever).
    Repeat {
        /// Successes needed; `None` repeats forever.
        times: Option<u32>,
    },
    /// Fails and halts the child when it is still running after the timeout.
    Timeout {
        /// Timeout (ns).
        timeout_ns: u64,
    },
    /// Waits before ticking the child.
    Delay {
        /// Delay (ns).
        delay_ns: u64,
    },
    /// Runs the child to completion once, then returns that status without ticking it.
    RunOnce(RunOncePolicy),
    /// Reactive guard: child 0 is the condition (instantaneous), child 1 the guarded child.
    Guard,
    /// A leaf behaviour: index into [`TreeSpec::leaves`].
    Leaf(u16),
}

impl Kind {
    /// Name in task files.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Sequence { .. } => "Sequence",
            Kind::Fallback { .. } => "Fallback",
            Kind::Parallel(_) => "Parallel",
            Kind::Inverter => "Inverter",
            Kind::ForceSuccess => "ForceSuccess",
            Kind::ForceFailure => "ForceFailure",
            Kind::Retry { .. } => "Retry",
            Kind::Repeat { .. } => "Repeat",
            Kind::Timeout { .. } => "Timeout",
            Kind::Delay { .. } => "Delay",
            Kind::RunOnce(_) => "RunOnce",
            Kind::Guard => "Guard",
            Kind::Leaf(_) => "Leaf",
        }
    }
}

/// Where something was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Origin {
    /// Index into [`TreeSpec::files`].
    pub file: u16,
    /// Position in that file.
    pub pos: Pos,
}

/// One node of the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSpec {
    /// What it is.
    pub kind: Kind,
    /// Its name in traces and scripts (the `name:` field, or the node type's name).
    pub name: String,
    /// Its children, in order.
    pub children: Vec<NodeId>,
    /// Its parent (`None` for the root).
    pub parent: Option<NodeId>,
    /// Where it was written.
    pub origin: Origin,
}

/// A resolved leaf parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A float (in the unit of the parameter's name).
    Float(f64),
    /// An integer.
    Int(i64),
    /// A bool.
    Bool(bool),
    /// One of an enum's names.
    Enum(&'static str),
    /// Three floats.
    Vec3([f64; 3]),
    /// A status script.
    Statuses(Vec<ScriptStatus>),
}

/// One leaf: its manifest, parameter values (manifest order; `None` = optional and absent) and the
/// keys its ports are bound to (manifest order; `None` = optional and unbound).
#[derive(Clone, Debug, PartialEq)]
pub struct LeafSpec {
    /// The node this leaf is.
    pub node: NodeId,
    /// Its manifest.
    pub manifest: &'static Manifest,
    /// Parameter values.
    pub params: Vec<Option<ParamValue>>,
    /// Port bindings.
    pub ports: Vec<Option<KeyId>>,
    /// Why this leaf may wait on the worker without a timeout (the task file's `untimed:`), read
    /// by the static check of waits (`verify/src/checks/human_waits.rs`).
    pub untimed: Option<String>,
}

impl LeafSpec {
    /// The value of parameter `name` (None when absent or not declared).
    pub fn param(&self, name: &str) -> Option<&ParamValue> {
        let (i, _) = self.manifest.param(name)?;
        self.params.get(i)?.as_ref()
    }
    /// A float parameter (also accepts an integer value).
    pub fn float(&self, name: &str) -> Option<f64> {
        match self.param(name)? {
            ParamValue::Float(v) => Some(*v),
            ParamValue::Int(v) => Some(*v as f64),
            _ => None,
        }
    }
    /// An integer parameter.
    pub fn int(&self, name: &str) -> Option<i64> {
        match self.param(name)? {
            ParamValue::Int(v) => Some(*v),
            _ => None,
        }
    }
    /// A bool parameter.
    pub fn bool(&self, name: &str) -> Option<bool> {
        match self.param(name)? {
            ParamValue::Bool(v) => Some(*v),
            _ => None,
        }
    }
    /// An enum parameter.
    pub fn choice(&self, name: &str) -> Option<&'static str> {
        match self.param(name)? {
            ParamValue::Enum(v) => Some(v),
            _ => None,
        }
    }
    /// A vector parameter.
    pub fn vec3(&self, name: &str) -> Option<[f64; 3]> {
        match self.param(name)? {
            ParamValue::Vec3(v) => Some(*v),
            _ => None,
        }
    }
    /// A status-script parameter.
    pub fn statuses(&self, name: &str) -> Option<&[ScriptStatus]> {
        match self.param(name)? {
            ParamValue::Statuses(v) => Some(v),
            _ => None,
        }
    }
    /// The key bound to port `name`.
    pub fn port(&self, name: &str) -> Option<KeyId> {
        let (i, _) = self.manifest.port(name)?;
        *self.ports.get(i)?
    }
}

/// A blackboard key declared by the tree (or made private to a subtree instance).
#[derive(Clone, Debug, PartialEq)]
pub struct KeySpec {
    /// Name (`human_wrist`; a subtree's private keys are `subtree#n/key`).
    pub name: String,
    /// Type.
    pub ty: BbType,
    /// Initial value.
    pub init: Option<Value>,
    /// External source filled by the runtime before each tick.
    pub external: Option<&'static str>,
    /// Where it was declared.
    pub origin: Origin,
}

/// A loaded, checked tree.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeSpec {
    /// The tree's name.
    pub name: String,
    /// Its nodes, depth-first; node 0 is the root.
    pub nodes: Vec<NodeSpec>,
    /// Its leaves.
    pub leaves: Vec<LeafSpec>,
    /// Its blackboard keys.
    pub keys: Vec<KeySpec>,
    /// The files it was loaded from (the main file first, then subtrees).
    pub files: Vec<PathBuf>,
    /// The task file's `properties:` as written (resolved and checked by `mocaman-props`, which
    /// knows the property language; the tree crate only keeps them with their positions).
    pub properties: Option<PropertiesSource>,
}

/// The `properties:` field of the top-level task file, unparsed, with what a diagnostic needs.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertiesSource {
    /// The file, as messages name it.
    pub display: String,
    /// The file's text (for the quoted line of a diagnostic).
    pub src: String,
    /// The field's value, with positions.
    pub value: mocaman_input::ron_reader::Spanned,
}

impl TreeSpec {
    /// The root.
    pub const ROOT: NodeId = NodeId(0);
    /// A node.
    pub fn node(&self, id: NodeId) -> &NodeSpec {
        &self.nodes[id.0 as usize]
    }
    /// The key called `name`.
    pub fn key(&self, name: &str) -> Option<KeyId> {
        self.keys
            .iter()
            .position(|k| k.name == name)
            .map(|i| KeyId(i as u16))
    }
    /// The types of the keys, for [`crate::blackboard::Blackboard::new`].
    pub fn key_types(&self) -> Vec<BbType> {
        self.keys.iter().map(|k| k.ty).collect()
    }
    /// A blackboard with the initial values set.
    pub fn blackboard(&self) -> crate::blackboard::Blackboard {
        let mut bb = crate::blackboard::Blackboard::new(&self.key_types());
        for (i, k) in self.keys.iter().enumerate() {
            if let Some(v) = k.init {
                bb.set(KeyId(i as u16), v);
            }
        }
        bb
    }
    /// `file:line:col` of a node.
    pub fn location(&self, id: NodeId) -> String {
        let o = self.node(id).origin;
        let f = self
            .files
            .get(o.file as usize)
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        format!("{f}:{}:{}", o.pos.line, o.pos.col)
    }
}
