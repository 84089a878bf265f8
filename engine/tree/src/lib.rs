//! mocaman-tree: the behaviour-tree runtime.
//!
//! - [`load`]: task files to a checked [`TreeSpec`], every error a [`Diagnostic`] with
//!   `file:line:col`; [`ron_reader`] (RON with positions), [`source`] (bounded reads of regular
//!   files) and [`diag`] are `mocaman-input`'s, re-exported.
//! - [`spec`]: the immutable definition; [`tick`]: the run-time state and the allocation-free tick.
//! - [`manifest`]: what leaves declare; [`blackboard`]: typed keys.
//! - [`export`]: Graphviz DOT and BehaviorTree.CPP v4 XML; [`reference`]: the node reference text.
//!
//! The engine knows nothing of robots: leaves are run through [`LeafDriver`].

pub mod blackboard;
pub mod export;
pub mod load;
pub mod manifest;
pub mod reference;
pub mod spec;
pub mod tick;

pub use mocaman_input::{diag, ron_reader, source};

pub use blackboard::{BbType, Blackboard, KeyId, PoseValue, Value};
pub use diag::Diagnostic;
pub use load::{LoadOptions, load_file, load_file_with, load_str};
pub use manifest::{Catalogue, Direction, Manifest, Outcomes, ParamSpec, ParamType, PortSpec};
pub use spec::{Kind, LeafSpec, NodeId, ParamValue, PropertiesSource, ScriptStatus, TreeSpec};
pub use tick::{
    Event, HaltProgress, LeafDriver, LeafStatus, Reason, Sink, Status, TickResult, TreeState,
};
