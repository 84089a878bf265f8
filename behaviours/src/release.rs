//! Release: open the SoftHand and ramp the z stiffness back down (SPEC.md section 4).

use crate::goal::HandCommand;
use crate::grasp::HandAction;
use crate::resource::{HAND, STIFFNESS};
use crate::{need_f, secs_to_ns};
use mocaman_tree::manifest::{Default, Outcomes, ParamSpec, ParamType};
use mocaman_tree::{LeafSpec, Manifest};

/// Manifest.
pub const MANIFEST: Manifest = Manifest {
    name: "Release",
    summary: "Opens the hand and ramps the z stiffness linearly from the value in effect to `stiffness_z_n_per_m` over `ramp_s`; the stiffness then stays the task's. Succeeds when the hand reports open and the ramp has ended. Halting leaves the hand and the stiffness as they are.",
    params: &[
        ParamSpec {
            name: "stiffness_z_n_per_m",
            ty: ParamType::Float {
                unit: "N/m",
                min: 0.0,
                max: 3000.0,
            },
            default: Default::Float(300.0),
            doc: "z stiffness without a load (paper: 300 N/m)",
        },
        ParamSpec {
            name: "ramp_s",
            ty: ParamType::Float {
                unit: "s",
                min: 0.0,
                max: 10.0,
            },
            default: Default::Float(1.0),
            doc: "duration of the stiffness ramp",
        },
        ParamSpec {
            name: "open_timeout_s",
            ty: ParamType::Float {
                unit: "s",
                min: 0.1,
                max: 30.0,
            },
            default: Default::Float(3.0),
            doc: "fail if the hand has not opened by then",
        },
    ],
    ports: &[],
    outcomes: Outcomes {
        running: true,
        success: true,
        failure: true,
    },
    failure_reasons: &["hand did not open"],
    resources: &[HAND, STIFFNESS],
    halt_ticks: 0,
};

/// The abstract contract of Release for the model checker (see `contract.rs`).
pub const CONTRACT: crate::contract::Contract = {
    #[allow(unused_imports)]
    use crate::contract::{Command, Fact, Rule, Set};
    crate::contract::Contract {
        name: "Release",
        on_start: &[
            Command::always(Set::HandOpen),
            Command::always(Set::StiffnessRamp),
        ],
        on_tick: &[Command::always(Set::HandOpen)],
        on_halt: &[],
        success: &[Rule::May(&[Fact::HandOpen])],
        failure: &[Rule::May(&[Fact::HandNotOpen])],
    }
};

/// The Release behaviour.
pub struct Release;

impl Release {
    /// From the loaded leaf.
    #[allow(clippy::new_ret_no_self)]
    pub fn new(leaf: &LeafSpec) -> Result<HandAction, String> {
        Ok(HandAction {
            command: HandCommand::Open,
            stiffness_n_per_m: need_f(leaf, "stiffness_z_n_per_m")?,
            ramp_ns: secs_to_ns(need_f(leaf, "ramp_s")?),
            timeout_ns: secs_to_ns(need_f(leaf, "open_timeout_s")?),
            start_ns: 0,
            failure: "hand did not open",
        })
    }
}
