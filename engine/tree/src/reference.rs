//! The node reference: composites and decorators (rules written here, next to the code that
//! implements them) and every leaf from its manifest. `mocaman nodes` prints it;
//! `docs/nodes.md` is generated from it and a test keeps the file fresh.

use crate::blackboard::BbType;
use crate::manifest::{ControlDoc, Default as PDefault, Direction, Manifest};
use std::fmt::Write;

/// The control-flow nodes, with one rule per child outcome and what halting does.
pub const CONTROL: &[ControlDoc] = &[
    ControlDoc {
        name: "Sequence",
        class: "composite",
        fields: &[
            (
                "memory",
                "bool",
                "required",
                "resume at the running child (true) or start from the first child on every tick (false)",
            ),
            ("children", "list of nodes", "required", "at least one"),
        ],
        rules: &[
            "starting (not running before this tick): every child that is not idle is reset, then ticking starts at the first child",
            "child SUCCESS: tick the next child in the same tick; after the last, SUCCESS",
            "child RUNNING: RUNNING; with memory the next tick resumes at this child, without memory it starts again from the first child",
            "child FAILURE: FAILURE, with the child's reason",
            "memory false: when a child returns RUNNING or FAILURE, every later child that is still running is halted (a reactive sequence)",
            "halt: running children are halted, children first",
        ],
    },
    ControlDoc {
        name: "Fallback",
        class: "composite",
        fields: &[
            (
                "memory",
                "bool",
                "required",
                "resume at the running child (true) or re-try higher-priority children on every tick (false)",
            ),
            ("children", "list of nodes", "required", "at least one"),
        ],
        rules: &[
            "child FAILURE: tick the next child in the same tick; after the last, FAILURE with the last child's reason",
            "child RUNNING: RUNNING; with memory the next tick resumes at this child, without memory it starts again from the first child",
            "child SUCCESS: SUCCESS",
            "when the child that returned RUNNING or SUCCESS is not the one of the previous tick, every later child still running is halted (priority interrupt)",
            "memory true: on resuming, the earlier children (already failed) are reset",
            "halt: running children are halted, children first",
        ],
    },
    ControlDoc {
        name: "Parallel",
        class: "composite",
        fields: &[
            (
                "policy",
                "SuccessOnAll | SuccessOnOne | Threshold(success: n, failure: m)",
                "required",
                "when the parallel completes",
            ),
            (
                "synchronise",
                "bool",
                "true",
                "SuccessOnAll only: a child that succeeded is not ticked again until the parallel completes",
            ),
            ("children", "list of nodes", "required", "at least one"),
        ],
        rules: &[
            "starting: every child that is not idle is reset",
            "every tick, every child is ticked in order (SuccessOnAll with synchronise: except those that succeeded; Threshold: except those that completed)",
            "SuccessOnAll / SuccessOnOne: any child FAILURE: FAILURE (the first failed child's reason); otherwise SUCCESS when all (SuccessOnAll) or one (SuccessOnOne) succeeded; otherwise RUNNING",
            "Threshold(success: n, failure: m): SUCCESS when at least n succeeded; FAILURE when at least m failed or n can no longer be reached; otherwise RUNNING",
            "on completion, children still running are halted",
            "halt: running children are halted",
        ],
    },
    ControlDoc {
        name: "Inverter",
        class: "decorator",
        fields: &[("child", "node", "required", "")],
        rules: &[
            "child SUCCESS: FAILURE",
            "child FAILURE: SUCCESS",
            "child RUNNING: RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "ForceSuccess",
        class: "decorator",
        fields: &[("child", "node", "required", "")],
        rules: &[
            "child SUCCESS or FAILURE: SUCCESS",
            "child RUNNING: RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "ForceFailure",
        class: "decorator",
        fields: &[("child", "node", "required", "")],
        rules: &[
            "child SUCCESS or FAILURE: FAILURE",
            "child RUNNING: RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "Retry",
        class: "decorator",
        fields: &[
            (
                "attempts",
                "integer >= 1",
                "required",
                "attempts in all, the first included",
            ),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "starting: the failure count is reset",
            "child FAILURE: count it; below `attempts`: RUNNING (the child starts again on the next tick, not in this one); at `attempts`: FAILURE with the child's reason",
            "child SUCCESS: SUCCESS",
            "child RUNNING: RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "Repeat",
        class: "decorator",
        fields: &[
            (
                "times",
                "integer >= 1 | Forever",
                "required",
                "successes in all",
            ),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "starting: the success count is reset",
            "child SUCCESS: count it; at `times`: SUCCESS; otherwise RUNNING (the child starts again on the next tick)",
            "child FAILURE: FAILURE",
            "child RUNNING: RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "Timeout",
        class: "decorator",
        fields: &[
            ("timeout_s", "float in [0.001, 1e6] s", "required", ""),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "starting: the deadline is now + timeout_s",
            "the child is ticked; if it is still RUNNING and now > deadline: the child is halted, FAILURE (`timed out`)",
            "otherwise: the child's status",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "Delay",
        class: "decorator",
        fields: &[
            ("delay_s", "float in [0, 1e6] s", "required", ""),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "starting: the start time is now",
            "before start + delay_s: RUNNING, the child is not ticked",
            "from then on: the child is ticked and its status returned",
            "halt: halts the child (py_trees has no Delay; this follows BehaviorTree.CPP)",
        ],
    },
    ControlDoc {
        name: "RunOnce",
        class: "decorator",
        fields: &[
            (
                "on",
                "Completion | Success",
                "Completion",
                "latch the first completion, or the first success only",
            ),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "not latched: the child is ticked and its status returned; a completion (or a success, with `on: Success`) latches",
            "latched: the latched status, without ticking the child, for the rest of the run (halting does not clear it)",
            "halt: halts the child (a halt is not a completion)",
        ],
    },
    ControlDoc {
        name: "Guard",
        class: "decorator",
        fields: &[
            (
                "condition",
                "node that completes in one tick",
                "required",
                "checked on every tick",
            ),
            ("child", "node", "required", ""),
        ],
        rules: &[
            "every tick, first the condition is ticked",
            "condition FAILURE: the child is halted if running, FAILURE (the condition's reason)",
            "condition SUCCESS: the child is ticked and its status returned",
            "the condition must complete in one tick: the loader rejects a condition that can return RUNNING",
            "halt: halts the child",
        ],
    },
    ControlDoc {
        name: "Subtree",
        class: "include",
        fields: &[
            (
                "file",
                "path",
                "required",
                "a task file, relative to this file; its `root` is inlined here",
            ),
            (
                "params",
                "map name -> value",
                "{}",
                "values for the parameters the subtree declares in its `params`",
            ),
            (
                "remap",
                "map subtree key -> this tree's key",
                "{}",
                "the subtree's blackboard keys that are this tree's keys (same type); the others are private to this include",
            ),
        ],
        rules: &["the subtree's root takes the place of this node; include cycles are errors"],
    },
];

fn default_text(d: &PDefault) -> String {
    match d {
        PDefault::Required => "required".into(),
        PDefault::Optional => "optional".into(),
        PDefault::Float(x) => format!("{x}"),
        PDefault::Int(x) => format!("{x}"),
        PDefault::Bool(x) => format!("{x}"),
        PDefault::Enum(x) => x.to_string(),
        PDefault::Vec3(x) => format!("({}, {}, {})", x[0], x[1], x[2]),
    }
}

/// The whole reference as Markdown.
pub fn markdown(
    manifests: &[&'static Manifest],
    externals: &[(&'static str, BbType, &'static str)],
) -> String {
    let mut s = String::new();
    s.push_str("# Node reference\n\n");
    s.push_str(
        "Generated by `mocaman nodes` from the node manifests (`behaviours/`) and the rules in\n",
    );
    s.push_str("`engine/tree/src/reference.rs`; `tests/nodes_reference.rs` fails when this file is stale.\n");
    s.push_str("Regenerate with `cargo run --quiet -- nodes > docs/nodes.md`.\n\n");
    s.push_str(
        "Every node takes an optional `name: \"...\"` (shown in traces, used by scripts). Every leaf\n",
    );
    s.push_str("also takes an optional `untimed: \"reason\"`: why it may wait on the worker without a timeout\n");
    s.push_str("(the wait check of `mocaman check` and `mocaman verify` accepts it).\n");
    s.push_str("Statuses: RUNNING, SUCCESS, FAILURE; IDLE is a node not started or halted.\n\n");
    s.push_str("## Control nodes\n\n");
    for c in CONTROL {
        let _ = writeln!(s, "### {} ({})\n", c.name, c.class);
        s.push_str("| field | type | default | meaning |\n|---|---|---|---|\n");
        for (n, t, d, m) in c.fields {
            let _ = writeln!(s, "| `{n}` | {t} | {d} | {m} |");
        }
        s.push('\n');
        for r in c.rules {
            let _ = writeln!(s, "- {r}");
        }
        s.push('\n');
    }
    s.push_str("## Blackboard\n\n");
    s.push_str("Keys are declared in the tree: `blackboard: {\"home\": Pose, \"n\": Int(init: 0), \"wrist\": Pose(external: \"human_wrist\")}`.\n");
    s.push_str("Types: `Bool`, `Int`, `Float`, `Vec3` `(x, y, z)`, `Pose` `Pose(xyz_m: (x, y, z), rpy_rad: (r, p, y))`.\n");
    s.push_str("A key is read only after it can have been written: an `init` value, an external source, or a\n");
    s.push_str("writer earlier in depth-first order. External sources the runtime fills before every tick:\n\n");
    s.push_str("| source | type | meaning |\n|---|---|---|\n");
    for (n, t, m) in externals {
        let _ = writeln!(s, "| `{n}` | {} | {m} |", t.name());
    }
    s.push_str("\n## Leaves\n\n");
    for m in manifests {
        let _ = writeln!(s, "### {}\n\n{}\n", m.name, m.summary);
        if !m.params.is_empty() {
            s.push_str("| parameter | type | default | meaning |\n|---|---|---|---|\n");
            for p in m.params {
                let _ = writeln!(
                    s,
                    "| `{}` | {} | {} | {} |",
                    p.name,
                    p.ty.describe(),
                    default_text(&p.default),
                    p.doc
                );
            }
            s.push('\n');
        }
        if !m.ports.is_empty() {
            s.push_str("| port | direction | type | required | meaning |\n|---|---|---|---|---|\n");
            for p in m.ports {
                let dir = if p.dir == Direction::In {
                    "reads"
                } else {
                    "writes"
                };
                let _ = writeln!(
                    s,
                    "| `{}` | {dir} | {} | {} | {} |",
                    p.name,
                    p.ty.name(),
                    if p.required { "yes" } else { "no" },
                    p.doc
                );
            }
            s.push('\n');
        }
        let mut outs = Vec::new();
        if m.outcomes.running {
            outs.push("RUNNING");
        }
        if m.outcomes.success {
            outs.push("SUCCESS");
        }
        if m.outcomes.failure {
            outs.push("FAILURE");
        }
        let _ = writeln!(
            s,
            "- outcomes: {}{}",
            outs.join(", "),
            if m.outcomes.running {
                ""
            } else {
                " (instantaneous: may be a guard's condition)"
            }
        );
        if !m.failure_reasons.is_empty() {
            let rs: Vec<String> = m.failure_reasons.iter().map(|r| format!("`{r}`")).collect();
            let _ = writeln!(s, "- failure reasons: {}", rs.join(", "));
        }
        let res = if m.resources.is_empty() {
            "none".to_string()
        } else {
            m.resources.join(", ")
        };
        let _ = writeln!(s, "- resources commanded: {res}");
        let _ = writeln!(
            s,
            "- halt: {}\n",
            if m.halt_ticks == 0 {
                "immediate (in the tick that asks)".to_string()
            } else {
                format!("at most {} ticks after the tick that asks", m.halt_ticks)
            }
        );
    }
    s
}
