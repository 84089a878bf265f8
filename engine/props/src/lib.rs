//! mocaman-props: the properties a task author writes, and the one evaluator that checks them.
//!
//! - [`lang`]: the language (propositions over leaf statuses, the supervisor's mode and priority,
//!   the clamp, the hand, gestures, blackboard values and a run's signals; `Always`, `Never`,
//!   `Eventually`, `Implies`, `And`/`Or`/`Not`, `Since`/`Until`, `Within`, `ForAtLeast`, ...),
//!   parsed from the task file's `properties:` with positioned errors.
//! - [`library.ron`](../library.ron): the named properties, the supervisor's rules and the mistakes
//!   authors make among them; [`DEFAULTS`] are checked for every task.
//! - [`eval`]: the compiled [`PropertySet`] and its memory [`PropState`]; used by the model checker
//!   (`mocaman-verify`), the monitor of every run (`mocaman-runtime`) and the simulation search.
//!
//! The language and the three checks are documented in docs/verify.md §Properties.

mod atoms;
pub mod eval;
pub mod lang;

pub use eval::{Frame, KeyRead, NONE, PropState, PropertySet, Signals, SlotKind, Why};
pub use lang::{Formula, HandIs, ModeIs, OnViolation, Prop, PropertyDef, RequestIs, Signal};

use mocaman_input::diag::Diagnostic;
use mocaman_input::ron_reader::{self, Val};
use mocaman_tree::{Kind, Status, TreeSpec, TreeState};

/// The library's text.
pub const LIBRARY: &str = include_str!("../library.ron");
/// The library's file name in messages.
pub const LIBRARY_FILE: &str = "engine/props/library.ron";

/// The library entries checked for every task, in report order.
pub const DEFAULTS: [&str; 6] = [
    "never_conjoined_unclamped",
    "force_ends_conjoined",
    "no_motion_after_unclamp",
    "not_holding_at_success",
    "one_commander_per_resource",
    "no_unclamp_while_holding",
];

/// The library's entries, parsed against `spec` (an entry may name a behaviour).
fn library(
    spec: Option<&TreeSpec>,
    p_kinds: &mut Vec<(String, Vec<mocaman_tree::NodeId>)>,
) -> Result<Vec<PropertyDef>, Vec<Diagnostic>> {
    let v = ron_reader::parse(LIBRARY).map_err(|e| {
        vec![Diagnostic::new(
            LIBRARY_FILE,
            LIBRARY,
            e.pos,
            format!("syntax: {}", e.message),
        )]
    })?;
    let mut p = lang::Parser {
        spec,
        display: LIBRARY_FILE,
        src: LIBRARY,
        diags: Vec::new(),
        kinds: std::mem::take(p_kinds),
    };
    let mut out = Vec::new();
    if let Val::List(items) = &v.value {
        for it in items {
            if let Some(Ok(mut d)) = p.entry(it) {
                d.origin = "library".into();
                out.push(d);
            }
        }
    } else {
        p.error(v.pos, "the library is a list of `Property(...)`", None);
    }
    *p_kinds = p.kinds;
    if p.diags.is_empty() {
        Ok(out)
    } else {
        Err(p.diags)
    }
}

/// The library's entries (the names and docs, for the reference and `--help`).
pub fn library_entries() -> Result<Vec<PropertyDef>, Vec<Diagnostic>> {
    library(None, &mut Vec::new())
}

/// The properties of `spec`: the [`DEFAULTS`], then the task file's own and the library entries
/// it names with `Use`, compiled. Errors are positioned in the task file.
pub fn properties_of(spec: &TreeSpec) -> Result<PropertySet, Vec<Diagnostic>> {
    let mut kinds = Vec::new();
    let lib = library(Some(spec), &mut kinds)?;
    let mut defs: Vec<PropertyDef> = DEFAULTS
        .iter()
        .filter_map(|n| lib.iter().find(|d| d.name == *n).cloned())
        .collect();
    let mut diags = Vec::new();
    if let Some(src) = &spec.properties {
        let mut p = lang::Parser {
            spec: Some(spec),
            display: &src.display,
            src: &src.src,
            diags: Vec::new(),
            kinds,
        };
        match &src.value.value {
            Val::List(items) => {
                for it in items {
                    let (d, pos) = match p.entry(it) {
                        Some(Ok(d)) => (d, it.pos),
                        Some(Err((name, pos))) => match lib.iter().find(|d| d.name == name) {
                            Some(d) => (d.clone(), pos),
                            None => {
                                let help = mocaman_input::diag::did_you_mean(
                                    &name,
                                    lib.iter().map(|d| d.name.as_str()),
                                );
                                p.error(pos, format!("the library has no property `{name}`"), help);
                                continue;
                            }
                        },
                        None => continue,
                    };
                    if let Some(prev) = defs.iter().find(|x| x.name == d.name) {
                        let already = if prev.origin == "library" && DEFAULTS.contains(&d.name.as_str()) {
                            "is checked for every task already".to_string()
                        } else {
                            format!("is defined twice (first at {})", prev.origin)
                        };
                        p.error(pos, format!("property `{}` {already}", d.name), None);
                        continue;
                    }
                    defs.push(d);
                }
            }
            other => p.error(
                src.value.pos,
                format!("`properties` takes a list, found {}", other.kind()),
                Some("`properties: [Use(\"hand_closes_only_while_conjoined\"), Property(name: ..., check: ...)]`".into()),
            ),
        }
        diags = p.diags;
        kinds = p.kinds;
    }
    if !diags.is_empty() {
        return Err(diags);
    }
    let names = |p: &Prop| prop_text(spec, &kinds, p);
    let nodes = kinds.iter().map(|(_, v)| v.clone()).collect();
    Ok(PropertySet::compile(defs, nodes, &names))
}

/// A proposition as a task file writes it.
fn prop_text(spec: &TreeSpec, kinds: &[(String, Vec<mocaman_tree::NodeId>)], p: &Prop) -> String {
    let status = |s: Status| match s {
        Status::Idle => "Idle",
        Status::Running => "Running",
        Status::Success => "Succeeded",
        Status::Failure => "Failed",
    };
    match *p {
        Prop::Const(b) => b.to_string(),
        Prop::Node(n, s) => format!(
            "{}(\"{}\")",
            status(s),
            spec.nodes
                .get(n.0 as usize)
                .map_or("?", |x| x.name.as_str())
        ),
        Prop::Task(s) => format!("Task({})", status(s).to_lowercase()),
        Prop::Mode(m) => format!("Mode({})", format!("{m:?}").to_lowercase()),
        Prop::Priority(p) => format!("Priority({})", format!("{p:?}").to_lowercase()),
        Prop::Request(r) => format!("Request({})", format!("{r:?}").to_lowercase()),
        Prop::Clamp(c) => format!("Clamp({})", if c { "closed" } else { "open" }),
        Prop::Hand(h) => format!("Hand({})", format!("{h:?}").to_lowercase()),
        Prop::HandCommand(c) => format!("HandCommand({})", if c { "close" } else { "open" }),
        Prop::Holding => "holding".into(),
        Prop::Gesture(g) => format!("Gesture({})", g.name()),
        Prop::Motion(m) => format!("Motion({})", format!("{m:?}").to_lowercase()),
        Prop::ForceOver => "force_over".into(),
        Prop::Contended => "contended".into(),
        Prop::AnyRunning(i) => format!(
            "AnyRunning(\"{}\")",
            kinds.get(i as usize).map_or("?", |(k, _)| k.as_str())
        ),
        Prop::KeyBool(k, b) => format!(
            "Key(\"{}\", {b})",
            spec.keys.get(k.0 as usize).map_or("?", |x| x.name.as_str())
        ),
        Prop::KeySet(k) => format!(
            "Key(\"{}\", set)",
            spec.keys.get(k.0 as usize).map_or("?", |x| x.name.as_str())
        ),
        Prop::Signal(s, above, x) => {
            let (n, u) = match s {
                Signal::ForceN => ("Force", "_n"),
                Signal::EeSpeedMPerS => ("EeSpeed", "_m_per_s"),
                Signal::BaseSpeedMPerS => ("BaseSpeed", "_m_per_s"),
            };
            format!("{n}({}{u}: {x})", if above { "above" } else { "below" })
        }
    }
}

/// How many running leaves of `state` command each resource (their manifests' `resources`; the
/// order of `mocaman_behaviours::resource::ALL`).
pub fn commanders(spec: &TreeSpec, state: &TreeState) -> [u8; 5] {
    let all = mocaman_behaviours::resource::ALL;
    let mut out = [0u8; 5];
    for (i, n) in spec.nodes.iter().enumerate() {
        if let Kind::Leaf(l) = n.kind
            && state
                .nodes
                .get(i)
                .is_some_and(|s| s.status == Status::Running)
            && let Some(leaf) = spec.leaves.get(l as usize)
        {
            for r in leaf.manifest.resources {
                if let Some(k) = all.iter().position(|x| x == r) {
                    out[k] = out[k].saturating_add(1);
                }
            }
        }
    }
    out
}
