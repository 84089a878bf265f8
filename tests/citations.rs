//! The repository cites its own documents: no file names a specification outside it, and every
//! citation of a section (a document under docs/, a space, `§` and the section's name; several
//! sections joined by `, §` or ` and §`) names a document that exists and a heading of it whose
//! text is the section's name (docs/spec.md holds the facts the code takes from the paper and the
//! datasheets).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Folders that are not the project's text: builds, outputs, environments, vendored code.
const SKIP_DIRS: &[&str] = &[
    ".git",
    "target",
    "out",
    ".venv",
    "node_modules",
    "vendor",
    "build",
    "__pycache__",
];

/// The kinds of file that hold the project's text (code, settings, documents, scripts).
const TEXT_EXTS: &[&str] = &[
    "rs", "md", "ron", "toml", "py", "sh", "urdf", "xml", "cpp", "hpp", "h", "yaml", "yml", "txt",
    "json", "cfg",
];

/// Every text file of the repository, with its text.
fn text_files() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![root()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            let Ok(ft) = e.file_type() else { continue };
            if ft.is_dir() {
                if !SKIP_DIRS.contains(&name.as_str()) {
                    stack.push(path);
                }
            } else if ft.is_file()
                && path
                    .extension()
                    .is_some_and(|x| TEXT_EXTS.contains(&x.to_string_lossy().as_ref()))
                && e.metadata().is_ok_and(|m| m.len() < 2_000_000)
                && let Ok(text) = std::fs::read_to_string(&path)
            {
                out.push((path, text));
            }
        }
    }
    out.sort();
    out
}

fn rel(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

/// The headings of a markdown text (without their `#`s).
fn headings(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim().to_string())
        .collect()
}

/// The section citations in `text`: (line, document, section).
fn citations(text: &str) -> Vec<(usize, String, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(i) = rest.find("docs/") {
            let after = &rest[i..];
            let doc_len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || "_-/.".contains(c)))
                .unwrap_or(after.len());
            let doc = after[..doc_len].trim_end_matches('.');
            let mut tail = &after[doc.len()..];
            rest = &after[doc_len.max(5)..];
            if !doc.ends_with(".md") || !tail.starts_with(" §") {
                continue;
            }
            tail = &tail[1..];
            // `§A`, then `, §B` or ` and §B` as long as they follow.
            while let Some(t) = tail.strip_prefix('§') {
                let len = t
                    .find(|c: char| !(c.is_alphanumeric() || c == '-'))
                    .unwrap_or(t.len());
                out.push((n + 1, doc.to_string(), t[..len].to_string()));
                let t = &t[len..];
                tail = match t.strip_prefix(", ").or_else(|| t.strip_prefix(" and ")) {
                    Some(next) if next.starts_with('§') => next,
                    _ => break,
                };
            }
        }
    }
    out
}

#[test]
fn no_file_cites_a_specification_outside_the_repository() {
    // Spelled in two halves, so that this file does not name them.
    let outside = [format!("{}.md", "SPEC"), format!("/work/{}", "shared")];
    let mut found = Vec::new();
    for (path, text) in text_files() {
        for (n, line) in text.lines().enumerate() {
            for o in &outside {
                if line.contains(o.as_str()) {
                    found.push(format!("{}:{}: {o}", rel(&path), n + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "cite docs/spec.md instead:\n{}",
        found.join("\n")
    );
}

#[test]
fn every_cited_section_is_a_heading_of_its_document() {
    let files = text_files();
    let mut docs: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut checked = 0;
    let mut wrong = Vec::new();
    for (path, text) in &files {
        for (line, doc, section) in citations(text) {
            let heads = docs.entry(doc.clone()).or_insert_with(|| {
                std::fs::read_to_string(root().join(&doc))
                    .map(|t| headings(&t))
                    .unwrap_or_default()
            });
            checked += 1;
            if !heads.contains(&section) {
                wrong.push(format!(
                    "{}:{line}: {doc} §{section}: no such heading (its headings: {})",
                    rel(path),
                    heads.join(", ")
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // The code cites docs/spec.md in about fifty places: a parser that found none would pass.
    assert!(checked >= 40, "only {checked} section citations found");
}

#[test]
fn the_citation_parser_reads_lists_and_stops_at_punctuation() {
    let c = citations(
        "a (docs/spec.md §Interface and §Admittance). b docs/spec.md §Co-carrying, Fig. 6",
    );
    let got: Vec<_> = c.iter().map(|(_, d, s)| format!("{d} {s}")).collect();
    assert_eq!(
        got,
        [
            "docs/spec.md Interface",
            "docs/spec.md Admittance",
            "docs/spec.md Co-carrying"
        ]
    );
    assert!(citations("docs/controller.md, \"The law\"").is_empty());
}
