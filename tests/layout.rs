//! The layout of the house, checked (ARCHITECTURE.md, "Invariants"):
//! - no import cycle between the files of a crate: a file's references (`use` trees and paths
//!   through `crate::`, `super::`, `self::` or a child module) make a graph of files per crate,
//!   and that graph has no cycle;
//! - no source file under `engine/` is longer than 800 lines;
//! - the robot's build links no simulator: `mocaman-ros2`'s dependencies (its own and theirs,
//!   through the workspace's `Cargo.toml` files) reach neither `mocaman-sim` nor the plots'
//!   crates (`plotters`, `dejavu`); only `mocaman-simrun` and the command line bring them in.
//!
//! The scan is lexical: comments, strings and character literals are blanked first, so a path
//! in a doc comment or a message is not a reference.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest source file allowed under `engine/` (lines).
const MAX_LINES: usize = 800;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The workspace's packages: the root and its `members`.
fn packages() -> Vec<PathBuf> {
    let toml = std::fs::read_to_string(repo().join("Cargo.toml")).unwrap_or_default();
    let mut out = vec![repo()];
    if let Some(line) = toml.lines().find(|l| l.trim_start().starts_with("members")) {
        for (i, part) in line.split('"').enumerate() {
            if i % 2 == 1 {
                out.push(repo().join(part));
            }
        }
    }
    out
}

/// Source text with comments, strings and character literals blanked (newlines kept).
fn blank(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let keep_newline = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    while i < c.len() {
        let prev_ident = i > 0 && ident(c[i - 1]);
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(keep_newline(c[i]));
                    i += 1;
                }
            }
        } else if !prev_ident && (c[i] == 'r' || (c[i] == 'b' && c.get(i + 1) == Some(&'r'))) && {
            let mut j = i + if c[i] == 'b' { 2 } else { 1 };
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            c.get(j) == Some(&'"')
        } {
            // A raw string: r#"..."#.
            let mut j = i + if c[i] == 'b' { 2 } else { 1 };
            let mut hashes = 0;
            while c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            while j < c.len() {
                if c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            for ch in &c[i..j.min(c.len())] {
                out.push(keep_newline(*ch));
            }
            i = j;
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    out.push(keep_newline(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime ('a).
            let end = if c.get(i + 1) == Some(&'\\') {
                (i + 2..c.len()).find(|&j| c[j] == '\'')
            } else if c.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    for _ in i..=e {
                        out.push(' ');
                    }
                    i = e + 1;
                }
                None => {
                    out.push(' ');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Tokens: identifiers, `::` and single punctuation characters.
fn tokens(src: &str) -> Vec<String> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i].is_alphabetic() || c[i] == '_' {
            let s = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(c[s..i].iter().collect());
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            out.push("::".into());
            i += 2;
        } else if c[i].is_whitespace() {
            i += 1;
        } else {
            out.push(c[i].to_string());
            i += 1;
        }
    }
    out
}

/// A module: its file, and whether it is the file's own module (not an inline `mod x { }`).
#[derive(Clone, Debug)]
struct Module {
    file: PathBuf,
}

/// The modules of one crate, by path (`[]` is the root).
type Modules = BTreeMap<Vec<String>, Module>;

/// The folder where the child modules of the module in `file` live.
fn child_dir(file: &Path) -> PathBuf {
    let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
    if matches!(name, "lib.rs" | "main.rs" | "mod.rs") {
        dir
    } else {
        dir.join(name.trim_end_matches(".rs"))
    }
}

/// Walk the module tree from a crate root, recording every module (file and inline).
fn collect(file: &Path, path: Vec<String>, mods: &mut Modules) {
    let Ok(src) = std::fs::read_to_string(file) else {
        return;
    };
    mods.insert(
        path.clone(),
        Module {
            file: file.to_path_buf(),
        },
    );
    let t = tokens(&blank(&src));
    // Inline modules: (path, brace depth inside them).
    let mut stack: Vec<(Vec<String>, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < t.len() {
        match t[i].as_str() {
            "{" => depth += 1,
            "}" => {
                depth = depth.saturating_sub(1);
                if stack.last().is_some_and(|(_, d)| *d > depth) {
                    stack.pop();
                }
            }
            "mod" if i + 2 < t.len() => {
                let name = t[i + 1].clone();
                let here = stack.last().map_or(path.clone(), |(p, _)| p.clone());
                let mut child = here.clone();
                child.push(name.clone());
                if t[i + 2] == ";" {
                    let dir = if stack.is_empty() {
                        child_dir(file)
                    } else {
                        let mut d = child_dir(file);
                        for seg in &here[path.len()..] {
                            d = d.join(seg);
                        }
                        d
                    };
                    let a = dir.join(format!("{name}.rs"));
                    let b = dir.join(&name).join("mod.rs");
                    let f = if a.exists() { a } else { b };
                    collect(&f, child, mods);
                } else if t[i + 2] == "{" {
                    mods.insert(
                        child.clone(),
                        Module {
                            file: file.to_path_buf(),
                        },
                    );
                    depth += 1;
                    stack.push((child, depth));
                    i += 3;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
}

/// The paths of a `use` tree starting at `t[i]` (after `use`), up to its `;`.
fn use_paths(t: &[String], i: &mut usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut path = prefix;
    while *i < t.len() {
        let tok = t[*i].as_str();
        match tok {
            "::" => *i += 1,
            "{" => {
                *i += 1;
                loop {
                    use_paths(t, i, path.clone(), out);
                    match t.get(*i).map(String::as_str) {
                        Some(",") => *i += 1,
                        Some("}") => {
                            *i += 1;
                            break;
                        }
                        _ => break,
                    }
                    if t.get(*i).map(String::as_str) == Some("}") {
                        *i += 1;
                        break;
                    }
                }
                return;
            }
            "," | "}" | ";" => {
                out.push(path);
                return;
            }
            "as" => {
                *i += 2;
            }
            "*" => {
                *i += 1;
            }
            _ => {
                path.push(tok.to_string());
                *i += 1;
            }
        }
    }
    out.push(path);
}

/// The file a path names from module `at`, if it names one of the crate's modules.
fn resolve(path: &[String], at: &[String], mods: &Modules) -> Option<PathBuf> {
    let (first, rest) = path.split_first()?;
    let mut m: Vec<String> = match first.as_str() {
        "crate" => Vec::new(),
        "self" => at.to_vec(),
        "super" => at[..at.len().checked_sub(1)?].to_vec(),
        name => {
            let mut c = at.to_vec();
            c.push(name.to_string());
            if !mods.contains_key(&c) {
                return None;
            }
            c
        }
    };
    for seg in rest {
        if seg == "super" {
            m.pop();
            continue;
        }
        let mut c = m.clone();
        c.push(seg.clone());
        if mods.contains_key(&c) {
            m = c;
        } else {
            break;
        }
    }
    mods.get(&m).map(|x| x.file.clone())
}

/// The file graph of one crate: file -> the files it references.
fn edges(mods: &Modules) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut g: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    let files: BTreeMap<PathBuf, Vec<String>> = mods
        .iter()
        .filter(|(p, m)| {
            // The file's own module: the shortest path whose file it is.
            !mods
                .iter()
                .any(|(q, n)| n.file == m.file && q.len() < p.len())
        })
        .map(|(p, m)| (m.file.clone(), p.clone()))
        .collect();
    for (file, path) in &files {
        g.entry(file.clone()).or_default();
        let Ok(src) = std::fs::read_to_string(file) else {
            continue;
        };
        let t = tokens(&blank(&src));
        let mut stack: Vec<(Vec<String>, usize)> = Vec::new();
        let mut depth = 0usize;
        let mut i = 0;
        while i < t.len() {
            let at = stack.last().map_or(path.clone(), |(p, _)| p.clone());
            let mut found: Vec<Vec<String>> = Vec::new();
            match t[i].as_str() {
                "{" => {
                    depth += 1;
                    i += 1;
                }
                "}" => {
                    depth = depth.saturating_sub(1);
                    if stack.last().is_some_and(|(_, d)| *d > depth) {
                        stack.pop();
                    }
                    i += 1;
                }
                "mod" if i + 2 < t.len() && t[i + 2] == "{" => {
                    let mut child = at.clone();
                    child.push(t[i + 1].clone());
                    depth += 1;
                    stack.push((child, depth));
                    i += 3;
                }
                "mod" => i += 2,
                "use" => {
                    i += 1;
                    use_paths(&t, &mut i, Vec::new(), &mut found);
                }
                tok if (tok
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_alphabetic() || c == '_'))
                    && t.get(i + 1).map(String::as_str) == Some("::") =>
                {
                    let mut p = vec![tok.to_string()];
                    i += 1;
                    while t.get(i).map(String::as_str) == Some("::")
                        && t.get(i + 1).is_some_and(|s| {
                            s.chars()
                                .next()
                                .is_some_and(|c| c.is_alphabetic() || c == '_')
                        })
                    {
                        p.push(t[i + 1].clone());
                        i += 2;
                    }
                    found.push(p);
                }
                _ => i += 1,
            }
            for p in found {
                if let Some(target) = resolve(&p, &at, mods)
                    && &target != file
                {
                    g.entry(file.clone()).or_default().insert(target);
                }
            }
        }
    }
    g
}

/// The strongly connected components with more than one file (Tarjan).
fn cycles(g: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct T<'a> {
        g: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'a PathBuf, usize>,
        low: BTreeMap<&'a PathBuf, usize>,
        on: BTreeSet<&'a PathBuf>,
        stack: Vec<&'a PathBuf>,
        next: usize,
        out: Vec<Vec<PathBuf>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a PathBuf) {
        t.index.insert(v, t.next);
        t.low.insert(v, t.next);
        t.next += 1;
        t.stack.push(v);
        t.on.insert(v);
        let g = t.g;
        for w in g.get(v).into_iter().flatten() {
            let Some((w, _)) = g.get_key_value(w) else {
                continue;
            };
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low[v];
                t.low.insert(v, lv.min(lw));
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low[v];
                t.low.insert(v, lv.min(iw));
            }
        }
        if t.low[v] == t.index[v] {
            let mut scc = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                scc.push(w.clone());
                if w == v {
                    break;
                }
            }
            if scc.len() > 1 {
                scc.sort();
                t.out.push(scc);
            }
        }
    }
    let mut t = T {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        on: BTreeSet::new(),
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(repo()).unwrap_or(p).display().to_string()
}

/// The crates of the workspace, each as its module tree.
fn crate_modules() -> Vec<(String, Modules)> {
    let mut out = Vec::new();
    for pkg in packages() {
        for root in ["src/lib.rs", "src/main.rs"] {
            let f = pkg.join(root);
            if f.exists() {
                let mut mods = Modules::new();
                collect(&f, Vec::new(), &mut mods);
                out.push((rel(&f), mods));
            }
        }
    }
    out
}

#[test]
fn no_import_cycle_between_the_files_of_a_crate() {
    let mut problems = Vec::new();
    let mut files = 0;
    let crates = crate_modules();
    for (root, mods) in &crates {
        let g = edges(mods);
        files += g.len();
        for scc in cycles(&g) {
            let mut lines = vec![format!("{root}: a cycle of {} files:", scc.len())];
            for f in &scc {
                let to: Vec<String> = g[f]
                    .iter()
                    .filter(|t| scc.contains(t))
                    .map(|t| rel(t))
                    .collect();
                lines.push(format!("  {} -> {}", rel(f), to.join(", ")));
            }
            problems.push(lines.join("\n"));
        }
    }
    assert!(
        crates.len() >= 12 && files >= 90,
        "the scan found {} crates and {files} files: it missed the workspace",
        crates.len()
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker finds a cycle where there is one (the check can fail).
#[test]
fn the_cycle_check_sees_a_cycle() {
    let dir = std::env::temp_dir().join(format!("mocaman-layout-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).unwrap_or_default();
    let write = |p: &str, s: &str| std::fs::write(src.join(p), s).unwrap_or_default();
    write(
        "lib.rs",
        "//! crate::b in a comment is no reference\nmod a;\nmod b;\nmod c;\npub use c::C;\n",
    );
    write(
        "a.rs",
        "mod inner;\nuse crate::b::{B, self};\npub struct A;\n",
    );
    write(
        "a/inner.rs",
        "pub fn f() { let _ = \"crate::c\"; super::super::c::g(); }\n",
    );
    write(
        "b.rs",
        "pub struct B;\npub fn h() -> crate::a::A { crate::a::A }\n",
    );
    write(
        "c.rs",
        "pub struct C;\npub fn g() {}\n#[cfg(test)]\nmod tests { use super::*; }\n",
    );
    let mut mods = Modules::new();
    collect(&src.join("lib.rs"), Vec::new(), &mut mods);
    let g = edges(&mods);
    let name = |p: &PathBuf| p.strip_prefix(&src).unwrap_or(p).display().to_string();
    let graph: Vec<(String, Vec<String>)> = g
        .iter()
        .map(|(f, to)| (name(f), to.iter().map(name).collect()))
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    let expect = |s: &[(&str, &[&str])]| -> Vec<(String, Vec<String>)> {
        s.iter()
            .map(|(f, to)| (f.to_string(), to.iter().map(|t| t.to_string()).collect()))
            .collect()
    };
    assert_eq!(
        graph,
        expect(&[
            ("a/inner.rs", &["c.rs"]),
            ("a.rs", &["b.rs"]),
            ("b.rs", &["a.rs"]),
            ("c.rs", &[]),
            ("lib.rs", &["c.rs"]),
        ])
    );
    let found = cycles(&g);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(
        found[0].iter().map(name).collect::<Vec<_>>(),
        ["a.rs", "b.rs"]
    );
}

#[test]
fn no_file_over_800_lines_in_the_engine() {
    let mut long = Vec::new();
    let mut seen = 0;
    let mut stack = vec![repo().join("engine")];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if p.is_dir() {
                // Vendored third-party code is not ours to split.
                if !matches!(name, "target" | "vendor") {
                    stack.push(p);
                }
            } else if name.ends_with(".rs") {
                seen += 1;
                let n = std::fs::read_to_string(&p)
                    .map(|s| s.lines().count())
                    .unwrap_or(0);
                let r = rel(&p);
                if n > MAX_LINES {
                    long.push(format!("{r}: {n} lines"));
                }
            }
        }
    }
    assert!(seen > 50, "only {seen} files seen under engine/");
    assert!(
        long.is_empty(),
        "over {MAX_LINES} lines: {}",
        long.join(", ")
    );
}

/// The crates that draw or simulate: none may be reachable from the robot's backend.
const NOT_ON_THE_ROBOT: &[&str] = &["mocaman-sim", "mocaman-simrun", "plotters", "dejavu"];

/// The names in a manifest's `[dependencies]` (not dev- or build-dependencies).
fn normal_dependencies(manifest: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in manifest.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            inside = l == "[dependencies]";
            continue;
        }
        if inside && !l.is_empty() && !l.starts_with('#') {
            let name = l.split(['=', '.', ' ']).next().unwrap_or("");
            if !name.is_empty() {
                out.push(name.to_string());
            }
        }
    }
    out
}

/// The workspace's packages by name: their normal dependencies.
fn dependency_graph(packages: &[PathBuf]) -> BTreeMap<String, Vec<String>> {
    let mut g = BTreeMap::new();
    for pkg in packages {
        let toml = std::fs::read_to_string(pkg.join("Cargo.toml")).unwrap_or_default();
        let name = toml
            .lines()
            .find_map(|l| l.trim().strip_prefix("name = "))
            .map(|n| n.trim_matches('"').to_string());
        if let Some(name) = name {
            g.insert(name, normal_dependencies(&toml));
        }
    }
    g
}

/// What `from` reaches through normal dependencies (workspace crates followed, others listed).
fn reaches(g: &BTreeMap<String, Vec<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![from.to_string()];
    while let Some(n) = todo.pop() {
        for d in g.get(&n).into_iter().flatten() {
            if seen.insert(d.clone()) && g.contains_key(d) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn the_robot_backend_links_no_simulator_and_no_plots() {
    let g = dependency_graph(&packages());
    assert!(
        g.contains_key("mocaman-ros2") && g.contains_key("mocaman-runtime"),
        "the scan missed the workspace: {:?}",
        g.keys().collect::<Vec<_>>()
    );
    let robot = reaches(&g, "mocaman-ros2");
    assert!(
        robot.contains("mocaman-runtime") && robot.contains("ros2-client"),
        "the scan missed the backend's dependencies: {robot:?}"
    );
    let bad: Vec<&&str> = NOT_ON_THE_ROBOT
        .iter()
        .filter(|c| robot.contains(**c))
        .collect();
    assert!(bad.is_empty(), "mocaman-ros2 reaches {bad:?}");
    // The simulator's backend does bring them in: the check sees them where they are.
    let sim = reaches(&g, "mocaman-simrun");
    assert!(
        ["mocaman-sim", "plotters", "dejavu"]
            .iter()
            .all(|c| sim.contains(*c)),
        "{sim:?}"
    );
}
