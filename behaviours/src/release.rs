//! Release: open the SoftHand and ramp the z stiffness back down (docs/tree.md, "The shipped
//! leaves": 1800 -> 300 N/m, the paper's values).

use crate::contract::{Command, Set};
use crate::goal::HandCommand;
use crate::hand::{self, HandAction};
use crate::leaf::Leaf;
use mocaman_tree::Manifest;
use mocaman_tree::manifest::{Default, ParamSpec};

/// Release.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Release",
        summary: "Opens the hand and ramps the z stiffness linearly from the value in effect to `stiffness_z_n_per_m` over `ramp_s`; the stiffness then stays the task's. Succeeds when the hand reports open and the ramp has ended. Halting leaves the hand and the stiffness as they are.",
        params: &[
            ParamSpec::float(
                "stiffness_z_n_per_m",
                "N/m",
                [0.0, 3000.0],
                Default::Float(300.0),
                "z stiffness without a load (paper: 300 N/m)",
            ),
            hand::RAMP_S,
            ParamSpec::float(
                "open_timeout_s",
                "s",
                [0.1, 30.0],
                Default::Float(3.0),
                "fail if the hand has not opened by then",
            ),
        ],
        failure_reasons: &["hand did not open"],
        ..hand::MANIFEST
    },
    contract: hand::contract(
        &[
            Command::always(Set::HandOpen),
            Command::always(Set::StiffnessRamp),
        ],
        &[Command::always(Set::HandOpen)],
        hand::OPEN,
        hand::NOT_OPEN,
    ),
    make: |leaf| {
        Ok(Box::new(HandAction::new(
            leaf,
            HandCommand::Open,
            "open_timeout_s",
            "hand did not open",
        )?))
    },
};
