//! RecordPose: store the measured EE pose on the blackboard (e.g. to return there later).

use crate::{Behaviour, Ctx, pose_from_se3};
use mocaman_tree::manifest::{Direction, Outcomes, PortSpec};
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Value};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "RecordPose",
    summary: "Writes the measured `world_from_ee` to `pose`. Instantaneous.",
    params: &[],
    ports: &[PortSpec {
        name: "pose",
        dir: Direction::Out,
        ty: BbType::Pose,
        required: true,
        doc: "where to store `world_from_ee`",
    }],
    outcomes: Outcomes {
        running: false,
        success: true,
        failure: false,
    },
    failure_reasons: &[],
    resources: &[],
    halt_ticks: 0,
};

/// The abstract contract of RecordPose for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "RecordPose",
        on_start: &[],
        on_tick: &[Command::always(Set::PortMeasured)],
        on_halt: &[],
        success: &[Rule::Must(&[Fact::Always])],
        failure: &[],
    }
};

/// The behaviour.
pub struct RecordPose {
    key: KeyId,
}

impl RecordPose {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: leaf.port("pose").ok_or("port `pose` unbound")?,
        })
    }
}

impl Behaviour for RecordPose {
    fn tick(&mut self, cx: &mut Ctx, bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        bb.set(
            self.key,
            Value::Pose(pose_from_se3(&cx.snapshot.world_from_ee)),
        );
        LeafStatus::Success
    }
}
