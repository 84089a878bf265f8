//! ScriptCondition: the instantaneous scripted leaf (a guard's condition in tests); it runs as
//! [`crate::script::Scripted`].

use crate::leaf::Leaf;
use crate::script::{ANY_OUTCOME, Scripted};
use mocaman_tree::manifest::{Default, ParamSpec, ParamType};
use mocaman_tree::{Manifest, Outcomes};

/// ScriptCondition.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "ScriptCondition",
        summary: "Returns `statuses` (Success or Failure) one per tick, then repeats the last. Instantaneous: a guard's condition. For testing trees.",
        params: &[ParamSpec::of(
            "statuses",
            ParamType::Statuses,
            Default::Required,
            "Success / Failure, one per tick",
        )],
        outcomes: Outcomes::CONDITION,
        failure_reasons: &["scripted failure"],
        ..Manifest::BLANK
    },
    contract: ANY_OUTCOME,
    make: |leaf| Ok(Box::new(Scripted::from_leaf(leaf)?)),
};
