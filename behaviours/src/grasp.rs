//! Grasp: close the SoftHand and ramp the z stiffness up to carry the object's unknown weight
//! (docs/tree.md, "The shipped leaves": 300 -> 1800 N/m, the paper's values).

use crate::contract::{Command, Set};
use crate::goal::HandCommand;
use crate::hand::{self, HandAction};
use crate::leaf::Leaf;
use mocaman_tree::Manifest;
use mocaman_tree::manifest::{Default, ParamSpec};

/// Grasp.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Grasp",
        summary: "Closes the hand and ramps the Cartesian stiffness along the world z axis linearly from the value in effect to `stiffness_z_n_per_m` over `ramp_s` (the controller follows the ramp exactly, up to its gain rate limit of 7500 N/m per s); the stiffness then stays the task's until another leaf changes it. Succeeds when the hand reports closed and the ramp has ended. Halting leaves the hand and the stiffness as they are (opening on a halt would drop the object).",
        params: &[
            ParamSpec::float(
                "stiffness_z_n_per_m",
                "N/m",
                [0.0, 3000.0],
                Default::Float(1800.0),
                "z stiffness while holding (paper: 1800 N/m)",
            ),
            hand::RAMP_S,
            ParamSpec::float(
                "close_timeout_s",
                "s",
                [0.1, 30.0],
                Default::Float(3.0),
                "fail if the hand has not closed by then",
            ),
        ],
        failure_reasons: &["hand did not close"],
        ..hand::MANIFEST
    },
    contract: hand::contract(
        &[
            Command::always(Set::HandClose),
            Command::always(Set::StiffnessRamp),
        ],
        &[Command::always(Set::HandClose)],
        hand::CLOSED,
        hand::NOT_CLOSED,
    ),
    make: |leaf| {
        Ok(Box::new(HandAction::new(
            leaf,
            HandCommand::Close,
            "close_timeout_s",
            "hand did not close",
        )?))
    },
};
