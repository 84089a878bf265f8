//! MoveTo: the autonomous move to a pose (e.g. one stored by RecordPose), the same quintic as
//! Approach (`approach::GoTo`) without watching the motion capture.

use crate::approach::{PARAMS, REASONS};
use crate::resource::{MODE, REFERENCE};
use mocaman_tree::manifest::{Direction, Outcomes, PortSpec};
use mocaman_tree::{BbType, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "MoveTo",
    summary: "Autonomous move to a pose read at the start (e.g. one stored by `RecordPose`), as Approach but without watching the motion capture.",
    params: PARAMS,
    ports: &[PortSpec {
        name: "target",
        dir: Direction::In,
        ty: BbType::Pose,
        required: true,
        doc: "`world_from_target`",
    }],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: REASONS,
    resources: &[REFERENCE, MODE],
    halt_ticks: 0,
};

/// The abstract contract of MoveTo for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "MoveTo",
        on_start: &[],
        on_tick: &[
            Command::always(Set::ModeAutonomous),
            Command::when(&[Fact::Autonomous], Set::ReferenceTrajectory),
        ],
        on_halt: &[Command::always(Set::ReferenceHold)],
        success: &[Rule::May(&[Fact::Autonomous])],
        failure: &[Rule::Must(&[Fact::Fault]), Rule::May(&[Fact::Autonomous])],
    }
};
