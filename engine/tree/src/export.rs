//! Exports of a loaded tree: Graphviz DOT (view with `dot -Tsvg`) and BehaviorTree.CPP v4 XML
//! (view in Groot2). Both are views: the RON file stays the source.

use crate::manifest::Direction;
use crate::spec::{
    Kind, NodeId, ParallelPolicy, ParamValue, RunOncePolicy, ScriptStatus, TreeSpec,
};
use std::fmt::Write;

fn params_text(spec: &TreeSpec, leaf: u16) -> Vec<(String, String)> {
    let l = &spec.leaves[leaf as usize];
    let mut out = Vec::new();
    for (p, v) in l.manifest.params.iter().zip(&l.params) {
        let Some(v) = v else { continue };
        let s = match v {
            ParamValue::Float(x) => format!("{x}"),
            ParamValue::Int(x) => format!("{x}"),
            ParamValue::Bool(x) => format!("{x}"),
            ParamValue::Enum(x) => x.to_string(),
            ParamValue::Vec3(x) => format!("{};{};{}", x[0], x[1], x[2]),
            ParamValue::Statuses(xs) => xs
                .iter()
                .map(|s| match s {
                    ScriptStatus::Running => "RUNNING",
                    ScriptStatus::Success => "SUCCESS",
                    ScriptStatus::Failure => "FAILURE",
                })
                .collect::<Vec<_>>()
                .join(";"),
        };
        out.push((p.name.to_string(), s));
    }
    for (p, k) in l.manifest.ports.iter().zip(&l.ports) {
        if let Some(k) = k {
            out.push((
                p.name.to_string(),
                format!("{{{}}}", spec.keys[k.0 as usize].name),
            ));
        }
    }
    out
}

fn control_label(kind: &Kind) -> String {
    match kind {
        Kind::Sequence { memory } => format!("Sequence\\nmemory: {memory}"),
        Kind::Fallback { memory } => format!("Fallback\\nmemory: {memory}"),
        Kind::Parallel(ParallelPolicy::SuccessOnAll { synchronise }) => {
            format!("Parallel\\nSuccessOnAll (synchronise: {synchronise})")
        }
        Kind::Parallel(ParallelPolicy::SuccessOnOne) => "Parallel\\nSuccessOnOne".into(),
        Kind::Parallel(ParallelPolicy::Threshold { success, failure }) => {
            format!("Parallel\\nThreshold({success}, {failure})")
        }
        Kind::Retry { attempts } => format!("Retry\\nattempts: {attempts}"),
        Kind::Repeat { times } => format!(
            "Repeat\\ntimes: {}",
            times.map(|t| t.to_string()).unwrap_or("Forever".into())
        ),
        Kind::Timeout { timeout_ns } => format!("Timeout\\n{} s", *timeout_ns as f64 * 1e-9),
        Kind::Delay { delay_ns } => format!("Delay\\n{} s", *delay_ns as f64 * 1e-9),
        Kind::RunOnce(p) => format!(
            "RunOnce\\non: {}",
            if *p == RunOncePolicy::Success {
                "Success"
            } else {
                "Completion"
            }
        ),
        k => k.name().to_string(),
    }
}

/// A string inside a DOT double-quoted label: quotes and backslashes escaped, line breaks as
/// DOT's `\n`, other control characters dropped.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

/// Graphviz DOT: composites as boxes, decorators as diamonds-ish hexagons, leaves as rounded boxes.
pub fn to_dot(spec: &TreeSpec) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "digraph \"{}\" {{", esc(&spec.name));
    let _ = writeln!(s, "  node [fontname=\"Helvetica\", fontsize=10];");
    for (i, n) in spec.nodes.iter().enumerate() {
        let (label, shape) = match n.kind {
            Kind::Leaf(l) => {
                let m = spec.leaves[l as usize].manifest;
                let mut label = if n.name == m.name {
                    m.name.to_string()
                } else {
                    format!("{}\\n({})", esc(&n.name), m.name)
                };
                for (k, v) in params_text(spec, l) {
                    let _ = write!(label, "\\n{k}: {}", esc(&v));
                }
                (label, "box, style=rounded")
            }
            Kind::Sequence { .. } | Kind::Fallback { .. } | Kind::Parallel(_) => {
                (control_label(&n.kind), "box")
            }
            _ => (control_label(&n.kind), "hexagon"),
        };
        let label = if matches!(n.kind, Kind::Leaf(_)) || n.name == n.kind.name() {
            label
        } else {
            format!("{}\\n{label}", esc(&n.name))
        };
        let _ = writeln!(s, "  n{i} [label=\"{label}\", shape={shape}];");
    }
    for (i, n) in spec.nodes.iter().enumerate() {
        for (ci, c) in n.children.iter().enumerate() {
            let attr = if n.kind == Kind::Guard && ci == 0 {
                " [style=dashed, label=\"condition\"]"
            } else {
                ""
            };
            let _ = writeln!(s, "  n{i} -> n{}{attr};", c.0);
        }
    }
    s.push_str("}\n");
    s
}

/// A string as an XML attribute value: markup escaped, tabs and line breaks as character
/// references (an attribute's raw line break reads back as a space), and the control characters
/// XML 1.0 cannot hold at all replaced by U+FFFD.
fn xml_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c if c.is_control() => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// The node IDs BehaviorTree.CPP 4 registers itself (`BehaviorTreeFactory`'s constructor): a
/// leaf of ours with one of these names is exported as `Mocaman` + its name, since a file that
/// registers its own `Script` next to BT.CPP's does not load.
const BTCPP_BUILTINS: &[&str] = &[
    "Fallback",
    "AsyncFallback",
    "Sequence",
    "AsyncSequence",
    "SequenceWithMemory",
    "SequenceStar",
    "Parallel",
    "ParallelAll",
    "ReactiveSequence",
    "ReactiveFallback",
    "IfThenElse",
    "WhileDoElse",
    "Inverter",
    "RetryUntilSuccessful",
    "KeepRunningUntilFailure",
    "Repeat",
    "Timeout",
    "Delay",
    "RunOnce",
    "ForceSuccess",
    "ForceFailure",
    "AlwaysSuccess",
    "AlwaysFailure",
    "Script",
    "ScriptCondition",
    "SetBlackboard",
    "Sleep",
    "UnsetBlackboard",
    "SubTree",
    "Precondition",
    "Switch2",
    "Switch3",
    "Switch4",
    "Switch5",
    "Switch6",
    "LoopInt",
    "LoopBool",
    "LoopDouble",
    "LoopString",
    "WasEntryUpdated",
    "SkipUnlessUpdated",
    "WaitValueUpdate",
    "Root",
];

/// The BT.CPP node ID of one of our leaves.
pub fn btcpp_leaf_id(manifest_name: &str) -> String {
    if BTCPP_BUILTINS.contains(&manifest_name) {
        format!("Mocaman{manifest_name}")
    } else {
        manifest_name.to_string()
    }
}

/// The blackboard entry that latches a `RunOnce(on: Success)` in the BT.CPP export.
fn once_key(id: NodeId) -> String {
    format!("mocaman_once_{}", id.0)
}

/// BehaviorTree.CPP v4 XML, with a `TreeNodesModel` declaring every leaf's ports so Groot2 shows
/// them. The export means what the task file means, node by node, as far as BT.CPP's own nodes
/// allow; `docs/tree.md` gives the mapping with BT.CPP's semantics for each node, and
/// A tree that has no equal in BehaviorTree.CPP: where (`file:line:col` of the node) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {reason}")]
pub struct ExportError {
    /// The node's place in its file (`file:line:col`).
    pub location: String,
    /// Why it cannot be exported, and what to write instead.
    pub reason: String,
}

/// `tests/btcpp/` runs the exports in BT.CPP itself. What has no equal is refused with the reason:
/// `Parallel(policy: SuccessOnAll, synchronise: false)` (BT.CPP never ticks a completed child
/// again), and a `Timeout` or `Delay` that is not a whole number of milliseconds.
pub fn to_btcpp_xml(spec: &TreeSpec) -> Result<String, ExportError> {
    let mut body = String::new();
    let once: Vec<NodeId> = (0..spec.nodes.len())
        .map(|i| NodeId(i as u16))
        .filter(|n| spec.node(*n).kind == Kind::RunOnce(RunOncePolicy::Success))
        .collect();
    if once.is_empty() {
        xml_node(spec, TreeSpec::ROOT, 2, &mut body)?;
    } else {
        // The latches of `RunOnce(on: Success)`: set false once, when the tree is first ticked
        // (a `RunOnce` that then skips), then true by the node's first success.
        let init: Vec<String> = once
            .iter()
            .map(|n| format!("{} := false", once_key(*n)))
            .collect();
        let _ = writeln!(body, "    <Sequence name=\"mocaman_latches\">");
        let _ = writeln!(body, "      <RunOnce then_skip=\"true\">");
        let _ = writeln!(
            body,
            "        <Script code=\"{}\"/>",
            xml_attr(&init.join("; "))
        );
        let _ = writeln!(body, "      </RunOnce>");
        xml_node(spec, TreeSpec::ROOT, 3, &mut body)?;
        let _ = writeln!(body, "    </Sequence>");
    }
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"{}\">",
        xml_attr(&spec.name)
    );
    let _ = writeln!(s, "  <BehaviorTree ID=\"{}\">", xml_attr(&spec.name));
    s.push_str(&body);
    let _ = writeln!(s, "  </BehaviorTree>");
    let _ = writeln!(s, "  <TreeNodesModel>");
    let mut seen: Vec<&str> = Vec::new();
    for l in &spec.leaves {
        let m = l.manifest;
        if seen.contains(&m.name) {
            continue;
        }
        seen.push(m.name);
        let tag = if m.outcomes.running {
            "Action"
        } else {
            "Condition"
        };
        let _ = writeln!(s, "    <{tag} ID=\"{}\">", btcpp_leaf_id(m.name));
        for p in m.params {
            let _ = writeln!(
                s,
                "      <input_port name=\"{}\">{}</input_port>",
                p.name,
                xml_text(p.doc)
            );
        }
        for p in m.ports {
            let t = if p.dir == Direction::In {
                "input_port"
            } else {
                "output_port"
            };
            let _ = writeln!(
                s,
                "      <{t} name=\"{}\" type=\"{}\">{}</{t}>",
                p.name,
                p.ty.name(),
                xml_text(p.doc)
            );
        }
        let _ = writeln!(s, "    </{tag}>");
    }
    let _ = writeln!(s, "  </TreeNodesModel>");
    s.push_str("</root>\n");
    Ok(s)
}

/// Text content: markup escaped.
fn xml_text(s: &str) -> String {
    xml_attr(s)
}

/// Always RUNNING, from BT.CPP's own nodes.
const BTCPP_RUNNING: &str = "<KeepRunningUntilFailure><AlwaysSuccess/></KeepRunningUntilFailure>";

/// A `Parallel`, as a BT.CPP subtree that means the same.
///
/// BT.CPP's `Parallel` decides as soon as a child's completion reaches a threshold, without
/// ticking the children after it in that tick; ours (py_trees') ticks every child, then decides
/// (a later child's failure in the same tick wins over an earlier success with `SuccessOnOne`).
/// So each child is wrapped to record its completion in counters and stay RUNNING (not ticked
/// again until the parallel completes, as ours), and a last child, the judge, reads the counters
/// after all the others were ticked and returns the parallel's outcome; BT.CPP's
/// `Parallel(success_count: 1, failure_count: 1)` then ends with it and halts the running
/// children in order, as ours does. The counters are reset when the parallel starts.
fn xml_parallel(
    spec: &TreeSpec,
    id: NodeId,
    p: ParallelPolicy,
    depth: usize,
    s: &mut String,
) -> Result<(), ExportError> {
    let n = spec.node(id);
    let len = n.children.len();
    let (need_s, need_f, success_first) = match p {
        ParallelPolicy::SuccessOnAll { synchronise: false } => {
            return Err(ExportError {
                location: spec.location(id),
                reason: "`Parallel(policy: SuccessOnAll, synchronise: false)` ticks children that succeeded again until all succeed in one tick; BehaviorTree.CPP's `Parallel` and `ParallelAll` never tick a completed child again, so nothing there means the same (write `synchronise: true` to export it)".to_string(),
            });
        }
        ParallelPolicy::SuccessOnAll { synchronise: true } => (len, 1, false),
        ParallelPolicy::SuccessOnOne => (1, 1, false),
        ParallelPolicy::Threshold { success, failure } => {
            (success as usize, failure as usize, true)
        }
    };
    let ind = "  ".repeat(depth);
    let (ok, fail) = (
        format!("mocaman_ok_{}", id.0),
        format!("mocaman_fail_{}", id.0),
    );
    let name = if n.name == "Parallel" {
        " name=\"Parallel\"".to_string()
    } else {
        format!(" name=\"{}\"", xml_attr(&n.name))
    };
    let _ = writeln!(s, "{ind}<Sequence{name}>");
    let _ = writeln!(s, "{ind}  <Script code=\"{ok} := 0; {fail} := 0\"/>");
    let _ = writeln!(
        s,
        "{ind}  <Parallel success_count=\"1\" failure_count=\"1\">"
    );
    for c in &n.children {
        let _ = writeln!(s, "{ind}    <Sequence>");
        let _ = writeln!(s, "{ind}      <ForceSuccess>");
        let _ = writeln!(
            s,
            "{ind}        <Sequence _onSuccess=\"{ok} += 1\" _onFailure=\"{fail} += 1\">"
        );
        xml_node(spec, *c, depth + 5, s)?;
        let _ = writeln!(s, "{ind}        </Sequence>");
        let _ = writeln!(s, "{ind}      </ForceSuccess>");
        let _ = writeln!(s, "{ind}      {BTCPP_RUNNING}");
        let _ = writeln!(s, "{ind}    </Sequence>");
    }
    let reached = xml_attr(&format!("{ok} >= {need_s}"));
    let alive = xml_attr(&format!("{fail} < {need_f} && {len} - {fail} >= {need_s}"));
    if success_first {
        let _ = writeln!(s, "{ind}    <ReactiveFallback name=\"judge\">");
        let _ = writeln!(s, "{ind}      <ScriptCondition code=\"{reached}\"/>");
        let _ = writeln!(s, "{ind}      <ReactiveSequence>");
        let _ = writeln!(s, "{ind}        <ScriptCondition code=\"{alive}\"/>");
        let _ = writeln!(s, "{ind}        {BTCPP_RUNNING}");
        let _ = writeln!(s, "{ind}      </ReactiveSequence>");
        let _ = writeln!(s, "{ind}    </ReactiveFallback>");
    } else {
        let _ = writeln!(s, "{ind}    <ReactiveSequence name=\"judge\">");
        let _ = writeln!(s, "{ind}      <ScriptCondition code=\"{alive}\"/>");
        let _ = writeln!(s, "{ind}      <ReactiveFallback>");
        let _ = writeln!(s, "{ind}        <ScriptCondition code=\"{reached}\"/>");
        let _ = writeln!(s, "{ind}        {BTCPP_RUNNING}");
        let _ = writeln!(s, "{ind}      </ReactiveFallback>");
        let _ = writeln!(s, "{ind}    </ReactiveSequence>");
    }
    let _ = writeln!(s, "{ind}  </Parallel>");
    let _ = writeln!(s, "{ind}</Sequence>");
    Ok(())
}

/// A duration as BT.CPP's whole milliseconds, or why it cannot be one.
fn whole_ms(spec: &TreeSpec, id: NodeId, ns: u64, what: &str) -> Result<u64, ExportError> {
    if ns.is_multiple_of(1_000_000) {
        Ok(ns / 1_000_000)
    } else {
        Err(ExportError {
            location: spec.location(id),
            reason: format!(
                "`{what}` = {} s is not a whole number of milliseconds, and BehaviorTree.CPP's `{}` counts whole milliseconds",
                ns as f64 * 1e-9,
                spec.node(id).kind.name()
            ),
        })
    }
}

fn xml_node(spec: &TreeSpec, id: NodeId, depth: usize, s: &mut String) -> Result<(), ExportError> {
    let n = spec.node(id);
    let ind = "  ".repeat(depth);
    let name_attr = |default: &str| {
        if n.name != default {
            format!(" name=\"{}\"", xml_attr(&n.name))
        } else {
            String::new()
        }
    };
    let (tag, attrs) = match n.kind {
        Kind::Leaf(l) => {
            let m = spec.leaves[l as usize].manifest;
            let mut a = name_attr(m.name);
            for (k, v) in params_text(spec, l) {
                let _ = write!(a, " {k}=\"{}\"", xml_attr(&v));
            }
            let _ = writeln!(s, "{ind}<{}{a}/>", btcpp_leaf_id(m.name));
            return Ok(());
        }
        Kind::Sequence { memory } => (
            if memory {
                "Sequence"
            } else {
                "ReactiveSequence"
            },
            name_attr("Sequence"),
        ),
        Kind::Fallback { memory } => (
            if memory {
                "Fallback"
            } else {
                "ReactiveFallback"
            },
            name_attr("Fallback"),
        ),
        Kind::Parallel(p) => return xml_parallel(spec, id, p, depth, s),
        Kind::Inverter => ("Inverter", name_attr("Inverter")),
        Kind::ForceSuccess => ("ForceSuccess", name_attr("ForceSuccess")),
        Kind::ForceFailure => ("ForceFailure", name_attr("ForceFailure")),
        Kind::Retry { attempts } => (
            "RetryUntilSuccessful",
            format!("{} num_attempts=\"{attempts}\"", name_attr("Retry")),
        ),
        Kind::Repeat { times } => (
            "Repeat",
            format!(
                "{} num_cycles=\"{}\"",
                name_attr("Repeat"),
                times.map(|t| t as i64).unwrap_or(-1)
            ),
        ),
        Kind::Timeout { timeout_ns } => (
            "Timeout",
            format!(
                "{} msec=\"{}\"",
                name_attr("Timeout"),
                whole_ms(spec, id, timeout_ns, "timeout_s")?
            ),
        ),
        Kind::Delay { delay_ns } => (
            "Delay",
            format!(
                "{} delay_msec=\"{}\"",
                name_attr("Delay"),
                whole_ms(spec, id, delay_ns, "delay_s")?
            ),
        ),
        Kind::RunOnce(RunOncePolicy::Completion) => (
            "RunOnce",
            format!("{} then_skip=\"false\"", name_attr("RunOnce")),
        ),
        // BT.CPP's RunOnce latches any completion. Latching success only: a one-child Sequence
        // (which returns its child's status) that succeeds without ticking once the latch is set
        // (`_successIf`, checked when it starts) and sets it on its success (`_onSuccess`).
        Kind::RunOnce(RunOncePolicy::Success) => (
            "Sequence",
            format!(
                "{} _successIf=\"{k}\" _onSuccess=\"{k} := true\"",
                if n.name == "RunOnce" {
                    " name=\"RunOnce\"".to_string()
                } else {
                    format!(" name=\"{}\"", xml_attr(&n.name))
                },
                k = once_key(id)
            ),
        ),
        Kind::Guard => ("ReactiveSequence", name_attr("Guard")),
    };
    let _ = writeln!(s, "{ind}<{tag}{attrs}>");
    for c in &n.children {
        xml_node(spec, *c, depth + 1, s)?;
    }
    let _ = writeln!(s, "{ind}</{tag}>");
    Ok(())
}
