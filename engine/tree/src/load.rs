//! Loading a task file: parse (positions kept), resolve every name, type-check every value, inline
//! subtrees, and check the blackboard's data flow. Every error is collected, not only the first.

use crate::blackboard::{BbType, KeyId, PoseValue, Value};
use crate::manifest::{Catalogue, Default as PDefault, Direction, Manifest, ParamType};
use crate::spec::{
    KeySpec, Kind, LeafSpec, NodeId, NodeSpec, Origin, ParallelPolicy, ParamValue, RunOncePolicy,
    ScriptStatus, TreeSpec,
};
use mocaman_input::diag::{Diagnostic, did_you_mean, unit_mismatch};
use mocaman_input::ron_reader::{self, Field, Pos, Spanned, Val};
use mocaman_input::source::{self, ReadError};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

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

    /// Read and load a file (the main file, or a subtree from `args.at`).
    fn include(
        &mut self,
        path: &Path,
        args: Option<IncludeArgs>,
        includer_dir: Option<&Path>,
    ) -> Option<NodeId> {
        if self.stopped {
            return None;
        }
        let full = match includer_dir {
            Some(d) => d.join(path),
            None => path.to_path_buf(),
        };
        let display = full.display().to_string();
        let canonical = match std::fs::canonicalize(&full) {
            Ok(c) => c,
            Err(e) => {
                self.error_at_include(&args, &display, format!("cannot read `{display}`: {e}"));
                return None;
            }
        };
        if let Some(a) = &args {
            if full.extension().is_none_or(|x| x != "ron") {
                self.error_help(
                    a.at.0,
                    a.at.1,
                    format!("`{display}` is not a task file: a subtree's file name ends in `.ron`"),
                    None,
                );
                return None;
            }
            if !self.roots.iter().any(|r| canonical.starts_with(r)) {
                let folders: Vec<String> = self
                    .roots
                    .iter()
                    .map(|r| format!("`{}`", r.display()))
                    .collect();
                self.error_help(
                    a.at.0,
                    a.at.1,
                    format!(
                        "`{display}` is outside the task's folder: subtrees are included from {} and below",
                        if folders.is_empty() { "the task's folder".to_string() } else { folders.join(", ") }
                    ),
                    Some("move the subtree under the task's folder, or name its folder with `--include-dir`".into()),
                );
                return None;
            }
            if self.stack.contains(&canonical) {
                let mut chain: Vec<String> = self.stack.iter().map(|p| file_name(p)).collect();
                chain.push(file_name(&canonical));
                self.error_help(
                    a.at.0,
                    a.at.1,
                    format!("subtree include cycle: {}", chain.join(" -> ")),
                    Some("a subtree may not include itself, directly or through others".into()),
                );
                return None;
            }
            if self.stack.len() >= MAX_INCLUDE_DEPTH {
                self.error(
                    a.at.0,
                    a.at.1,
                    format!("subtrees nested deeper than {MAX_INCLUDE_DEPTH} files"),
                );
                return None;
            }
        }
        let file = match self.by_path.get(&canonical) {
            Some(f) => *f,
            None => {
                let f = self.read_source(&full, &display, &args)?;
                self.by_path.insert(canonical.clone(), f);
                f
            }
        };
        if !self.files[file as usize].quote {
            // Read, but not a task file: say so without quoting it.
            let msg = format!("`{display}` is not a task file: it does not begin with `Tree(`");
            self.error_at_include(&args, &display, msg);
            return None;
        }
        let dir = full.parent().map(Path::to_path_buf).unwrap_or_default();
        self.stack.push(canonical);
        let r = self.tree_from_source(file, dir, args);
        self.stack.pop();
        r
    }

    /// Read a file not read before, within the limits; its index in `files`.
    fn read_source(
        &mut self,
        full: &Path,
        display: &str,
        args: &Option<IncludeArgs>,
    ) -> Option<u16> {
        if self.files.len() >= MAX_FILES {
            self.stopped = true;
            let msg = format!("the tree is made of more than {MAX_FILES} files");
            self.error_at_include(args, display, msg);
            return None;
        }
        let left = MAX_TOTAL_BYTES.saturating_sub(self.total_bytes);
        let limit = left.min(ron_reader::MAX_BYTES);
        let bytes = match source::read_bytes(full, limit) {
            Ok(b) => b,
            Err(ReadError::TooLarge { .. }) if limit < ron_reader::MAX_BYTES => {
                self.stopped = true;
                let msg = format!(
                    "the tree's files together are larger than {} kB (at `{display}`)",
                    MAX_TOTAL_BYTES / 1024
                );
                self.error_at_include(args, display, msg);
                return None;
            }
            Err(ReadError::TooLarge { .. }) => {
                let msg = format!(
                    "`{display}` is larger than {} kB: task files are a few kB (split it into subtrees)",
                    ron_reader::MAX_BYTES / 1024
                );
                self.error_at_include(args, display, msg);
                return None;
            }
            Err(e) => {
                let msg = format!("cannot read `{display}`: {e}");
                self.error_at_include(args, display, msg);
                return None;
            }
        };
        self.total_bytes += bytes.len();
        let src = match source::text(bytes) {
            Ok(s) => s,
            Err(e) => {
                let pos = match e {
                    ReadError::NotUtf8 { line, col, .. } => Pos {
                        line,
                        col,
                        offset: 0,
                    },
                    _ => Pos::default(),
                };
                let d = Diagnostic::new(display, "", pos, format!("`{display}`: {e}"));
                match args {
                    Some(a) => {
                        let d2 =
                            self.diag(a.at.0, a.at.1, format!("cannot include `{display}`: {e}"));
                        self.diags.push(d2);
                    }
                    None => self.diags.push(d),
                }
                return None;
            }
        };
        let quote = ron_reader::begins_with_ident(&src, "Tree");
        if !quote {
            // Not parsed: nothing of it is quoted or interpreted.
            self.files.push(SourceFile {
                display: display.to_string(),
                src: String::new(),
                quote: false,
                parsed: None,
            });
            self.paths.push(full.to_path_buf());
            return Some((self.files.len() - 1) as u16);
        }
        Some(self.add_source(full.to_path_buf(), display.to_string(), src, true))
    }

    fn error_at_include(&mut self, args: &Option<IncludeArgs>, display: &str, msg: String) {
        match args {
            Some(a) => self.error(a.at.0, a.at.1, msg),
            None => self.diags.push(Diagnostic::new(
                display,
                "",
                Pos {
                    line: 1,
                    col: 1,
                    offset: 0,
                },
                msg,
            )),
        }
    }

    fn tree_from_source(
        &mut self,
        file: u16,
        dir: PathBuf,
        args: Option<IncludeArgs>,
    ) -> Option<NodeId> {
        let v = self.files[file as usize].parsed.clone()?;
        let Val::Struct(ref top, ref fields) = v.value else {
            self.error_help(
                file,
                v.pos,
                format!("a task file is one `Tree(...)`, found {}", v.value.kind()),
                Some("write `Tree(name: \"...\", blackboard: {...}, root: Sequence(...))`".into()),
            );
            return None;
        };
        if top != "Tree" {
            self.error_help(
                file,
                v.pos,
                format!("a task file is one `Tree(...)`, found `{top}(...)`"),
                Some("wrap the root node: `Tree(name: \"...\", root: ...)`".into()),
            );
            return None;
        }
        let mut f = Fields::new(fields);
        let name = match f.take("name") {
            Some(s) => match &s.value {
                Val::Str(n) => n.clone(),
                other => {
                    self.error(
                        file,
                        s.pos,
                        format!("`name` takes a string, found {}", other.kind()),
                    );
                    String::new()
                }
            },
            None => file_stem(&self.paths[file as usize]),
        };
        if let Some(d) = f.take("doc")
            && !matches!(d.value, Val::Str(_))
        {
            self.error(file, d.pos, "`doc` takes a string");
        }
        let instance = args.as_ref().map(|a| a.instance).unwrap_or(0);
        let mut scope = Scope {
            file,
            dir,
            instance,
            params: HashMap::new(),
            keys: HashMap::new(),
        };
        // Parameters declared by this file, and the values given by the includer.
        let declared = f.take("params");
        self.bind_params(&mut scope, declared, args.as_ref());
        let bb = f.take("blackboard");
        self.declare_keys(&mut scope, bb, args.as_ref(), &name, instance);
        let root = f.take("root");
        for (fname, pos) in f.unused() {
            let help = did_you_mean(&fname, ["name", "doc", "params", "blackboard", "root"]);
            self.error_help(file, pos, format!("`Tree` has no field `{fname}`"), help);
        }
        if self.tree_name.is_none() {
            self.tree_name = Some(name);
        }
        match root {
            Some(r) => self.node(r, &scope, None),
            None => {
                self.error_help(
                    file,
                    v.pos,
                    "`Tree` needs a `root` node",
                    Some("add `root: Sequence(memory: true, children: [...])`".into()),
                );
                None
            }
        }
    }

    fn bind_params(
        &mut self,
        scope: &mut Scope,
        declared: Option<&Spanned>,
        args: Option<&IncludeArgs>,
    ) {
        let file = scope.file;
        let mut decls: Vec<(String, Pos, Option<Spanned>, &'static str)> = Vec::new();
        if let Some(d) = declared {
            match &d.value {
                Val::Map(entries) => {
                    for (k, v) in entries {
                        let Val::Str(key) = &k.value else {
                            self.error(
                                file,
                                k.pos,
                                "parameter names are strings: `\"speed_m_per_s\": Float(0.25)`",
                            );
                            continue;
                        };
                        let (ty, default) = match &v.value {
                            Val::Ident(t) => (t.as_str(), None),
                            Val::NamedTuple(t, items) if items.len() == 1 => {
                                (t.as_str(), Some(items[0].clone()))
                            }
                            _ => {
                                self.error(file, v.pos, "declare a parameter as `Float`, `Int`, `Bool` or `Name`, with an optional default: `Float(0.25)`");
                                continue;
                            }
                        };
                        let ty: &'static str = match ty {
                            "Float" => "Float",
                            "Int" => "Int",
                            "Bool" => "Bool",
                            "Name" => "Name",
                            other => {
                                let help = did_you_mean(other, ["Float", "Int", "Bool", "Name"]);
                                self.error_help(
                                    file,
                                    v.pos,
                                    format!("unknown parameter type `{other}`"),
                                    help,
                                );
                                continue;
                            }
                        };
                        if let Some(dv) = &default
                            && !param_type_ok(ty, &dv.value)
                        {
                            self.error(
                                file,
                                dv.pos,
                                format!(
                                    "the default of `{key}` must be a {ty}, found {}",
                                    dv.value.kind()
                                ),
                            );
                        }
                        if let Some(first) = decls.iter().find(|d| &d.0 == key) {
                            let d = self.twice(
                                file,
                                k.pos,
                                format!("parameter `{key}`"),
                                (file, first.1),
                            );
                            self.diags.push(d);
                            continue;
                        }
                        decls.push((key.clone(), k.pos, default, ty));
                    }
                }
                other => self.error(
                    file,
                    d.pos,
                    format!("`params` takes a map, found {}", other.kind()),
                ),
            }
        }
        let given: &[(String, ParamBinding, Pos)] =
            args.map(|a| a.params.as_slice()).unwrap_or(&[]);
        for (gname, gval, gpos) in given {
            match decls.iter().find(|d| &d.0 == gname) {
                None => {
                    let help = did_you_mean(gname, decls.iter().map(|d| d.0.as_str()));
                    let at = args.map(|a| a.at.0).unwrap_or(file);
                    self.error_help(
                        at,
                        *gpos,
                        format!("the subtree declares no parameter `{gname}`"),
                        help,
                    );
                }
                Some(d) => {
                    if !param_type_ok(d.3, &gval.value.value) {
                        self.error(
                            gval.file,
                            gval.value.pos,
                            format!(
                                "parameter `{gname}` is a {}, found {}",
                                d.3,
                                gval.value.value.kind()
                            ),
                        );
                    }
                }
            }
        }
        for (name, pos, default, _) in decls {
            if let Some((_, b, _)) = given.iter().find(|g| g.0 == name) {
                scope.params.insert(name, b.clone());
            } else if let Some(dv) = default {
                scope.params.insert(name, ParamBinding { value: dv, file });
            } else if let Some(a) = args {
                self.error(
                    a.at.0,
                    a.at.1,
                    format!("the subtree's parameter `{name}` has no default and is not given"),
                );
            } else {
                self.error(
                    file,
                    pos,
                    format!("parameter `{name}` of the top-level tree needs a default"),
                );
            }
        }
    }

    fn declare_keys(
        &mut self,
        scope: &mut Scope,
        bb: Option<&Spanned>,
        args: Option<&IncludeArgs>,
        tree: &str,
        instance: usize,
    ) {
        let file = scope.file;
        let mut declared: Vec<(String, Pos, BbType)> = Vec::new();
        if let Some(b) = bb {
            let Val::Map(entries) = &b.value else {
                self.error(
                    file,
                    b.pos,
                    format!(
                        "`blackboard` takes a map of key declarations, found {}",
                        b.value.kind()
                    ),
                );
                return;
            };
            for (k, v) in entries {
                let Val::Str(key) = &k.value else {
                    self.error(file, k.pos, "blackboard keys are strings: `\"human_wrist\": Pose(external: \"human_wrist\")`");
                    continue;
                };
                if let Some(first) = declared.iter().find(|d| &d.0 == key) {
                    let d = self.twice(
                        file,
                        k.pos,
                        format!("blackboard key `{key}`"),
                        (file, first.1),
                    );
                    self.diags.push(d);
                    continue;
                }
                let Some((ty, init, external)) = self.key_decl(file, v) else {
                    continue;
                };
                declared.push((key.clone(), k.pos, ty));
                let remapped = args.and_then(|a| a.remap.iter().find(|r| &r.0 == key));
                let id = match remapped {
                    Some((_, outer, rpos)) => {
                        let o = &self.keys[outer.0 as usize];
                        if o.ty != ty {
                            let (oname, oty) = (o.name.clone(), o.ty);
                            let at = args.map(|a| a.at.0).unwrap_or(file);
                            self.error(at, *rpos, format!("remap `{key}` -> `{oname}`: the subtree's key is a {}, the outer key a {}", ty.name(), oty.name()));
                        }
                        *outer
                    }
                    None if self.keys.len() >= MAX_KEYS => {
                        if !self.stopped {
                            self.stopped = true;
                            self.error(
                                file,
                                k.pos,
                                format!("the tree has more than {MAX_KEYS} blackboard keys (each include of a subtree has its own)"),
                            );
                        }
                        continue;
                    }
                    None => {
                        let name = if instance == 0 {
                            key.clone()
                        } else {
                            format!("{tree}#{instance}/{key}")
                        };
                        self.keys.push(KeySpec {
                            name,
                            ty,
                            init,
                            external,
                            origin: Origin { file, pos: k.pos },
                        });
                        KeyId((self.keys.len() - 1) as u16)
                    }
                };
                scope.keys.insert(key.clone(), id);
            }
        }
        if let Some(a) = args {
            for (inner, _, rpos) in &a.remap {
                if !declared.iter().any(|d| &d.0 == inner) {
                    let help = did_you_mean(inner, declared.iter().map(|d| d.0.as_str()));
                    self.error_help(
                        a.at.0,
                        *rpos,
                        format!("remap of `{inner}`: the subtree declares no such blackboard key"),
                        help,
                    );
                }
            }
        }
    }

    fn key_decl(
        &mut self,
        file: u16,
        v: &Spanned,
    ) -> Option<(BbType, Option<Value>, Option<&'static str>)> {
        let (tname, fields): (&str, &[Field]) = match &v.value {
            Val::Ident(t) => (t, &[]),
            Val::Struct(t, f) => (t, f),
            other => {
                self.error(
                    file,
                    v.pos,
                    format!(
                        "a key declaration is a type (`Pose`, `Bool(init: false)`), found {}",
                        other.kind()
                    ),
                );
                return None;
            }
        };
        let Some(ty) = BbType::from_name(tname) else {
            let help = did_you_mean(tname, BbType::ALL.iter().map(|t| t.name()));
            self.error_help(
                file,
                v.pos,
                format!("unknown blackboard type `{tname}`"),
                help.or(Some("types: Bool, Int, Float, Vec3, Pose".into())),
            );
            return None;
        };
        let mut f = Fields::new(fields);
        let mut init = None;
        let mut external = None;
        if let Some(i) = f.take("init") {
            init = self.value_of_type(file, i, ty);
        }
        if let Some(e) = f.take("external") {
            match &e.value {
                Val::Str(src) => match self.cat.external_sources().iter().find(|s| s.0 == src) {
                    Some((name, sty, _)) if *sty == ty => external = Some(*name),
                    Some((name, sty, _)) => self.error(
                        file,
                        e.pos,
                        format!(
                            "external source `{name}` gives a {}, not a {}",
                            sty.name(),
                            ty.name()
                        ),
                    ),
                    None => {
                        let help =
                            did_you_mean(src, self.cat.external_sources().iter().map(|s| s.0));
                        self.error_help(
                            file,
                            e.pos,
                            format!("unknown external source `{src}`"),
                            help,
                        );
                    }
                },
                other => self.error(
                    file,
                    e.pos,
                    format!("`external` takes a string, found {}", other.kind()),
                ),
            }
        }
        if init.is_some() && external.is_some() {
            self.error(
                file,
                v.pos,
                "a key has either an `init` value or an `external` source, not both",
            );
        }
        if let Some(d) = f.take("doc")
            && !matches!(d.value, Val::Str(_))
        {
            self.error(file, d.pos, "`doc` takes a string");
        }
        for (n, p) in f.unused() {
            let help = did_you_mean(&n, ["init", "external", "doc"]);
            self.error_help(
                file,
                p,
                format!("a key declaration has no field `{n}`"),
                help,
            );
        }
        Some((ty, init, external))
    }

    fn value_of_type(&mut self, file: u16, v: &Spanned, ty: BbType) -> Option<Value> {
        let num = |x: &Val| match x {
            Val::Int(i) => Some(*i as f64),
            Val::Float(f) => Some(*f),
            _ => None,
        };
        let r = match (ty, &v.value) {
            (BbType::Bool, Val::Bool(b)) => Some(Value::Bool(*b)),
            (BbType::Int, Val::Int(i)) => Some(Value::Int(*i)),
            (BbType::Float, x) => num(x).map(Value::Float),
            (BbType::Vec3, Val::Tuple(items)) if items.len() == 3 => {
                let xs: Option<Vec<f64>> = items.iter().map(|i| num(&i.value)).collect();
                xs.map(|x| Value::Vec3([x[0], x[1], x[2]]))
            }
            (BbType::Pose, Val::Struct(n, fields)) if n == "Pose" => {
                return self.pose_value(file, v.pos, fields);
            }
            _ => None,
        };
        if r.is_none() {
            let expect = match ty {
                BbType::Bool => "`true` or `false`",
                BbType::Int => "an integer",
                BbType::Float => "a number",
                BbType::Vec3 => "`(x, y, z)`",
                BbType::Pose => "`Pose(xyz_m: (x, y, z), rpy_rad: (roll, pitch, yaw))`",
            };
            self.error(
                file,
                v.pos,
                format!(
                    "a {} value is {expect}, found {}",
                    ty.name(),
                    v.value.kind()
                ),
            );
        }
        r
    }

    fn pose_value(&mut self, file: u16, pos: Pos, fields: &[Field]) -> Option<Value> {
        let mut f = Fields::new(fields);
        let mut get3 = |l: &mut Self, name: &str| -> Option<[f64; 3]> {
            match f.take(name) {
                Some(Spanned {
                    value: Val::Tuple(items),
                    ..
                }) if items.len() == 3 => {
                    let mut out = [0.0; 3];
                    for (o, i) in out.iter_mut().zip(items) {
                        *o = match i.value {
                            Val::Int(x) => x as f64,
                            Val::Float(x) => x,
                            _ => {
                                l.error(file, i.pos, "expected a number");
                                return None;
                            }
                        };
                    }
                    Some(out)
                }
                Some(s) => {
                    l.error(file, s.pos, format!("`{name}` takes `(x, y, z)`"));
                    None
                }
                None => {
                    l.error(file, pos, format!("a Pose needs `{name}`"));
                    None
                }
            }
        };
        let xyz = get3(self, "xyz_m");
        let rpy = get3(self, "rpy_rad");
        for (n, p) in f.unused() {
            let help = unit_mismatch(&n, ["xyz_m", "rpy_rad"])
                .map(|(p, _)| format!("write `{p}` (SI units)"))
                .or_else(|| did_you_mean(&n, ["xyz_m", "rpy_rad"]));
            self.error_help(file, p, format!("a Pose has no field `{n}`"), help);
        }
        let (xyz, rpy) = (xyz?, rpy?);
        Some(Value::Pose(PoseValue {
            xyz_m: xyz,
            quat_wxyz: quat_from_rpy(rpy),
        }))
    }

    fn push_node(
        &mut self,
        kind: Kind,
        name: String,
        parent: Option<NodeId>,
        origin: Origin,
    ) -> Option<NodeId> {
        if self.nodes.len() >= MAX_NODES {
            // Not reached: `node` counts every node before it is pushed.
            self.stopped = true;
            return None;
        }
        self.nodes.push(NodeSpec {
            kind,
            name,
            children: Vec::new(),
            parent,
            origin,
        });
        Some(NodeId((self.nodes.len() - 1) as u16))
    }

    /// Resolve `Param("x")` to the value bound in this scope.
    fn resolve(&mut self, scope: &Scope, v: &Spanned) -> Option<(Spanned, u16)> {
        if let Val::NamedTuple(n, items) = &v.value
            && n == "Param"
        {
            {
                let Some(Spanned {
                    value: Val::Str(p), ..
                }) = items.first()
                else {
                    self.error(scope.file, v.pos, "write `Param(\"name\")`");
                    return None;
                };
                return match scope.params.get(p) {
                    Some(b) => Some((b.value.clone(), b.file)),
                    None => {
                        let help = did_you_mean(p, scope.params.keys().map(String::as_str));
                        self.error_help(
                            scope.file,
                            v.pos,
                            format!("no parameter `{p}` is declared in this tree's `params`"),
                            help,
                        );
                        None
                    }
                };
            }
        }
        Some((v.clone(), scope.file))
    }

    /// Load a node and its children. Every node met counts against [`MAX_NODES`] at once, so
    /// that an expansion that would exceed it stops there.
    fn node(&mut self, v: &Spanned, scope: &Scope, parent: Option<NodeId>) -> Option<NodeId> {
        if self.stopped {
            return None;
        }
        self.visited += 1;
        if self.visited > MAX_NODES {
            self.stopped = true;
            let d = self
                .diag(scope.file, v.pos, format!("the tree has more than {MAX_NODES} nodes (counted while its subtrees are expanded)"))
                .help("a subtree included several times, directly or through other subtrees, multiplies its nodes");
            self.diags.push(d);
            return None;
        }
        if self.depth >= MAX_TREE_DEPTH {
            self.error_help(
                scope.file,
                v.pos,
                format!(
                    "nodes nested deeper than {MAX_TREE_DEPTH} levels (counted across subtrees)"
                ),
                Some("flatten the tree: a sequence of sequences is one sequence".into()),
            );
            return None;
        }
        self.depth += 1;
        let r = self.node_inner(v, scope, parent);
        self.depth -= 1;
        r
    }

    fn node_inner(&mut self, v: &Spanned, scope: &Scope, parent: Option<NodeId>) -> Option<NodeId> {
        let file = scope.file;
        let (kind, fields): (&str, &[Field]) = match &v.value {
            Val::Struct(k, f) => (k, f),
            Val::Ident(k) => (k, &[]),
            Val::NamedTuple(k, items) if items.is_empty() => (k, &[]),
            Val::NamedTuple(k, _) => {
                self.error_help(
                    file,
                    v.pos,
                    format!("`{k}(...)` needs named fields"),
                    Some(format!("write `{k}(field: value, ...)`")),
                );
                return None;
            }
            other => {
                self.error(
                    file,
                    v.pos,
                    format!(
                        "expected a node (`Name(field: value, ...)`), found {}",
                        other.kind()
                    ),
                );
                return None;
            }
        };
        let mut f = Fields::new(fields);
        let given_name = match f.take("name") {
            Some(Spanned {
                value: Val::Str(s), ..
            }) => Some(s.clone()),
            Some(s) => {
                self.error(
                    file,
                    s.pos,
                    format!("`name` takes a string, found {}", s.value.kind()),
                );
                None
            }
            None => None,
        };
        let origin = Origin { file, pos: v.pos };
        if let Some(n) = &given_name
            && self.cat.manifest(kind).is_some()
        {
            let npos = fields_pos(&f, "name").unwrap_or(v.pos);
            match self.leaf_names.get(&(scope.instance, n.clone())) {
                Some((ffile, fpos)) => {
                    let first = (*ffile, *fpos);
                    let d = self
                        .twice(file, npos, format!("leaf name `{n}`"), first)
                        .help("scripts, traces and recordings name leaves: give each leaf its own `name:`");
                    self.diags.push(d);
                }
                None => {
                    self.leaf_names
                        .insert((scope.instance, n.clone()), (file, npos));
                }
            }
        }
        let display = given_name.unwrap_or_else(|| kind.to_string());
        let r = match kind {
            "Sequence" | "Fallback" => self.composite(kind, &mut f, scope, parent, origin, display),
            "Parallel" => self.parallel(&mut f, scope, parent, origin, display),
            "Inverter" | "ForceSuccess" | "ForceFailure" | "Retry" | "Repeat" | "Timeout"
            | "Delay" | "RunOnce" => self.decorator(kind, &mut f, scope, parent, origin, display),
            "Guard" => self.guard(&mut f, scope, parent, origin, display),
            "Subtree" => return self.subtree(&mut f, scope, parent, origin),
            _ => match self.cat.manifest(kind) {
                Some(m) => self.leaf(m, &mut f, scope, parent, origin, display),
                None => {
                    let help = match SYNONYMS.iter().find(|s| s.0 == kind) {
                        Some((_, instead)) => Some(format!("here that is `{instead}`")),
                        None => did_you_mean(
                            kind,
                            CONTROL_NODES
                                .iter()
                                .copied()
                                .chain(self.cat.manifests().iter().map(|m| m.name)),
                        )
                        .or(Some("`mocaman nodes` lists every node".into())),
                    };
                    self.error_help(file, v.pos, format!("unknown node `{kind}`"), help);
                    return None;
                }
            },
        };
        let allowed = self.allowed_fields(kind);
        for (n, p) in f.unused() {
            let mut help = did_you_mean(&n, allowed.iter().map(String::as_str));
            let names: Vec<&str> = allowed.iter().map(String::as_str).collect();
            if let Some((meant, factor)) = unit_mismatch(&n, names) {
                let val = fields
                    .iter()
                    .find(|x| x.name == n)
                    .and_then(|x| match x.value.value {
                        Val::Int(i) => Some(i as f64),
                        Val::Float(f) => Some(f),
                        _ => None,
                    });
                help = Some(match val {
                    Some(x) => format!(
                        "`{kind}` takes `{meant}` in SI units: write `{meant}: {}`",
                        fmt_num(x * factor)
                    ),
                    None => format!("`{kind}` takes `{meant}` in SI units"),
                });
            }
            if help.is_none() && (n == "children" || n == "child") {
                help = Some(if n == "children" {
                    format!("`{kind}` takes one `child`, not a list")
                } else {
                    format!("`{kind}` takes a list: `children: [...]`")
                });
            }
            self.error_help(file, p, format!("`{kind}` has no field `{n}`"), help);
        }
        r
    }

    fn allowed_fields(&self, kind: &str) -> Vec<String> {
        let v: &[&str] = match kind {
            "Sequence" | "Fallback" => &["name", "memory", "children"],
            "Parallel" => &["name", "policy", "synchronise", "children"],
            "Inverter" | "ForceSuccess" | "ForceFailure" => &["name", "child"],
            "Retry" => &["name", "attempts", "child"],
            "Repeat" => &["name", "times", "child"],
            "Timeout" => &["name", "timeout_s", "child"],
            "Delay" => &["name", "delay_s", "child"],
            "RunOnce" => &["name", "on", "child"],
            "Guard" => &["name", "condition", "child"],
            _ => {
                let mut out = vec!["name".to_string(), "untimed".to_string()];
                if let Some(m) = self.cat.manifest(kind) {
                    out.extend(m.params.iter().map(|p| p.name.to_string()));
                    out.extend(m.ports.iter().map(|p| p.name.to_string()));
                }
                return out;
            }
        };
        v.iter().map(|s| s.to_string()).collect()
    }

    fn required_bool(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        help: &str,
    ) -> Option<bool> {
        match f.take(field) {
            None => {
                self.error_help(
                    origin.file,
                    origin.pos,
                    format!("`{kind}` needs `{field}`"),
                    Some(help.to_string()),
                );
                None
            }
            Some(v) => {
                let (v, file) = self.resolve(scope, v)?;
                match v.value {
                    Val::Bool(b) => Some(b),
                    other => {
                        self.error(
                            file,
                            v.pos,
                            format!("`{field}` takes `true` or `false`, found {}", other.kind()),
                        );
                        None
                    }
                }
            }
        }
    }

    fn children(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        id: Option<NodeId>,
    ) -> Option<Vec<NodeId>> {
        let Some(c) = f.take("children") else {
            let help = if f.take("child").is_some() {
                format!("`{kind}` takes a list: `children: [...]`")
            } else {
                "add `children: [...]`".into()
            };
            self.error_help(
                origin.file,
                origin.pos,
                format!("`{kind}` needs `children`"),
                Some(help),
            );
            return None;
        };
        let Val::List(items) = &c.value else {
            self.error(
                origin.file,
                c.pos,
                format!("`children` takes a list `[...]`, found {}", c.value.kind()),
            );
            return None;
        };
        if items.is_empty() {
            self.error_help(
                origin.file,
                c.pos,
                format!("`{kind}` has no children"),
                Some("give it at least one child".into()),
            );
            return None;
        }
        let mut out = Vec::new();
        let mut ok = true;
        for it in items {
            if self.stopped {
                return None;
            }
            match self.node(it, scope, id) {
                Some(n) => out.push(n),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn composite(
        &mut self,
        kind: &str,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
        name: String,
    ) -> Option<NodeId> {
        let memory = self.required_bool(
            f,
            scope,
            origin,
            kind,
            "memory",
            "say whether it resumes at the running child (`memory: true`) or re-checks earlier children every tick (`memory: false`)",
        );
        let placeholder = if kind == "Sequence" {
            Kind::Sequence { memory: false }
        } else {
            Kind::Fallback { memory: false }
        };
        let id = self.push_node(placeholder, name, parent, origin);
        let children = self.children(f, scope, origin, kind, id);
        let (id, memory, children) = (id?, memory?, children?);
        let n = &mut self.nodes[id.0 as usize];
        n.kind = if kind == "Sequence" {
            Kind::Sequence { memory }
        } else {
            Kind::Fallback { memory }
        };
        n.children = children;
        Some(id)
    }

    fn parallel(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
        name: String,
    ) -> Option<NodeId> {
        let file = origin.file;
        let policy_v = f.take("policy").cloned();
        let sync_v = f.take("synchronise").cloned();
        let id = self.push_node(
            Kind::Parallel(ParallelPolicy::SuccessOnOne),
            name,
            parent,
            origin,
        );
        let children = self.children(f, scope, origin, "Parallel", id);
        let n = children.as_ref().map(|c| c.len()).unwrap_or(0);
        let sync = match &sync_v {
            None => None,
            Some(s) => match s.value {
                Val::Bool(b) => Some(b),
                ref other => {
                    self.error(
                        file,
                        s.pos,
                        format!(
                            "`synchronise` takes `true` or `false`, found {}",
                            other.kind()
                        ),
                    );
                    return None;
                }
            },
        };
        let policy = match &policy_v {
            None => {
                self.error_help(file, origin.pos, "`Parallel` needs `policy`", Some("`policy: SuccessOnAll`, `policy: SuccessOnOne` or `policy: Threshold(success: n, failure: m)`".into()));
                None
            }
            Some(p) => match &p.value {
                Val::Ident(s) if s == "SuccessOnAll" => Some(ParallelPolicy::SuccessOnAll {
                    synchronise: sync.unwrap_or(true),
                }),
                Val::Ident(s) if s == "SuccessOnOne" => {
                    if let Some(s) = &sync_v {
                        self.error(file, s.pos, "`synchronise` applies to `SuccessOnAll` only");
                    }
                    Some(ParallelPolicy::SuccessOnOne)
                }
                Val::Struct(s, tf) if s == "Threshold" => {
                    let mut tf = Fields::new(tf);
                    let mut get = |l: &mut Self, k: &str| match tf.take(k) {
                        Some(Spanned {
                            value: Val::Int(i),
                            pos,
                        }) => {
                            if *i < 1 || (n > 0 && *i as usize > n) {
                                l.error(
                                    file,
                                    *pos,
                                    format!("`{k}` must be in [1, {n}] (the number of children)"),
                                );
                                None
                            } else {
                                Some(*i as u16)
                            }
                        }
                        Some(o) => {
                            l.error(file, o.pos, format!("`{k}` takes an integer"));
                            None
                        }
                        None => {
                            l.error(file, p.pos, format!("`Threshold` needs `{k}`"));
                            None
                        }
                    };
                    let s = get(self, "success");
                    let fl = get(self, "failure");
                    for (u, up) in tf.unused() {
                        self.error(
                            file,
                            up,
                            format!(
                                "`Threshold` has no field `{u}` (it has `success` and `failure`)"
                            ),
                        );
                    }
                    if let Some(s) = &sync_v {
                        self.error(file, s.pos, "`synchronise` applies to `SuccessOnAll` only (a threshold parallel never re-ticks completed children)");
                    }
                    Some(ParallelPolicy::Threshold {
                        success: s?,
                        failure: fl?,
                    })
                }
                Val::Ident(s) | Val::Struct(s, _) | Val::NamedTuple(s, _) => {
                    let help = did_you_mean(s, ["SuccessOnAll", "SuccessOnOne", "Threshold"]);
                    self.error_help(file, p.pos, format!("unknown parallel policy `{s}`"), help);
                    None
                }
                other => {
                    self.error(
                        file,
                        p.pos,
                        format!("`policy` takes a policy name, found {}", other.kind()),
                    );
                    None
                }
            },
        };
        let (id, policy, children) = (id?, policy?, children?);
        let node = &mut self.nodes[id.0 as usize];
        node.kind = Kind::Parallel(policy);
        node.children = children;
        Some(id)
    }

    fn one_child(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        id: Option<NodeId>,
    ) -> Option<NodeId> {
        match f.take(field) {
            Some(c) => {
                if let Val::List(_) = c.value {
                    self.error_help(
                        origin.file,
                        c.pos,
                        format!("`{kind}` takes one `{field}`, found a list"),
                        Some("put the children under a `Sequence` or `Parallel`".into()),
                    );
                    return None;
                }
                self.node(c, scope, id)
            }
            None => {
                let help = if f.take("children").is_some() {
                    format!("`{kind}` takes one `{field}`, not `children`")
                } else {
                    format!("add `{field}: ...`")
                };
                self.error_help(
                    origin.file,
                    origin.pos,
                    format!("`{kind}` needs `{field}`"),
                    Some(help),
                );
                None
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn number_field(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        origin: Origin,
        kind: &str,
        field: &str,
        min: f64,
        max: f64,
        unit: &str,
    ) -> Option<f64> {
        let Some(v) = f.take(field) else {
            self.error_help(
                origin.file,
                origin.pos,
                format!("`{kind}` needs `{field}`"),
                Some(format!("a number in [{min}, {max}] {unit}")),
            );
            return None;
        };
        let (v, file) = self.resolve(scope, v)?;
        let x = match v.value {
            Val::Int(i) => i as f64,
            Val::Float(x) => x,
            other => {
                self.error(
                    file,
                    v.pos,
                    format!("`{field}` takes a number ({unit}), found {}", other.kind()),
                );
                return None;
            }
        };
        if !(min..=max).contains(&x) {
            self.error(
                file,
                v.pos,
                format!(
                    "`{field}` = {} is out of range [{min}, {max}] {unit}",
                    fmt_num(x)
                ),
            );
            return None;
        }
        Some(x)
    }

    fn decorator(
        &mut self,
        kind: &str,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
        name: String,
    ) -> Option<NodeId> {
        let k = match kind {
            "Inverter" => Some(Kind::Inverter),
            "ForceSuccess" => Some(Kind::ForceSuccess),
            "ForceFailure" => Some(Kind::ForceFailure),
            "Retry" => self
                .number_field(f, scope, origin, kind, "attempts", 1.0, 1e6, "attempts")
                .and_then(|a| {
                    if a.fract() != 0.0 {
                        self.error(origin.file, origin.pos, "`attempts` must be a whole number");
                        None
                    } else {
                        Some(Kind::Retry { attempts: a as u32 })
                    }
                }),
            "Repeat" => match f.take("times") {
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Forever" => Some(Kind::Repeat { times: None }),
                Some(v) => {
                    let v = v.clone();
                    match self.resolve(scope, &v) {
                        Some((
                            Spanned {
                                value: Val::Int(i), ..
                            },
                            _,
                        )) if (1..=1_000_000).contains(&i) => Some(Kind::Repeat {
                            times: Some(i as u32),
                        }),
                        Some((s, file)) => {
                            self.error(file, s.pos, format!("`times` takes an integer in [1, 1000000] or `Forever`, found {}", s.value.kind()));
                            None
                        }
                        None => None,
                    }
                }
                None => {
                    self.error_help(
                        origin.file,
                        origin.pos,
                        "`Repeat` needs `times`",
                        Some("`times: 3` or `times: Forever`".into()),
                    );
                    None
                }
            },
            "Timeout" => self
                .number_field(f, scope, origin, kind, "timeout_s", 1e-3, 1e6, "s")
                .map(|s| Kind::Timeout {
                    timeout_ns: (s * 1e9).round() as u64,
                }),
            "Delay" => self
                .number_field(f, scope, origin, kind, "delay_s", 0.0, 1e6, "s")
                .map(|s| Kind::Delay {
                    delay_ns: (s * 1e9).round() as u64,
                }),
            "RunOnce" => match f.take("on") {
                None => Some(Kind::RunOnce(RunOncePolicy::Completion)),
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Completion" => Some(Kind::RunOnce(RunOncePolicy::Completion)),
                Some(Spanned {
                    value: Val::Ident(s),
                    ..
                }) if s == "Success" => Some(Kind::RunOnce(RunOncePolicy::Success)),
                Some(v) => {
                    self.error(origin.file, v.pos, "`on` takes `Completion` or `Success`");
                    None
                }
            },
            _ => None,
        };
        let id = self.push_node(k.unwrap_or(Kind::Inverter), name, parent, origin);
        let child = self.one_child(f, scope, origin, kind, "child", id);
        let (id, k, child) = (id?, k?, child?);
        let n = &mut self.nodes[id.0 as usize];
        n.kind = k;
        n.children = vec![child];
        Some(id)
    }

    fn guard(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
        name: String,
    ) -> Option<NodeId> {
        let id = self.push_node(Kind::Guard, name, parent, origin);
        let cond = self.one_child(f, scope, origin, "Guard", "condition", id);
        let child = self.one_child(f, scope, origin, "Guard", "child", id);
        let (id, cond, child) = (id?, cond?, child?);
        self.nodes[id.0 as usize].children = vec![cond, child];
        Some(id)
    }

    fn subtree(
        &mut self,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
    ) -> Option<NodeId> {
        let file = origin.file;
        let path = match f.take("file") {
            Some(Spanned {
                value: Val::Str(p), ..
            }) => PathBuf::from(p),
            Some(o) => {
                self.error(
                    file,
                    o.pos,
                    format!("`file` takes a path string, found {}", o.value.kind()),
                );
                return None;
            }
            None => {
                self.error_help(
                    file,
                    origin.pos,
                    "`Subtree` needs `file`",
                    Some("`Subtree(file: \"subtrees/engage.ron\")`, relative to this file".into()),
                );
                return None;
            }
        };
        let at_pos = fields_pos(f, "file").unwrap_or(origin.pos);
        let mut params: Vec<(String, ParamBinding, Pos)> = Vec::new();
        if let Some(p) = f.take("params").cloned() {
            match &p.value {
                Val::Map(entries) => {
                    for (k, v) in entries {
                        match &k.value {
                            Val::Str(name) => {
                                if let Some(first) = params.iter().find(|p| &p.0 == name) {
                                    let d = self.twice(
                                        file,
                                        k.pos,
                                        format!("parameter `{name}`"),
                                        (file, first.2),
                                    );
                                    self.diags.push(d);
                                    continue;
                                }
                                if let Some((val, vfile)) = self.resolve(scope, v) {
                                    params.push((
                                        name.clone(),
                                        ParamBinding {
                                            value: val,
                                            file: vfile,
                                        },
                                        k.pos,
                                    ));
                                }
                            }
                            _ => self.error(file, k.pos, "parameter names are strings"),
                        }
                    }
                }
                other => self.error(
                    file,
                    p.pos,
                    format!("`params` takes a map, found {}", other.kind()),
                ),
            }
        }
        let mut remap = Vec::new();
        if let Some(r) = f.take("remap").cloned() {
            match &r.value {
                Val::Map(entries) => {
                    let mut seen: Vec<(String, Pos)> = Vec::new();
                    for (k, v) in entries {
                        let (Val::Str(inner), Val::Str(outer)) = (&k.value, &v.value) else {
                            self.error(file, k.pos, "`remap` maps the subtree's key to this tree's key: `{\"target\": \"human_wrist\"}`");
                            continue;
                        };
                        if let Some((_, first)) = seen.iter().find(|r| &r.0 == inner) {
                            let d = self.twice(
                                file,
                                k.pos,
                                format!("remap of `{inner}`"),
                                (file, *first),
                            );
                            self.diags.push(d);
                            continue;
                        }
                        seen.push((inner.clone(), k.pos));
                        match scope.keys.get(outer) {
                            Some(id) => remap.push((inner.clone(), *id, k.pos)),
                            None => {
                                let help =
                                    did_you_mean(outer, scope.keys.keys().map(String::as_str));
                                self.error_help(file, v.pos, format!("remap to `{outer}`: no such key in this tree's `blackboard`"), help);
                            }
                        }
                    }
                }
                other => self.error(
                    file,
                    r.pos,
                    format!("`remap` takes a map, found {}", other.kind()),
                ),
            }
        }
        for (n, p) in f.unused() {
            let help = did_you_mean(&n, ["file", "params", "remap"]);
            self.error_help(file, p, format!("`Subtree` has no field `{n}`"), help);
        }
        self.instances += 1;
        let args = IncludeArgs {
            params,
            remap,
            at: (file, at_pos),
            instance: self.instances,
        };
        let dir = scope.dir.clone();
        let root = self.include(&path, Some(args), Some(&dir))?;
        self.nodes[root.0 as usize].parent = parent;
        Some(root)
    }

    fn leaf(
        &mut self,
        m: &'static Manifest,
        f: &mut Fields,
        scope: &Scope,
        parent: Option<NodeId>,
        origin: Origin,
        name: String,
    ) -> Option<NodeId> {
        let file = origin.file;
        let mut ok = true;
        let untimed = match f.take("untimed") {
            None => None,
            Some(Spanned {
                value: Val::Str(s), ..
            }) if !s.trim().is_empty() => Some(s.clone()),
            Some(v) => {
                self.error_help(
                    file,
                    v.pos,
                    "`untimed` takes a non-empty string: why this wait needs no timeout",
                    Some("`untimed: \"the worker is clamped and leads the robot\"`".into()),
                );
                ok = false;
                None
            }
        };
        let mut params = Vec::with_capacity(m.params.len());
        for p in m.params {
            let v = match f.take(p.name) {
                Some(v) => {
                    let v = v.clone();
                    match self.resolve(scope, &v) {
                        Some((rv, rfile)) => {
                            let r = self.param_value(rfile, &rv, p.name, &p.ty, m.name);
                            ok &= r.is_some();
                            r
                        }
                        None => {
                            ok = false;
                            None
                        }
                    }
                }
                None => match p.default {
                    PDefault::Required => {
                        self.error_help(
                            file,
                            origin.pos,
                            format!("`{}` needs parameter `{}`", m.name, p.name),
                            Some(format!("{}: {}", p.ty.describe(), p.doc)),
                        );
                        ok = false;
                        None
                    }
                    PDefault::Optional => None,
                    PDefault::Float(x) => Some(ParamValue::Float(x)),
                    PDefault::Int(x) => Some(ParamValue::Int(x)),
                    PDefault::Bool(x) => Some(ParamValue::Bool(x)),
                    PDefault::Enum(x) => Some(ParamValue::Enum(x)),
                    PDefault::Vec3(x) => Some(ParamValue::Vec3(x)),
                },
            };
            params.push(v);
        }
        let mut ports = Vec::with_capacity(m.ports.len());
        for p in m.ports {
            let b = match f.take(p.name) {
                Some(v) => {
                    match &v.value {
                        Val::Str(key) => {
                            match scope.keys.get(key) {
                                Some(id) => {
                                    let k = &self.keys[id.0 as usize];
                                    if k.ty != p.ty {
                                        let msg = format!(
                                            "port `{}` of `{}` takes a {}, but key `{key}` is a {}",
                                            p.name,
                                            m.name,
                                            p.ty.name(),
                                            k.ty.name()
                                        );
                                        let note = format!(
                                            "`{key}` is declared at {}:{}:{}",
                                            self.files[k.origin.file as usize].display,
                                            k.origin.pos.line,
                                            k.origin.pos.col
                                        );
                                        let d = self.diag(file, v.pos, msg).note(note);
                                        self.diags.push(d);
                                        ok = false;
                                    }
                                    if p.dir == Direction::Out && k.external.is_some() {
                                        self.error(file, v.pos, format!("port `{}` writes key `{key}`, which the runtime fills from `{}`", p.name, k.external.unwrap_or("")));
                                        ok = false;
                                    }
                                    Some(*id)
                                }
                                None => {
                                    let help =
                                        did_you_mean(key, scope.keys.keys().map(String::as_str))
                                            .or_else(|| {
                                                Some(format!(
                                                    "declare it: `blackboard: {{\"{key}\": {}}}`",
                                                    p.ty.name()
                                                ))
                                            });
                                    self.error_help(file, v.pos, format!("key `{key}` is not declared in this tree's `blackboard`"), help);
                                    ok = false;
                                    None
                                }
                            }
                        }
                        other => {
                            self.error_help(
                                file,
                                v.pos,
                                format!(
                                    "port `{}` takes a blackboard key name, found {}",
                                    p.name,
                                    other.kind()
                                ),
                                Some(format!("`{}: \"key_name\"`", p.name)),
                            );
                            ok = false;
                            None
                        }
                    }
                }
                None => {
                    if p.required {
                        self.error_help(
                            file,
                            origin.pos,
                            format!(
                                "`{}` needs port `{}` ({} {})",
                                m.name,
                                p.name,
                                if p.dir == Direction::In {
                                    "reads a"
                                } else {
                                    "writes a"
                                },
                                p.ty.name()
                            ),
                            Some(format!("bind it to a key: `{}: \"key_name\"`", p.name)),
                        );
                        ok = false;
                    }
                    None
                }
            };
            ports.push(b);
        }
        if !ok {
            return None;
        }
        let id = self.push_node(Kind::Leaf(self.leaves.len() as u16), name, parent, origin)?;
        self.leaves.push(LeafSpec {
            node: id,
            manifest: m,
            params,
            ports,
            untimed,
        });
        Some(id)
    }

    fn param_value(
        &mut self,
        file: u16,
        v: &Spanned,
        pname: &str,
        ty: &ParamType,
        node: &str,
    ) -> Option<ParamValue> {
        let num = |x: &Val| match x {
            Val::Int(i) => Some(*i as f64),
            Val::Float(f) => Some(*f),
            _ => None,
        };
        match ty {
            ParamType::Float { unit, min, max } => {
                let Some(x) = num(&v.value) else {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes a number ({unit}), found {}",
                            v.value.kind()
                        ),
                    );
                    return None;
                };
                if !(*min..=*max).contains(&x) {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` = {} is out of range [{min}, {max}] {unit}",
                            fmt_num(x)
                        ),
                    );
                    return None;
                }
                Some(ParamValue::Float(x))
            }
            ParamType::Int { min, max } => match v.value {
                Val::Int(i) if (*min..=*max).contains(&i) => Some(ParamValue::Int(i)),
                Val::Int(i) => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` = {i} is out of range [{min}, {max}]"),
                    );
                    None
                }
                ref o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes an integer, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Bool => match v.value {
                Val::Bool(b) => Some(ParamValue::Bool(b)),
                ref o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes `true` or `false`, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Enum(names) => match &v.value {
                Val::Ident(s) => match names.iter().find(|n| *n == s) {
                    Some(n) => Some(ParamValue::Enum(n)),
                    None => {
                        let help = did_you_mean(s, names.iter().copied())
                            .or_else(|| Some(format!("one of {}", names.join(", "))));
                        self.error_help(
                            file,
                            v.pos,
                            format!("`{s}` is not a value of `{pname}` of `{node}`"),
                            help,
                        );
                        None
                    }
                },
                Val::Str(s) => {
                    self.error_help(
                        file,
                        v.pos,
                        format!("`{pname}` takes a bare name, found the string \"{s}\""),
                        Some(format!("write `{pname}: {s}` without quotes")),
                    );
                    None
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes one of {}, found {}",
                            names.join(", "),
                            o.kind()
                        ),
                    );
                    None
                }
            },
            ParamType::Vec3 { unit, min, max } => match &v.value {
                Val::Tuple(items) if items.len() == 3 => {
                    let mut out = [0.0; 3];
                    for (o, i) in out.iter_mut().zip(items) {
                        match num(&i.value) {
                            Some(x) if (*min..=*max).contains(&x) => *o = x,
                            Some(x) => {
                                self.error(file, i.pos, format!("component {} of `{pname}` is out of range [{min}, {max}] {unit}", fmt_num(x)));
                                return None;
                            }
                            None => {
                                self.error(
                                    file,
                                    i.pos,
                                    format!("`{pname}` takes numbers ({unit})"),
                                );
                                return None;
                            }
                        }
                    }
                    Some(ParamValue::Vec3(out))
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!("`{pname}` takes `(x, y, z)` in {unit}, found {}", o.kind()),
                    );
                    None
                }
            },
            ParamType::Statuses => match &v.value {
                Val::List(items) if !items.is_empty() => {
                    let mut out = Vec::new();
                    for i in items {
                        match &i.value {
                            Val::Ident(s) if s == "Running" => out.push(ScriptStatus::Running),
                            Val::Ident(s) if s == "Success" => out.push(ScriptStatus::Success),
                            Val::Ident(s) if s == "Failure" => out.push(ScriptStatus::Failure),
                            _ => {
                                let help = match &i.value {
                                    Val::Ident(s) => {
                                        did_you_mean(s, ["Running", "Success", "Failure"])
                                    }
                                    _ => None,
                                };
                                self.error_help(
                                    file,
                                    i.pos,
                                    "a status is `Running`, `Success` or `Failure`",
                                    help,
                                );
                                return None;
                            }
                        }
                    }
                    Some(ParamValue::Statuses(out))
                }
                o => {
                    self.error(
                        file,
                        v.pos,
                        format!(
                            "`{pname}` takes a non-empty list of statuses, found {}",
                            o.kind()
                        ),
                    );
                    None
                }
            },
        }
    }

    /// A key is read only after something can have written it: an `init` value, an external
    /// source, or a writer earlier in depth-first order (the order in which a tick reaches leaves).
    fn check_data_flow(&mut self) {
        // One pass over the leaves (in node order): the first writer and first reader of each key.
        let mut first_writer: Vec<Option<NodeId>> = vec![None; self.keys.len()];
        let mut first_reader: Vec<Option<NodeId>> = vec![None; self.keys.len()];
        for leaf in &self.leaves {
            for (pi, b) in leaf.ports.iter().enumerate() {
                let Some(k) = b else { continue };
                let slot = match leaf.manifest.ports[pi].dir {
                    Direction::Out => &mut first_writer[k.0 as usize],
                    Direction::In => &mut first_reader[k.0 as usize],
                };
                *slot = Some(slot.map_or(leaf.node, |w| w.min(leaf.node)));
            }
        }
        for (ki, key) in self.keys.iter().enumerate() {
            if key.init.is_some() || key.external.is_some() {
                continue;
            }
            let first_writer = first_writer[ki];
            let first_reader = first_reader[ki].map(|r| (r, ()));
            let Some((reader, _)) = first_reader else {
                continue;
            };
            let o = self.nodes[reader.0 as usize].origin;
            match first_writer {
                None => {
                    let d = self
                        .diag(o.file, o.pos, format!("reads key `{}`, which nothing writes", key.name))
                        .help("give it an `init:` value or an `external:` source, or add a leaf that writes it before this one")
                        .note("in a subtree file, the includer can `remap` it to one of its own keys");
                    self.diags.push(d);
                }
                Some(w) if w > reader => {
                    let wo = self.nodes[w.0 as usize].origin;
                    let d = self
                        .diag(
                            o.file,
                            o.pos,
                            format!("reads key `{}` before any leaf writes it", key.name),
                        )
                        .note(format!(
                            "the first writer comes later, at {}:{}:{}",
                            self.files[wo.file as usize].display, wo.pos.line, wo.pos.col
                        ))
                        .help(
                            "move the writer before the reader, or give the key an `init:` value",
                        );
                    self.diags.push(d);
                }
                Some(_) => {}
            }
        }
    }

    /// Whether each node completes in one tick, computed once, children before parents (a
    /// child's id is larger than its parent's).
    fn instant_all(&self) -> Vec<bool> {
        let mut out = vec![false; self.nodes.len()];
        for i in (0..self.nodes.len()).rev() {
            let node = &self.nodes[i];
            out[i] = match node.kind {
                Kind::Leaf(l) => !self.leaves[l as usize].manifest.outcomes.running,
                Kind::Retry { .. } | Kind::Repeat { .. } | Kind::Delay { .. } => false,
                _ => node
                    .children
                    .iter()
                    .all(|c| out.get(c.0 as usize).copied().unwrap_or(false)),
            };
        }
        out
    }

    fn check_guards(&mut self) {
        let instant = self.instant_all();
        for i in 0..self.nodes.len() {
            if self.nodes[i].kind == Kind::Guard && self.nodes[i].children.len() == 2 {
                let c = self.nodes[i].children[0];
                if !instant[c.0 as usize] {
                    let o = self.nodes[c.0 as usize].origin;
                    let d = self
                        .diag(o.file, o.pos, "a guard's condition must complete in one tick, but this node can return Running")
                        .help("use condition leaves (manifest without Running) and Sequence/Fallback/Inverter around them");
                    self.diags.push(d);
                }
            }
        }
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
