//! The table of leaves (`LEAVES` in `lib.rs`) and the one naming pattern: the leaf called
//! `CamelName` lives in `src/camel_name.rs`, which exports its entry as `pub const LEAF: Leaf`;
//! every file that exports a `LEAF` is in the table, once; each contract's outcomes are the
//! manifest's.

use mocaman_behaviours::LEAVES;
use std::collections::BTreeSet;
use std::path::Path;

fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.extend(ch.to_lowercase());
    }
    out
}

#[test]
fn each_leaf_is_one_file_named_after_it_and_listed_once() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut listed = BTreeSet::new();
    for l in LEAVES {
        let file = format!("{}.rs", snake(l.manifest.name));
        assert!(listed.insert(file.clone()), "{file} is listed twice");
        let text = std::fs::read_to_string(src.join(&file))
            .unwrap_or_else(|e| panic!("leaf {}: no src/{file}: {e}", l.manifest.name));
        assert!(
            text.contains("pub const LEAF: Leaf = Leaf {")
                && text.contains(&format!("name: \"{}\",", l.manifest.name)),
            "src/{file} does not export the entry of {} as `pub const LEAF`",
            l.manifest.name
        );
    }
    let mut exporting = BTreeSet::new();
    for e in std::fs::read_dir(&src).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let text = std::fs::read_to_string(e.path()).unwrap_or_default();
        if text.contains("pub const LEAF: Leaf") {
            exporting.insert(name);
        }
    }
    assert_eq!(exporting, listed, "files exporting a LEAF vs the table");
}

#[test]
fn each_contract_has_the_outcomes_of_its_manifest() {
    for l in LEAVES {
        let (m, c) = (&l.manifest, &l.contract);
        assert_eq!(
            !c.success.is_empty(),
            m.outcomes.success,
            "{}: the contract's success against the manifest's",
            m.name
        );
        assert_eq!(
            !c.failure.is_empty(),
            m.outcomes.failure,
            "{}: the contract's failure against the manifest's",
            m.name
        );
    }
}

#[test]
fn lookups_read_the_table() {
    for l in LEAVES {
        let name = l.manifest.name;
        assert_eq!(mocaman_behaviours::leaf(name).unwrap().manifest, l.manifest);
        assert_eq!(mocaman_behaviours::contract_of(name), Some(&l.contract));
    }
    assert!(mocaman_behaviours::leaf("NoSuchLeaf").is_none());
    let names: Vec<&str> = mocaman_behaviours::MANIFESTS
        .iter()
        .map(|m| m.name)
        .collect();
    let table: Vec<&str> = LEAVES.iter().map(|l| l.manifest.name).collect();
    assert_eq!(names, table);
}
