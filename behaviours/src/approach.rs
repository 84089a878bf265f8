//! Approach: the autonomous approach to the worker's wrist (docs/tree.md, "The shipped leaves"),
//! the quintic of [`crate::go_to`] with the motion capture watched by the supervisor.

use crate::contract::{Command, Contract, Fact, Set};
use crate::go_to::{self, GoTo};
use crate::leaf::Leaf;
use mocaman_tree::manifest::PortSpec;
use mocaman_tree::{BbType, Manifest};

/// Approach.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Approach",
        summary: "Autonomous approach to a pose read once at the start (normally the human's wrist from motion capture): requests autonomous mode with the human pose watched by the supervisor, waits until the supervisor grants it, then follows a quintic from the measured EE pose. Succeeds when within `tolerance_m` after the trajectory. Halting holds the current pose.",
        ports: &[PortSpec::input(
            "target",
            BbType::Pose,
            "`world_from_target`, e.g. the external `human_wrist`",
        )],
        ..go_to::MANIFEST
    },
    contract: Contract {
        on_tick: &[
            Command::always(Set::ModeAutonomousHuman),
            Command::when(&[Fact::Autonomous], Set::ReferenceTrajectory),
            // Until it has planned: hold where it is while the supervisor has not granted
            // autonomous mode.
            Command::when(&[Fact::Waiting], Set::ReferenceHold),
        ],
        ..go_to::CONTRACT
    },
    make: |leaf| Ok(Box::new(GoTo::new(leaf, true)?)),
};
