//! The task-file reader (engine/input/src/ron_reader.rs) against the `ron` crate as an oracle: every
//! file the reader accepts is valid RON for `ron`, and syntax errors are rejected by both.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_tree::ron_reader;

fn task_files() -> Vec<std::path::PathBuf> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["tasks", "tasks/subtrees", "tests/fixtures/tasks"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "ron") {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn shipped_files_are_valid_ron_for_both() {
    let files = task_files();
    assert!(files.len() >= 7);
    for f in files {
        let src = std::fs::read_to_string(&f).unwrap();
        ron_reader::parse(&src).unwrap_or_else(|e| panic!("{}: {e:?}", f.display()));
        ron::from_str::<ron::Value>(&src)
            .unwrap_or_else(|e| panic!("ron rejects {}: {e}", f.display()));
    }
}

#[test]
fn syntax_errors_are_rejected_by_both() {
    for bad in [
        "Tree(root: Sequence(memory: true, children: [Hold)",
        "Tree(root: Hold",
        "Tree(root: WaitGesture(gesture: fist, name: \"abc))",
        "Tree(root: Hold(duration_s: 1.0 2.0))",
        "Tree(root: Hold(duration_s: 1.0)) trailing",
        "Tree(root: Hold(: 1.0))",
        "Tree(blackboard: {\"a\" Bool}, root: Hold)",
        "Tree(root: Hold /* unterminated comment )",
        "Tree(root: Hold(duration_s: 1.0,,))",
    ] {
        assert!(ron_reader::parse(bad).is_err(), "reader accepts {bad}");
        assert!(
            ron::from_str::<ron::Value>(bad).is_err(),
            "ron accepts {bad}"
        );
    }
}

#[derive(serde::Deserialize)]
#[allow(dead_code)]
struct Name {
    a: f64,
    b: i64,
    c: String,
    d: Vec<i64>,
    e: std::collections::BTreeMap<String, (f64, i64)>,
    f: bool,
}

#[test]
fn numbers_strings_and_comments_read_as_ron_reads_them() {
    use ron_reader::Val;
    let src = r#"Name( a: -1.5e-3, b: 42, c: "x\"y\n", d: [1, 2,], /* c /* nested */ */ e: {"k": (1.0, 2)}, f: true, )"#;
    let ours = ron_reader::parse(src).unwrap();
    let theirs: Name = ron::from_str(src).unwrap();
    let Val::Struct(name, fields) = ours.value else {
        panic!()
    };
    assert_eq!(name, "Name");
    let get = |n: &str| {
        fields
            .iter()
            .find(|f| f.name == n)
            .unwrap()
            .value
            .value
            .clone()
    };
    assert_eq!(get("a"), Val::Float(theirs.a));
    assert_eq!(get("b"), Val::Int(theirs.b));
    assert_eq!(get("c"), Val::Str(theirs.c.clone()));
    let Val::List(d) = get("d") else { panic!() };
    assert_eq!(
        d.iter().map(|x| x.value.clone()).collect::<Vec<_>>(),
        theirs.d.iter().map(|x| Val::Int(*x)).collect::<Vec<_>>()
    );
    let Val::Map(e) = get("e") else { panic!() };
    assert_eq!(e[0].0.value, Val::Str("k".into()));
    let Val::Tuple(t) = &e[0].1.value else {
        panic!()
    };
    assert_eq!(
        (t[0].value.clone(), t[1].value.clone()),
        (Val::Float(theirs.e["k"].0), Val::Int(theirs.e["k"].1))
    );
    assert_eq!(get("f"), Val::Bool(theirs.f));
}
