//! RecordPose: store the measured EE pose on the blackboard (e.g. to return there later).

use crate::contract::{Command, Contract, Fact, Rule, Set};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf, need_port};
use crate::pose::pose_from_se3;
use mocaman_tree::manifest::PortSpec;
use mocaman_tree::{BbType, Blackboard, KeyId, LeafSpec, LeafStatus, Manifest, Outcomes, Value};

/// RecordPose.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "RecordPose",
        summary: "Writes the measured `world_from_ee` to `pose`. Instantaneous.",
        ports: &[PortSpec::output(
            "pose",
            BbType::Pose,
            "where to store `world_from_ee`",
        )],
        outcomes: Outcomes::INSTANT,
        ..Manifest::BLANK
    },
    contract: Contract {
        on_tick: &[Command::always(Set::PortMeasured)],
        success: &[Rule::Must(&[Fact::Always])],
        ..Contract::NONE
    },
    make: |leaf| Ok(Box::new(RecordPose::new(leaf)?)),
};

/// The behaviour.
pub struct RecordPose {
    key: KeyId,
}

impl RecordPose {
    /// From the loaded leaf.
    pub fn new(leaf: &LeafSpec) -> Result<Self, String> {
        Ok(Self {
            key: need_port(leaf, "pose")?,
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
