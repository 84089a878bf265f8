//! The task-author verbs: `check`, `nodes`, `tick`, `export`.

use mocaman_behaviours::{Ctx, Driver, Registry, Snapshot, TaskGoal, script::stand_ins};
use mocaman_robot::Se3;
use mocaman_tree::{Event, LoadOptions, ScriptStatus, Status, TreeSpec, TreeState, load_file_with};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Load and build one file (subtrees also from `include_dirs`); the error is the rendered
/// diagnostics.
pub fn load(path: &Path, include_dirs: &[PathBuf]) -> Result<TreeSpec, String> {
    let opts = LoadOptions {
        include_dirs: include_dirs.to_vec(),
    };
    let spec = load_file_with(path, &Registry, &opts).map_err(|ds| {
        let n = ds.len();
        let mut s: String = ds.iter().map(|d| format!("{d}\n\n")).collect();
        let _ = write!(
            s,
            "{}: {n} error{}",
            path.display(),
            if n == 1 { "" } else { "s" }
        );
        s
    })?;
    mocaman_behaviours::build(&spec).map_err(|es| es.join("\n"))?;
    Ok(spec)
}

/// `mocaman check FILE...`: every error of every file; Ok lists what was checked.
pub fn check(files: &[PathBuf], include_dirs: &[PathBuf]) -> Result<String, String> {
    let mut ok = String::new();
    let mut errors = String::new();
    for f in files {
        match load(f, include_dirs) {
            Ok(spec) => {
                let findings = mocaman_verify::checks::run(&spec);
                let mut failed = false;
                for x in &findings {
                    let line = x.render(&spec);
                    if x.severity == mocaman_verify::checks::Severity::Error {
                        failed = true;
                        let _ = writeln!(errors, "{line}\n");
                    } else {
                        let _ = writeln!(ok, "{line}");
                    }
                }
                if failed {
                    continue;
                }
                let _ = writeln!(
                    ok,
                    "ok: {} (tree `{}`: {} nodes, {} leaves, {} blackboard keys, {} files)",
                    f.display(),
                    spec.name,
                    spec.nodes.len(),
                    spec.leaves.len(),
                    spec.keys.len(),
                    spec.files.len()
                );
            }
            Err(e) => {
                let _ = writeln!(errors, "{e}\n");
            }
        }
    }
    if errors.is_empty() {
        Ok(ok.trim_end().to_string())
    } else {
        // With errors, everything goes to standard error: the good files first.
        Err(format!("{ok}{}", errors.trim_end()))
    }
}

/// A RON (serde) error as `file:line:col: what`.
pub fn ron_error(path: &Path, e: &ron::error::SpannedError) -> String {
    format!(
        "{}:{}:{}: {}",
        path.display(),
        e.span.start.line,
        e.span.start.col,
        e.code
    )
}

/// `mocaman nodes`: the reference.
pub fn nodes() -> String {
    mocaman_behaviours::reference()
}

/// `mocaman export FILE --to dot|btcpp`.
pub fn export(file: &Path, to: &str, include_dirs: &[PathBuf]) -> Result<String, String> {
    let spec = load(file, include_dirs)?;
    match to {
        "dot" => Ok(mocaman_tree::export::to_dot(&spec)),
        "btcpp" => mocaman_tree::export::to_btcpp_xml(&spec).map_err(|e| e.to_string()),
        other => Err(format!("unknown export format `{other}` (dot or btcpp)")),
    }
}

#[derive(Deserialize, Clone, Copy)]
enum S {
    Running,
    Success,
    Failure,
}

impl From<S> for ScriptStatus {
    fn from(s: S) -> Self {
        match s {
            S::Running => ScriptStatus::Running,
            S::Success => ScriptStatus::Success,
            S::Failure => ScriptStatus::Failure,
        }
    }
}

fn default_period() -> f64 {
    0.1
}

/// A script for `mocaman tick`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Script")]
struct ScriptFile {
    /// Tick period (s).
    #[serde(default = "default_period")]
    period_s: f64,
    /// Ticks to run.
    ticks: u32,
    /// Stop at the first tick where the root completes.
    #[serde(default)]
    until_complete: bool,
    /// Statuses per leaf name.
    #[serde(default)]
    leaves: BTreeMap<String, Vec<S>>,
    /// Statuses of the leaves not listed.
    #[serde(default)]
    default: Option<Vec<S>>,
}

/// `mocaman tick FILE --script S`: the tick-by-tick trace (text or JSON).
pub fn tick(
    file: &Path,
    script: &Path,
    json: bool,
    include_dirs: &[PathBuf],
) -> Result<String, String> {
    let spec = load(file, include_dirs)?;
    let text = mocaman_tree::source::read_text(script, mocaman_tree::ron_reader::MAX_BYTES)
        .map_err(|e| format!("cannot read `{}`: {e}", script.display()))?;
    let sf: ScriptFile = ron::from_str(&text).map_err(|e| ron_error(script, &e))?;
    if !(sf.period_s.is_finite() && sf.period_s > 0.0 && sf.period_s <= 3600.0) {
        return Err(format!(
            "{}: `period_s` must be in (0, 3600] s",
            script.display()
        ));
    }
    if sf.ticks > 1_000_000 {
        return Err(format!("{}: `ticks` is at most 1000000", script.display()));
    }
    let scripts: BTreeMap<String, Vec<ScriptStatus>> = sf
        .leaves
        .into_iter()
        .map(|(k, v)| (k, v.into_iter().map(Into::into).collect()))
        .collect();
    let default: Option<Vec<ScriptStatus>> =
        sf.default.map(|d| d.into_iter().map(Into::into).collect());
    let mut leaves = stand_ins(&spec, &scripts, default.as_deref()).map_err(|es| es.join("\n"))?;
    let mut state = TreeState::new(&spec);
    let mut bb = spec.blackboard();
    let mut cx = Ctx {
        snapshot: Snapshot::at_rest(Se3::identity(), 300.0),
        goal: TaskGoal::initial(Se3::identity()),
    };
    for k in spec
        .keys
        .iter()
        .enumerate()
        .filter(|(_, k)| k.external.is_some())
    {
        // Scripted runs have no world: external keys read as the zero value, always available.
        bb.set(
            mocaman_tree::KeyId(k.0 as u16),
            mocaman_tree::Value::zero(k.1.ty),
        );
    }
    let period_ns = (sf.period_s * 1e9).round() as u64;
    let name = |e: &Event| -> String {
        let n = match e {
            Event::Tick { node, .. }
            | Event::Halt { node }
            | Event::HaltPending { node }
            | Event::HaltDone { node }
            | Event::HaltOverrun { node } => *node,
        };
        spec.node(n).name.clone()
    };
    let mut out = String::new();
    let mut json_ticks = Vec::new();
    if !json {
        let _ = writeln!(
            out,
            "tree `{}`: {} ticks every {} s (leaves scripted)",
            spec.name, sf.ticks, sf.period_s
        );
    }
    for k in 0..sf.ticks {
        let now = k as u64 * period_ns;
        let mut events: Vec<Event> = Vec::new();
        let r = {
            let mut d = Driver::new(&mut leaves, &mut cx);
            state.tick(&spec, &mut bb, &mut d, now, &mut events)
        };
        let reason = r
            .reason
            .map(|r| format!("{}: {}", spec.node(r.node).name, r.text));
        if json {
            let ev: Vec<serde_json::Value> = events
                .iter()
                .map(|e| match e {
                    Event::Tick { status, .. } => {
                        serde_json::json!(["tick", name(e), status.name()])
                    }
                    Event::Halt { .. } => serde_json::json!(["halt", name(e)]),
                    Event::HaltPending { .. } => serde_json::json!(["halt_pending", name(e)]),
                    Event::HaltDone { .. } => serde_json::json!(["halt_done", name(e)]),
                    Event::HaltOverrun { .. } => serde_json::json!(["halt_overrun", name(e)]),
                })
                .collect();
            json_ticks.push(serde_json::json!({"tick": k + 1, "t_s": now as f64 * 1e-9, "status": r.status.name(), "reason": reason, "halting": r.halting, "events": ev}));
        } else {
            let mut parts = Vec::new();
            for e in &events {
                match e {
                    Event::Tick { node, status }
                        if matches!(spec.node(*node).kind, mocaman_tree::Kind::Leaf(_)) =>
                    {
                        parts.push(format!("{} {}", name(e), status.name()))
                    }
                    Event::Tick { .. } => {}
                    Event::Halt { .. } => parts.push(format!("{} halted", name(e))),
                    Event::HaltPending { .. } => parts.push(format!("{} halt pending", name(e))),
                    Event::HaltDone { .. } => parts.push(format!("{} halt done", name(e))),
                    Event::HaltOverrun { .. } => parts.push(format!("{} HALT OVERRUN", name(e))),
                }
            }
            let why = reason
                .as_ref()
                .map(|r| format!("  ({r})"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "{:>5}  t={:>8.3} s  {:<8}{}  | {}",
                k + 1,
                now as f64 * 1e-9,
                r.status.name(),
                why,
                parts.join(", ")
            );
        }
        if sf.until_complete && matches!(r.status, Status::Success | Status::Failure) && !r.halting
        {
            break;
        }
    }
    if json {
        return serde_json::to_string_pretty(
            &serde_json::json!({"tree": spec.name, "ticks": json_ticks}),
        )
        .map_err(|e| e.to_string());
    }
    Ok(out.trim_end().to_string())
}
