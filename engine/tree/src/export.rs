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

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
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
                    format!("{}\\n({})", n.name, m.name)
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

fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// BehaviorTree.CPP v4 XML, with a `TreeNodesModel` declaring every leaf's ports so Groot2 shows
/// them. Mapping: `Sequence(memory: true)` is BT.CPP `Sequence`, `memory: false` is
/// `ReactiveSequence`; the same for `Fallback`; `Guard` becomes a `ReactiveSequence` of the
/// condition and the child; `Retry` is `RetryUntilSuccessful`.
pub fn to_btcpp_xml(spec: &TreeSpec) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"{}\">",
        xml_attr(&spec.name)
    );
    let _ = writeln!(s, "  <BehaviorTree ID=\"{}\">", xml_attr(&spec.name));
    xml_node(spec, TreeSpec::ROOT, 2, &mut s);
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
        let _ = writeln!(s, "    <{tag} ID=\"{}\">", m.name);
        for p in m.params {
            let _ = writeln!(
                s,
                "      <input_port name=\"{}\">{}</input_port>",
                p.name,
                xml_attr(p.doc)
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
                xml_attr(p.doc)
            );
        }
        let _ = writeln!(s, "    </{tag}>");
    }
    let _ = writeln!(s, "  </TreeNodesModel>");
    s.push_str("</root>\n");
    s
}

fn xml_node(spec: &TreeSpec, id: NodeId, depth: usize, s: &mut String) {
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
            let _ = writeln!(s, "{ind}<{}{a}/>", m.name);
            return;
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
        Kind::Parallel(p) => {
            let len = n.children.len();
            let (succ, fail) = match p {
                ParallelPolicy::SuccessOnAll { .. } => (len, 1),
                ParallelPolicy::SuccessOnOne => (1, 1),
                ParallelPolicy::Threshold { success, failure } => {
                    (success as usize, failure as usize)
                }
            };
            (
                "Parallel",
                format!(
                    "{} success_count=\"{succ}\" failure_count=\"{fail}\"",
                    name_attr("Parallel")
                ),
            )
        }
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
                timeout_ns / 1_000_000
            ),
        ),
        Kind::Delay { delay_ns } => (
            "Delay",
            format!(
                "{} delay_msec=\"{}\"",
                name_attr("Delay"),
                delay_ns / 1_000_000
            ),
        ),
        Kind::RunOnce(_) => (
            "RunOnce",
            format!("{} then_skip=\"false\"", name_attr("RunOnce")),
        ),
        Kind::Guard => ("ReactiveSequence", name_attr("Guard")),
    };
    let _ = writeln!(s, "{ind}<{tag}{attrs}>");
    for c in &n.children {
        xml_node(spec, *c, depth + 1, s);
    }
    let _ = writeln!(s, "{ind}</{tag}>");
}
