//! Files and includes: reading a task file once (bounded, regular files only, within the
//! subtree roots), the include chain and its limits, a subtree's parameters bound at its include.

use crate::spec::NodeId;
use mocaman_input::diag::{Diagnostic, did_you_mean};
use mocaman_input::ron_reader::{self, Pos, Spanned, Val};
use mocaman_input::source::{self, ReadError};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::{
    Fields, IncludeArgs, Loader, MAX_FILES, MAX_INCLUDE_DEPTH, MAX_TOTAL_BYTES, ParamBinding,
    Scope, SourceFile, file_name, file_stem, param_type_ok,
};

impl<'c> Loader<'c> {
    /// Read and load a file (the main file, or a subtree from `args.at`).
    pub(super) fn include(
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
    pub(super) fn read_source(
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

    pub(super) fn error_at_include(
        &mut self,
        args: &Option<IncludeArgs>,
        display: &str,
        msg: String,
    ) {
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

    pub(super) fn tree_from_source(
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
        if let Some(p) = f.take("properties") {
            if args.is_some() {
                self.error_help(
                    file,
                    p.pos,
                    "`properties` belong to the task file, not to a subtree",
                    Some("move them to the top-level task that includes this file".into()),
                );
            } else {
                let sf = &self.files[file as usize];
                self.properties = Some(crate::spec::PropertiesSource {
                    display: sf.display.clone(),
                    src: sf.src.clone(),
                    value: p.clone(),
                });
            }
        }
        for (fname, pos) in f.unused() {
            let help = did_you_mean(
                &fname,
                ["name", "doc", "params", "blackboard", "root", "properties"],
            );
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

    pub(super) fn bind_params(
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
}
