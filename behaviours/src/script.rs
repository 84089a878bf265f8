//! Scripted leaves, for testing trees without a robot: `Script` returns a given sequence of
//! statuses; `ScriptCondition` (`script_condition.rs`) is its instantaneous form (a guard's
//! condition). `stand_ins` replaces the leaves of any tree by scripted ones (what `mocaman tick
//! --script` runs), checked against each leaf's manifest.

use crate::contract::{Contract, Fact, Rule};
use crate::goal::Ctx;
use crate::leaf::{Behaviour, Leaf};
use mocaman_tree::manifest::{Default, ParamSpec, ParamType};
use mocaman_tree::{
    Blackboard, HaltProgress, LeafSpec, LeafStatus, Manifest, Outcomes, ScriptStatus, TreeSpec,
};
use std::collections::BTreeMap;

/// Script.
pub const LEAF: Leaf = Leaf {
    manifest: Manifest {
        name: "Script",
        summary: "Returns `statuses` one per tick, then repeats the last (the position carries over when it restarts). Its halt takes `halt_ticks` ticks. For testing trees.",
        params: &[
            ParamSpec::of(
                "statuses",
                ParamType::Statuses,
                Default::Required,
                "the statuses to return, one per tick",
            ),
            ParamSpec::of(
                "halt_ticks",
                ParamType::Int { min: 0, max: 20 },
                Default::Int(0),
                "ticks its halt takes after the tick that asks; above 10 (the manifest's bound) the engine reports an overrun",
            ),
        ],
        outcomes: Outcomes::ANY,
        failure_reasons: &["scripted failure"],
        halt_ticks: 10,
        ..Manifest::BLANK
    },
    contract: ANY_OUTCOME,
    make: |leaf| Ok(Box::new(Scripted::from_leaf(leaf)?)),
};

/// The contract of both scripted leaves: any outcome at any tick.
pub(crate) const ANY_OUTCOME: Contract = Contract {
    success: &[Rule::May(&[Fact::Always])],
    failure: &[Rule::May(&[Fact::Always])],
    ..Contract::NONE
};

/// A scripted leaf.
pub struct Scripted {
    statuses: Vec<ScriptStatus>,
    cursor: usize,
    halt_ticks: u32,
    remaining: u32,
}

impl Scripted {
    /// A leaf returning `statuses`, halting in `halt_ticks` ticks.
    pub fn new(statuses: Vec<ScriptStatus>, halt_ticks: u32) -> Self {
        Self {
            statuses,
            cursor: 0,
            halt_ticks,
            remaining: 0,
        }
    }
    /// From a `Script` or `ScriptCondition` leaf.
    pub fn from_leaf(leaf: &LeafSpec) -> Result<Self, String> {
        let statuses = leaf
            .statuses("statuses")
            .ok_or("parameter `statuses` missing")?
            .to_vec();
        if !leaf.manifest.outcomes.running && statuses.contains(&ScriptStatus::Running) {
            return Err("a ScriptCondition completes in one tick: `Running` is not allowed".into());
        }
        let halt = leaf.int("halt_ticks").unwrap_or(0).clamp(0, 20) as u32;
        Ok(Self::new(statuses, halt))
    }
}

impl Behaviour for Scripted {
    fn tick(&mut self, _cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> LeafStatus {
        let i = self.cursor.min(self.statuses.len().saturating_sub(1));
        self.cursor += 1;
        match self.statuses.get(i) {
            Some(ScriptStatus::Running) => LeafStatus::Running,
            Some(ScriptStatus::Success) => LeafStatus::Success,
            _ => LeafStatus::Failure("scripted failure"),
        }
    }
    fn halt(&mut self, _cx: &mut Ctx, _bb: &mut Blackboard, _now_ns: u64) -> HaltProgress {
        if self.remaining == 0 {
            if self.halt_ticks == 0 {
                return HaltProgress::Done;
            }
            self.remaining = self.halt_ticks;
            return HaltProgress::Pending;
        }
        self.remaining -= 1;
        if self.remaining == 0 {
            HaltProgress::Done
        } else {
            HaltProgress::Pending
        }
    }
}

/// Scripted stand-ins for every leaf of `spec`: the leaf named in `scripts` gets that script (a
/// name may not match more than one leaf), `Script`/`ScriptCondition` leaves keep their own, and the
/// others get `default` (an error without one). Every script must stay within the leaf's manifest
/// outcomes.
pub fn stand_ins(
    spec: &TreeSpec,
    scripts: &BTreeMap<String, Vec<ScriptStatus>>,
    default: Option<&[ScriptStatus]>,
) -> Result<Vec<Box<dyn Behaviour>>, Vec<String>> {
    let mut errors = Vec::new();
    for name in scripts.keys() {
        let n = spec
            .leaves
            .iter()
            .filter(|l| spec.node(l.node).name == *name)
            .count();
        if n == 0 {
            let names: Vec<&str> = spec
                .leaves
                .iter()
                .map(|l| spec.node(l.node).name.as_str())
                .collect();
            let help = mocaman_tree::diag::did_you_mean(name, names)
                .map(|h| format!(" ({h})"))
                .unwrap_or_default();
            errors.push(format!(
                "the script names `{name}`, which is not a leaf of the tree{help}"
            ));
        } else if n > 1 {
            errors.push(format!("the script names `{name}`, which {n} leaves are called: give them distinct `name:`s"));
        }
    }
    let mut out: Vec<Box<dyn Behaviour>> = Vec::with_capacity(spec.leaves.len());
    for leaf in &spec.leaves {
        let name = &spec.node(leaf.node).name;
        let statuses: Vec<ScriptStatus> = match (scripts.get(name), leaf.manifest.name) {
            (Some(s), _) => s.clone(),
            (None, "Script" | "ScriptCondition") => match Scripted::from_leaf(leaf) {
                Ok(s) => {
                    out.push(Box::new(s));
                    continue;
                }
                Err(e) => {
                    errors.push(format!("{}: {e}", spec.location(leaf.node)));
                    continue;
                }
            },
            (None, _) => {
                match default {
                    Some(d) => d.to_vec(),
                    None => {
                        errors.push(format!("{}: leaf `{name}` ({}) has no script and the script gives no `default`", spec.location(leaf.node), leaf.manifest.name));
                        continue;
                    }
                }
            }
        };
        let o = leaf.manifest.outcomes;
        for s in &statuses {
            let allowed = match s {
                ScriptStatus::Running => o.running,
                ScriptStatus::Success => o.success,
                ScriptStatus::Failure => o.failure,
            };
            if !allowed {
                errors.push(format!("{}: the script makes `{name}` ({}) return {s:?}, which its manifest does not allow", spec.location(leaf.node), leaf.manifest.name));
                break;
            }
        }
        if statuses.is_empty() {
            errors.push(format!("the script of `{name}` is empty"));
        }
        out.push(Box::new(Scripted::new(statuses, 0)));
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}
