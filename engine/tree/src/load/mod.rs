//! Loading a task file: parse (positions kept), resolve every name, type-check every value, inline
//! subtrees, and check the blackboard's data flow. Every error is collected, not only the first.
//!
//! This file holds the entry points, the loader's state and the diagnostics' helpers; the
//! loader's work is split by concern: `files.rs` (files and includes), `keys.rs` (keys and data
//! flow), `nodes.rs` (node names and the control nodes), `decorators.rs` (decorators, guards,
//! subtrees), `leaves.rs` (leaves and their parameters' values).

use crate::blackboard::KeyId;
use crate::manifest::Catalogue;
use crate::spec::{KeySpec, LeafSpec, NodeId, NodeSpec, TreeSpec};
use mocaman_input::diag::Diagnostic;
use mocaman_input::ron_reader::{self, Field, Pos, Spanned, Val};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

mod decorators;
mod files;
mod keys;
mod leaves;
mod nodes;

/// Deepest chain of subtree includes (files including files).
pub const MAX_INCLUDE_DEPTH: usize = 32;
/// Most nodes in one tree (node ids are 16-bit). Counted while subtrees are expanded: a subtree
/// included many times, directly or through others, stops the load at the limit, not after.
pub const MAX_NODES: usize = 60_000;
/// Deepest nesting of nodes in the expanded tree (across subtrees), so that the loader, the tick
/// and the checks, which recurse, stay far from the stack's end.
pub const MAX_TREE_DEPTH: usize = 256;
/// Most blackboard keys in one tree (key ids are 16-bit; each include has its own private keys).
pub const MAX_KEYS: usize = 60_000;
/// Most distinct files in one tree.
pub const MAX_FILES: usize = 256;
/// Most bytes of all the files of one tree together (each file: [`ron_reader::MAX_BYTES`]).
pub const MAX_TOTAL_BYTES: usize = 8 << 20;

/// The control-flow node names (composites, decorators, `Subtree`).
pub const CONTROL_NODES: &[&str] = &[
    "Sequence",
    "Fallback",
    "Parallel",
    "Inverter",
    "ForceSuccess",
    "ForceFailure",
    "Retry",
    "Repeat",
    "Timeout",
    "Delay",
    "RunOnce",
    "Guard",
    "Subtree",
];

/// Names other frameworks use, and what to write here instead.
const SYNONYMS: &[(&str, &str)] = &[
    ("Selector", "Fallback(memory: ..., children: [...])"),
    (
        "ReactiveSequence",
        "Sequence(memory: false, children: [...])",
    ),
    (
        "SequenceWithMemory",
        "Sequence(memory: true, children: [...])",
    ),
    (
        "ReactiveFallback",
        "Fallback(memory: false, children: [...])",
    ),
    ("RetryUntilSuccessful", "Retry(attempts: n, child: ...)"),
    ("EternalGuard", "Guard(condition: ..., child: ...)"),
    ("OneShot", "RunOnce(child: ...)"),
    ("SuccessIsFailure", "ForceFailure(child: ...)"),
    ("FailureIsSuccess", "ForceSuccess(child: ...)"),
    ("Succeeder", "ForceSuccess(child: ...)"),
    ("SubTree", "Subtree(file: \"...\")"),
    ("Include", "Subtree(file: \"...\")"),
];

/// How a task file is loaded.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Folders, besides the top-level task's own folder, from which subtrees may be included.
    /// A subtree file must be inside one of them (after symbolic links are resolved).
    pub include_dirs: Vec<PathBuf>,
}

/// Load and check the task file at `path`. Subtrees may come from its folder and below.
pub fn load_file(path: &Path, cat: &dyn Catalogue) -> Result<TreeSpec, Vec<Diagnostic>> {
    load_file_with(path, cat, &LoadOptions::default())
}

/// Load and check the task file at `path`, with subtrees also from `opts.include_dirs`.
pub fn load_file_with(
    path: &Path,
    cat: &dyn Catalogue,
    opts: &LoadOptions,
) -> Result<TreeSpec, Vec<Diagnostic>> {
    let mut roots: Vec<PathBuf> = Vec::new();
    if let Some(dir) = std::fs::canonicalize(path)
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
    {
        roots.push(dir);
    }
    let mut l = Loader::new(cat, roots);
    for d in &opts.include_dirs {
        match std::fs::canonicalize(d) {
            Ok(c) if c.is_dir() => l.roots.push(c),
            Ok(_) => l.diags.push(Diagnostic::without_source(
                &d.display().to_string(),
                "`--include-dir`: not a directory",
            )),
            Err(e) => l.diags.push(Diagnostic::without_source(
                &d.display().to_string(),
                format!("`--include-dir`: {e}"),
            )),
        }
    }
    let root = l.include(path, None, None);
    l.finish(root)
}

/// Load and check a task given as text (`display` names it in messages; subtrees are found
/// relative to `dir`, and only there and below).
pub fn load_str(
    display: &str,
    src: &str,
    dir: &Path,
    cat: &dyn Catalogue,
) -> Result<TreeSpec, Vec<Diagnostic>> {
    let roots = std::fs::canonicalize(dir).into_iter().collect();
    let mut l = Loader::new(cat, roots);
    // A byte-order mark is skipped by the reader (positions count from the character after it).
    let file = l.add_source(
        PathBuf::from(display),
        display.to_string(),
        src.to_string(),
        true,
    );
    let root = l.tree_from_source(file, dir.to_path_buf(), None);
    l.finish(root)
}

/// One distinct file of the tree, read and parsed once however often it is included.
struct SourceFile {
    display: String,
    src: String,
    /// Its lines may be quoted in diagnostics (a task file, or text the caller gave).
    quote: bool,
    parsed: Option<Rc<Spanned>>,
}

/// A value given for a subtree parameter (or its default), with the file it was written in.
#[derive(Clone)]
struct ParamBinding {
    value: Spanned,
    file: u16,
}

/// Names visible while reading one file.
struct Scope {
    file: u16,
    dir: PathBuf,
    /// Which include this is (0: the top-level file).
    instance: usize,
    params: HashMap<String, ParamBinding>,
    keys: HashMap<String, KeyId>,
}

/// Where a node being built stands, what every node builder takes: the scope of its file, its
/// parent, where it was written and its name.
struct At<'s> {
    scope: &'s Scope,
    parent: Option<NodeId>,
    origin: crate::spec::Origin,
    name: String,
}

impl<'s> At<'s> {
    /// (scope, parent, origin, name).
    fn parts(self) -> (&'s Scope, Option<NodeId>, crate::spec::Origin, String) {
        (self.scope, self.parent, self.origin, self.name)
    }
}

/// What an include passes to the included file.
struct IncludeArgs {
    params: Vec<(String, ParamBinding, Pos)>,
    remap: Vec<(String, KeyId, Pos)>,
    at: (u16, Pos),
    instance: usize,
}

struct Loader<'c> {
    cat: &'c dyn Catalogue,
    diags: Vec<Diagnostic>,
    files: Vec<SourceFile>,
    paths: Vec<PathBuf>,
    /// File index by canonical path.
    by_path: HashMap<PathBuf, u16>,
    /// Folders subtrees may come from (canonical).
    roots: Vec<PathBuf>,
    total_bytes: usize,
    stack: Vec<PathBuf>,
    nodes: Vec<NodeSpec>,
    leaves: Vec<LeafSpec>,
    keys: Vec<KeySpec>,
    tree_name: Option<String>,
    properties: Option<crate::spec::PropertiesSource>,
    instances: usize,
    /// Nodes met so far while expanding, whether or not they loaded.
    visited: usize,
    /// Current nesting of nodes (across subtrees).
    depth: usize,
    /// A limit was hit: expansion stops everywhere.
    stopped: bool,
    /// Explicit leaf names per include instance, and where each was first given.
    leaf_names: HashMap<(usize, String), (u16, Pos)>,
}

impl<'c> Loader<'c> {
    fn new(cat: &'c dyn Catalogue, roots: Vec<PathBuf>) -> Self {
        Self {
            cat,
            diags: Vec::new(),
            files: Vec::new(),
            paths: Vec::new(),
            by_path: HashMap::new(),
            roots,
            total_bytes: 0,
            stack: Vec::new(),
            nodes: Vec::new(),
            leaves: Vec::new(),
            keys: Vec::new(),
            tree_name: None,
            properties: None,
            instances: 0,
            visited: 0,
            depth: 0,
            stopped: false,
            leaf_names: HashMap::new(),
        }
    }

    fn diag(&self, file: u16, pos: Pos, msg: impl Into<String>) -> Diagnostic {
        let f = &self.files[file as usize];
        if f.quote {
            Diagnostic::new(&f.display, &f.src, pos, msg)
        } else {
            Diagnostic::new(&f.display, "", pos, msg)
        }
    }

    fn error(&mut self, file: u16, pos: Pos, msg: impl Into<String>) {
        let d = self.diag(file, pos, msg);
        self.diags.push(d);
    }

    fn error_help(&mut self, file: u16, pos: Pos, msg: impl Into<String>, help: Option<String>) {
        let mut d = self.diag(file, pos, msg);
        d.help = help;
        self.diags.push(d);
    }

    /// "`what` given twice", at `pos` in `file`, with the first place (`first` in `first_file`).
    fn twice(&mut self, file: u16, pos: Pos, what: String, first: (u16, Pos)) -> Diagnostic {
        let note = format!("first given at {}", self.place(first.0, first.1));
        self.diag(file, pos, format!("{what} given twice"))
            .note(note)
    }

    /// `file:line:col` of a place, for notes.
    fn place(&self, file: u16, pos: Pos) -> String {
        format!(
            "{}:{}:{}",
            self.files[file as usize].display, pos.line, pos.col
        )
    }

    fn finish(mut self, root: Option<NodeId>) -> Result<TreeSpec, Vec<Diagnostic>> {
        // The data-flow and guard checks also run on a tree with other errors (over the nodes that
        // loaded), so that one run reports everything.
        self.check_data_flow();
        self.check_guards();
        if !self.diags.is_empty() || root.is_none() {
            self.diags.sort_by(|a, b| {
                (&a.file, a.pos.line, a.pos.col, &a.message)
                    .cmp(&(&b.file, b.pos.line, b.pos.col, &b.message))
            });
            // A subtree included twice reports its errors once.
            self.diags.dedup();
            return Err(self.diags);
        }
        Ok(TreeSpec {
            name: self.tree_name.unwrap_or_default(),
            nodes: self.nodes,
            leaves: self.leaves,
            keys: self.keys,
            files: self.paths,
            properties: self.properties,
        })
    }

    fn add_source(&mut self, path: PathBuf, display: String, src: String, quote: bool) -> u16 {
        let parsed = ron_reader::parse(&src);
        self.files.push(SourceFile {
            display,
            src,
            quote,
            parsed: None,
        });
        self.paths.push(path);
        let file = (self.files.len() - 1) as u16;
        match parsed {
            Ok(v) => self.files[file as usize].parsed = Some(Rc::new(v)),
            Err(e) => self.error(file, e.pos, format!("syntax: {}", e.message)),
        }
        file
    }
}

/// Tracks which fields of a struct were used, to report the rest.
struct Fields<'a> {
    list: &'a [Field],
    used: Vec<bool>,
}

impl<'a> Fields<'a> {
    fn new(list: &'a [Field]) -> Self {
        Self {
            list,
            used: vec![false; list.len()],
        }
    }
    fn take(&mut self, name: &str) -> Option<&'a Spanned> {
        let i = self.list.iter().position(|f| f.name == name)?;
        self.used[i] = true;
        Some(&self.list[i].value)
    }
    fn unused(&self) -> Vec<(String, Pos)> {
        self.list
            .iter()
            .zip(&self.used)
            .filter(|(_, u)| !**u)
            .map(|(f, _)| (f.name.clone(), f.pos))
            .collect()
    }
}

fn fields_pos(f: &Fields, name: &str) -> Option<Pos> {
    f.list.iter().find(|x| x.name == name).map(|x| x.value.pos)
}

fn param_type_ok(ty: &str, v: &Val) -> bool {
    matches!(
        (ty, v),
        ("Float", Val::Float(_) | Val::Int(_))
            | ("Int", Val::Int(_))
            | ("Bool", Val::Bool(_))
            | ("Name", Val::Ident(_))
    )
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn file_stem(p: &Path) -> String {
    p.file_stem()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A number as written in messages: no trailing zeros.
pub fn fmt_num(x: f64) -> String {
    let r = (x * 1e9).round() / 1e9;
    let s = format!("{}", if r.is_finite() { r } else { x });
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// Unit quaternion `[w, x, y, z]` of `Rz(yaw) Ry(pitch) Rx(roll)` (URDF convention).
pub fn quat_from_rpy(rpy: [f64; 3]) -> [f64; 4] {
    let (sr, cr) = (rpy[0] * 0.5).sin_cos();
    let (sp, cp) = (rpy[1] * 0.5).sin_cos();
    let (sy, cy) = (rpy[2] * 0.5).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}
