//! MoveTo: the autonomous move to a pose (e.g. one stored by RecordPose), the quintic of
//! [`crate::go_to`] without watching the motion capture.

use crate::contract::{Command, Contract, Fact, Set};
use crate::go_to::{self, GoTo};
use crate::leaf::Leaf;
use mocaman_tree::manifest::PortSpec;
use mocaman_tree::{BbType, Manifest};

/// MoveTo.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "MoveTo",
        summary: "Autonomous move to a pose read at the start (e.g. one stored by `RecordPose`), as Approach but without watching the motion capture.",
        ports: &[PortSpec::input(
            "target",
            BbType::Pose,
            "`world_from_target`",
        )],
        ..go_to::MANIFEST
    },
    contract: Contract {
        on_tick: &[
            Command::always(Set::ModeAutonomous),
            Command::when(&[Fact::Autonomous], Set::ReferenceTrajectory),
            // Until it has planned: hold where it is while the supervisor has not granted
            // autonomous mode.
            Command::when(&[Fact::Waiting], Set::ReferenceHold),
        ],
        ..go_to::CONTRACT
    },
    make: |leaf| Ok(Box::new(GoTo::new(leaf, false)?)),
};
