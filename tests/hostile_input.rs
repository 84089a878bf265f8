//! Hostile and careless task files: nothing hangs, nothing grows without bound, nothing outside
//! the task's folder is read or quoted, and what is wrong is named with its place.
//!
//! Each test here was first seen to fail against the loader before this file (a seeded bug in
//! reverse: the old behaviour), see docs/tree.md "Hostile input".
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_behaviours::Registry;
use mocaman_tree::load::{LoadOptions, MAX_NODES, MAX_TREE_DEPTH};
use mocaman_tree::{Diagnostic, load_file, load_file_with, load_str};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocaman-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn errors(r: Result<mocaman_tree::TreeSpec, Vec<Diagnostic>>) -> Vec<Diagnostic> {
    match r {
        Ok(s) => panic!("accepted: tree `{}` of {} nodes", s.name, s.nodes.len()),
        Err(d) => d,
    }
}

/// One diagnostic's text (message, note and help) contains `needle`; all of them rendered.
fn has(ds: &[Diagnostic], needle: &str) -> String {
    let all: Vec<String> = ds.iter().map(|d| d.to_string()).collect();
    let text = all.join("\n\n");
    assert!(text.contains(needle), "wanted `{needle}` in:\n{text}");
    text
}

fn subtree(file: &str) -> String {
    format!("Tree(root: Sequence(memory: true, children: [Subtree(file: \"{file}\")]))\n")
}

#[test]
fn a_diamond_of_includes_stops_at_the_node_limit() {
    // Each file includes the next twice: 2^30 leaves if expanded. The load must stop at the
    // limit (before: 30 files never finished).
    let d = tmp("diamond");
    for i in 0..30 {
        let next = format!("d{}.ron", i + 1);
        write(
            &d,
            &format!("d{i}.ron"),
            &format!(
                "Tree(root: Sequence(memory: true, children: [Subtree(file: \"{next}\"), Subtree(file: \"{next}\")]))\n"
            ),
        );
    }
    write(&d, "d30.ron", "Tree(root: Hold(duration_s: 1.0))\n");
    let ds = errors(load_file(&d.join("d0.ron"), &Registry));
    has(
        &ds,
        &format!(
            "the tree has more than {MAX_NODES} nodes (counted while its subtrees are expanded)"
        ),
    );
    assert!(
        ds.len() <= 3,
        "one error, not one per include: {}",
        ds.len()
    );
}

#[test]
fn a_named_pipe_or_a_device_is_refused_not_waited_on() {
    let d = tmp("fifo");
    let fifo = d.join("pipe.ron");
    assert!(mocaman_testkit::mkfifo(&fifo), "mkfifo");
    has(
        &errors(load_file(&fifo, &Registry)),
        "not a regular file (a named pipe)",
    );
    let t = write(&d, "t.ron", &subtree("pipe.ron"));
    let ds = errors(load_file(&t, &Registry));
    let text = has(&ds, "not a regular file (a named pipe)");
    assert!(text.contains("t.ron:1:"), "at the include: {text}");
    // The zero device grows no memory: refused before a byte is read.
    has(
        &errors(load_file(Path::new("/dev/zero"), &Registry)),
        "not a regular file (a character device)",
    );
    has(
        &errors(load_file(&d, &Registry)),
        "not a regular file (a directory)",
    );
}

#[test]
fn the_byte_limit_holds_on_files() {
    let d = tmp("big");
    let big = format!("Tree(root: Hold)\n//{}\n", "x".repeat(3 << 20));
    let f = write(&d, "big.ron", &big);
    has(&errors(load_file(&f, &Registry)), "is larger than 1024 kB");
}

#[test]
fn includes_stay_inside_the_tasks_folder() {
    let d = tmp("confine");
    let task_dir = d.join("tasks");
    let outside = write(
        &d,
        "elsewhere/sub.ron",
        "Tree(root: Hold(duration_s: 1.0))\n",
    );
    // `../` to the system's password file: refused before it is opened, nothing of it quoted.
    let deep = "../".repeat(40);
    let t = write(&task_dir, "t.ron", &subtree(&format!("{deep}etc/passwd")));
    let ds = errors(load_file(&t, &Registry));
    let text = has(
        &ds,
        "is not a task file: a subtree's file name ends in `.ron`",
    );
    assert!(!text.contains("root:x:"), "{text}");
    let t = write(&task_dir, "t2.ron", &subtree("../elsewhere/sub.ron"));
    let text = has(
        &errors(load_file(&t, &Registry)),
        "is outside the task's folder",
    );
    assert!(text.contains("--include-dir"), "{text}");
    // A symbolic link inside the folder that leads outside is outside.
    std::os::unix::fs::symlink(&outside, task_dir.join("link.ron")).unwrap();
    let t = write(&task_dir, "t3.ron", &subtree("link.ron"));
    has(
        &errors(load_file(&t, &Registry)),
        "is outside the task's folder",
    );
    // Named with --include-dir, the other folder is allowed.
    let opts = LoadOptions {
        include_dirs: vec![d.join("elsewhere")],
    };
    let spec = load_file_with(&t, &Registry, &opts).unwrap();
    assert_eq!(spec.files.len(), 2);
    // Subfolders of the task's folder are inside.
    write(
        &task_dir,
        "sub/s.ron",
        "Tree(root: Hold(duration_s: 1.0))\n",
    );
    let t = write(&task_dir, "t4.ron", &subtree("sub/s.ron"));
    load_file(&t, &Registry).unwrap();
}

#[test]
fn a_file_that_is_not_a_task_is_never_quoted() {
    let d = tmp("notask");
    write(&d, "secret.ron", "password: \"hunter2\"\n");
    let t = write(&d, "t.ron", &subtree("secret.ron"));
    let text = has(
        &errors(load_file(&t, &Registry)),
        "secret.ron` is not a task file: it does not begin with `Tree(`",
    );
    assert!(!text.contains("hunter2"), "{text}");
    // The same file named directly.
    let text = has(
        &errors(load_file(&d.join("secret.ron"), &Registry)),
        "is not a task file",
    );
    assert!(
        !text.contains("hunter2") && !text.contains("password"),
        "{text}"
    );
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let d = tmp("bom");
    let f = write(&d, "t.ron", "\u{feff}Tree(root: Hold(duration_s: 1.0))\n");
    load_file(&f, &Registry).unwrap();
    load_str("t.ron", "\u{feff}Tree(root: Hold)", &d, &Registry).unwrap();
    // Positions after the mark are counted from the first visible character.
    let ds = errors(load_str("t.ron", "\u{feff}Tree(root: Hodl)", &d, &Registry));
    assert_eq!((ds[0].pos.line, ds[0].pos.col), (1, 12), "{}", ds[0]);
}

#[test]
fn bytes_that_are_not_utf8_are_located_by_line_and_column() {
    let d = tmp("utf8");
    let f = d.join("t.ron");
    std::fs::write(&f, b"Tree(\n  root: Hold(name: \"h\xff\"))\n").unwrap();
    let ds = errors(load_file(&f, &Registry));
    assert_eq!((ds[0].pos.line, ds[0].pos.col), (2, 22), "{}", ds[0]);
    has(&ds, "not UTF-8 text: byte 0xFF at line 2, column 22");
}

fn diags(src: &str) -> Vec<Diagnostic> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tasks"));
    errors(load_str("t.ron", src, dir, &Registry))
}

#[test]
fn names_params_and_remaps_given_twice_name_both_places() {
    let ds = diags(
        "Tree(root: Sequence(memory: true, children: [\n  Hold(name: \"h\"),\n  Hold(name: \"h\"),\n]))",
    );
    let text = has(&ds, "t.ron:3:14: error: leaf name `h` given twice");
    assert!(text.contains("first given at t.ron:2:14"), "{text}");
    // Unnamed leaves keep their type's name and may repeat.
    load_str(
        "t.ron",
        "Tree(root: Sequence(memory: true, children: [Hold, Hold]))",
        Path::new("."),
        &Registry,
    )
    .unwrap();
    let text = has(
        &diags("Tree(params: {\"a\": Float(1.0), \"a\": Float(2.0)}, root: Hold)"),
        "t.ron:1:32: error: parameter `a` given twice",
    );
    assert!(text.contains("first given at t.ron:1:15"), "{text}");
    let sub = |args: &str| {
        format!(
            "Tree(blackboard: {{\"wrist\": Pose(external: \"human_wrist\"), \"w2\": Pose(external: \"human_wrist\")}}, root: Subtree(file: \"sub_ok.ron\", {args}))"
        )
    };
    let text = has(
        &diags(&sub(
            "params: {\"hold_s\": 1.0, \"hold_s\": 2.0}, remap: {\"target\": \"wrist\"}",
        )),
        "parameter `hold_s` given twice",
    );
    assert!(text.contains("first given at t.ron:1:"), "{text}");
    has(
        &diags(&sub(
            "params: {\"hold_s\": 1.0}, remap: {\"target\": \"wrist\", \"target\": \"w2\"}",
        )),
        "remap of `target` given twice",
    );
    has(
        &diags("Tree(root: Hold(duration_s: 1.0, duration_s: 2.0))"),
        "field `duration_s` given twice (first at line 1, column 17)",
    );
}

#[test]
fn numbers_and_look_alike_characters_get_the_right_reason() {
    has(
        &diags("Tree(root: Hold(duration_s: -inf))"),
        "`-inf` is not accepted: every number must be finite",
    );
    has(
        &diags("Tree(root: Hold(duration_s: 0x3))"),
        "`0x3` is a hexadecimal literal",
    );
    // A Cyrillic `А` at the start of a name, typographic quotes around a string.
    has(
        &diags("Tree(root: \u{0410}pproach(target: \"w\"))"),
        "the Cyrillic letter A, U+0410, which looks like `A`",
    );
    has(
        &diags("Tree(root: Hold(name: \u{201C}h\u{201D}))"),
        "a typographic double quote, U+201C, which looks like `\"`",
    );
}

#[test]
fn deep_trees_through_subtrees_end_at_the_depth_limit() {
    // 20 files, each nesting 60 levels and including the next: 1200 levels if expanded.
    let d = tmp("deep");
    for i in 0..20 {
        let inner = format!("Subtree(file: \"n{}.ron\")", i + 1);
        write(
            &d,
            &format!("n{i}.ron"),
            &format!(
                "Tree(root: {}{inner}{})\n",
                "Inverter(child: ".repeat(60),
                ")".repeat(60)
            ),
        );
    }
    write(&d, "n20.ron", "Tree(root: Hold)\n");
    has(
        &errors(load_file(&d.join("n0.ron"), &Registry)),
        &format!("nodes nested deeper than {MAX_TREE_DEPTH} levels"),
    );
}

#[test]
fn a_subtree_with_errors_included_twice_reports_them_once() {
    let d = tmp("twice");
    write(&d, "bad.ron", "Tree(root: Hold(duration_s: -1.0))\n");
    let t = write(
        &d,
        "t.ron",
        "Tree(root: Sequence(memory: true, children: [Subtree(file: \"bad.ron\"), Subtree(file: \"bad.ron\")]))\n",
    );
    let ds = errors(load_file(&t, &Registry));
    assert_eq!(ds.len(), 1, "{ds:#?}");
}
