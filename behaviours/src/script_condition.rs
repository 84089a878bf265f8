//! ScriptCondition: the instantaneous scripted leaf (a guard's condition in tests); it runs as
//! `script::Scripted`.

use mocaman_tree::Manifest;
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "ScriptCondition",
    summary: "Returns `statuses` (Success or Failure) one per tick, then repeats the last. Instantaneous: a guard's condition. For testing trees.",
    params: &[ParamSpec {
        name: "statuses",
        ty: ParamType::Statuses,
        default: Default::Required,
        doc: "Success / Failure, one per tick",
    }],
    ports: &[],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: true,
    },
    failure_reasons: &["scripted failure"],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of ScriptCondition for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Fact, Rule};
    crate::contract::Contract {
        name: "ScriptCondition",
        on_start: &[],
        on_tick: &[],
        on_halt: &[],
        success: &[Rule::May(&[Fact::Always])],
        failure: &[Rule::May(&[Fact::Always])],
    }
};
