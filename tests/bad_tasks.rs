//! Malformed task files: each gives a clear diagnostic at the right place, and never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_behaviours::Registry;
use mocaman_tree::{Diagnostic, load_file, load_str};
use std::path::Path;

fn fixtures() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tasks"))
}

fn diags(src: &str) -> Vec<Diagnostic> {
    match load_str("t.ron", src, fixtures(), &Registry) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(d) => d,
    }
}

/// The file has an error at `line:col` whose message or help contains `needle`.
fn expect(src: &str, line: u32, col: u32, needle: &str) {
    let ds = diags(src);
    let hit = ds.iter().find(|d| {
        let text = format!(
            "{} {} {}",
            d.message,
            d.help.clone().unwrap_or_default(),
            d.note.clone().unwrap_or_default()
        );
        d.pos.line == line && d.pos.col == col && text.contains(needle)
    });
    let all: Vec<String> = ds.iter().map(|d| d.to_string()).collect();
    assert!(
        hit.is_some(),
        "wanted {line}:{col} `{needle}` in:\n{}",
        all.join("\n\n")
    );
    // Every diagnostic renders with its location and the quoted source line.
    for d in &ds {
        let r = d.to_string();
        assert!(
            r.starts_with(&format!("{}:{}:{}: error: ", d.file, d.pos.line, d.pos.col)),
            "{r}"
        );
        assert!(r.contains(&d.source_line), "{r}");
    }
}

fn tree(root: &str) -> String {
    format!(
        "Tree(\n  name: \"t\",\n  blackboard: {{\"wrist\": Pose(external: \"human_wrist\"), \"flag\": Bool}},\n  root: {root},\n)\n"
    )
}

#[test]
fn syntax_errors() {
    expect(
        "Tree(root: Sequence(memory: true, children: [Hold)",
        1,
        50,
        "expected `,` or `]`",
    );
    expect(
        "Tree(root: WaitGesture(gesture: fist, name: \"abc))",
        1,
        45,
        "unterminated string",
    );
    expect(
        "Tree(root: Hold(duration_s: 3s))",
        1,
        29,
        "units go in the parameter name",
    );
    expect(
        "Tree(root: Hold(duration_s: 1.0, duration_s: 2.0))",
        1,
        34,
        "given twice",
    );
    expect("Tree(root: Hold(duration_s: inf))", 1, 29, "finite");
    expect("Tree(root: Hold) trailing", 1, 18, "unexpected text");
}

#[test]
fn structure_errors() {
    expect(
        "Sequence(memory: true, children: [Hold])",
        1,
        1,
        "a task file is one `Tree(...)`",
    );
    expect("Tree(name: \"x\")", 1, 1, "needs a `root`");
    expect("Tree(roots: Hold)", 1, 6, "did you mean `root`");
    expect("[1, 2]", 1, 1, "found a list");
    expect(
        &tree("Sequence(memory: true, children: [3])"),
        4,
        43,
        "expected a node",
    );
}

#[test]
fn unknown_nodes_and_fields() {
    expect(
        &tree("Aproach(target: \"wrist\")"),
        4,
        9,
        "did you mean `Approach`",
    );
    expect(
        &tree("Selector(memory: true, children: [Hold])"),
        4,
        9,
        "Fallback(memory",
    );
    expect(
        &tree("ReactiveSequence(children: [Hold])"),
        4,
        9,
        "Sequence(memory: false",
    );
    expect(
        &tree("Approach(target: \"wrist\", max_speed: 0.2)"),
        4,
        35,
        "did you mean `max_speed_m_per_s`",
    );
    expect(
        &tree("Timeout(timeout_ms: 500, child: Hold)"),
        4,
        17,
        "write `timeout_s: 0.5`",
    );
    expect(
        &tree("Approach(target: \"wrist\", max_speed_mm_per_s: 300)"),
        4,
        35,
        "write `max_speed_m_per_s: 0.3`",
    );
    expect(
        &tree("Grasp(stiffness_z_n_per_mm: 1.8)"),
        4,
        15,
        "write `stiffness_z_n_per_m: 1800.0`",
    );
}

#[test]
fn parameter_errors() {
    expect(
        &tree("Approach(target: \"wrist\", max_speed_m_per_s: \"fast\")"),
        4,
        54,
        "takes a number (m/s), found a string",
    );
    expect(
        &tree("Grasp(stiffness_z_n_per_m: 9000.0)"),
        4,
        36,
        "out of range [0, 3000] N/m",
    );
    expect(
        &tree("Approach(target: \"wrist\", max_speed_m_per_s: 0.0)"),
        4,
        54,
        "out of range",
    );
    expect(
        &tree("Conjoined(on_unclamp: success)"),
        4,
        9,
        "needs parameter `priority`",
    );
    expect(
        &tree("Conjoined(priority: middle)"),
        4,
        29,
        "not a value of `priority`",
    );
    expect(
        &tree("WaitGesture(gesture: \"fist\")"),
        4,
        30,
        "without quotes",
    );
    expect(
        &tree("WaitGesture(gesture: fsit)"),
        4,
        30,
        "did you mean `fist`",
    );
    expect(
        &tree("SetBool(key: \"flag\", value: 1)"),
        4,
        37,
        "takes `true` or `false`",
    );
    expect(
        &tree("Script(statuses: [Running, Sucess])"),
        4,
        36,
        "did you mean `Success`",
    );
    expect(&tree("Script(statuses: [])"), 4, 26, "non-empty list");
    expect(
        &tree("Script(statuses: [Success], halt_ticks: 99)"),
        4,
        49,
        "out of range [0, 20]",
    );
}

#[test]
fn control_node_errors() {
    expect(&tree("Sequence(children: [Hold])"), 4, 9, "needs `memory`");
    expect(
        &tree("Sequence(memory: 1, children: [Hold])"),
        4,
        26,
        "takes `true` or `false`",
    );
    expect(
        &tree("Fallback(memory: true, children: [])"),
        4,
        42,
        "has no children",
    );
    expect(
        &tree("Sequence(memory: true, children: Hold)"),
        4,
        42,
        "takes a list",
    );
    expect(
        &tree("Inverter(children: [Hold])"),
        4,
        9,
        "takes one `child`, not `children`",
    );
    expect(&tree("ForceSuccess()"), 4, 9, "needs `child`");
    expect(
        &tree("Retry(attempts: 0, child: Hold)"),
        4,
        25,
        "out of range [1, 1000000]",
    );
    expect(
        &tree("Retry(attempts: 1.5, child: Hold)"),
        4,
        9,
        "whole number",
    );
    expect(
        &tree("Repeat(times: \"forever\", child: Hold)"),
        4,
        23,
        "`Forever`",
    );
    expect(
        &tree("Timeout(timeout_s: -1.0, child: Hold)"),
        4,
        28,
        "out of range",
    );
    expect(
        &tree("Parallel(children: [Hold, Hold])"),
        4,
        9,
        "needs `policy`",
    );
    expect(
        &tree("Parallel(policy: SuccessOnAny, children: [Hold])"),
        4,
        26,
        "did you mean `SuccessOnAll` or `SuccessOnOne`",
    );
    expect(
        &tree("Parallel(policy: Threshold(success: 3, failure: 1), children: [Hold, Hold])"),
        4,
        45,
        "must be in [1, 2]",
    );
    expect(
        &tree("Parallel(policy: SuccessOnOne, synchronise: true, children: [Hold])"),
        4,
        53,
        "applies to `SuccessOnAll` only",
    );
    expect(
        &tree("Guard(condition: Hold, child: Hold)"),
        4,
        26,
        "must complete in one tick",
    );
    expect(
        &tree("Guard(condition: Retry(attempts: 2, child: IsConjoined), child: Hold)"),
        4,
        26,
        "must complete in one tick",
    );
}

#[test]
fn blackboard_errors() {
    expect(
        &tree("Approach(target: \"wirst\")"),
        4,
        26,
        "did you mean `wrist`",
    );
    expect(
        &tree("Approach(target: \"flag\")"),
        4,
        26,
        "takes a Pose, but key `flag` is a Bool",
    );
    expect(
        &tree("Approach(max_speed_m_per_s: 0.2)"),
        4,
        9,
        "needs port `target`",
    );
    expect(
        &tree("Approach(target: wrist)"),
        4,
        26,
        "takes a blackboard key name",
    );
    expect(
        &tree(
            "Sequence(memory: true, children: [CheckBool(key: \"flag\"), SetBool(key: \"flag\", value: true)])",
        ),
        4,
        43,
        "before any leaf writes it",
    );
    expect(
        &tree("CheckBool(key: \"flag\")"),
        4,
        9,
        "which nothing writes",
    );
    expect(
        &tree("RecordPose(pose: \"wrist\")"),
        4,
        26,
        "which the runtime fills",
    );
    expect(
        "Tree(blackboard: {\"p\": Posse}, root: Hold)",
        1,
        24,
        "did you mean `Pose`",
    );
    expect(
        "Tree(blackboard: {\"p\": Bool(init: 3)}, root: Hold)",
        1,
        35,
        "a Bool value is `true` or `false`",
    );
    expect(
        "Tree(blackboard: {\"p\": Pose(external: \"human_wirst\")}, root: Hold)",
        1,
        39,
        "did you mean `human_wrist`",
    );
    expect(
        "Tree(blackboard: {\"p\": Bool, \"p\": Int}, root: Hold)",
        1,
        30,
        "blackboard key `p` given twice",
    );
    expect(
        "Tree(blackboard: {\"p\": Pose(init: Pose(xyz_mm: (1, 2, 3), rpy_rad: (0, 0, 0)))}, root: Hold)",
        1,
        40,
        "write `xyz_m`",
    );
}

#[test]
fn subtree_errors() {
    let at = |s: &str| tree(&format!("Sequence(memory: true, children: [{s}])"));
    expect(&at("Subtree(file: \"missing.ron\")"), 4, 57, "cannot read");
    expect(
        &at("Subtree(file: \"cycle_a.ron\")"),
        1,
        77,
        "subtree include cycle: cycle_a.ron -> cycle_b.ron -> cycle_a.ron",
    );
    expect(
        &at(
            "Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": 1.0, \"speed\": 0.1}, remap: {\"target\": \"wrist\"})",
        ),
        4,
        95,
        "did you mean `speed_m_per_s`",
    );
    expect(
        &at(
            "Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": true}, remap: {\"target\": \"wrist\"})",
        ),
        4,
        90,
        "parameter `hold_s` is a Float",
    );
    expect(
        &at(
            "Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": 1.0}, remap: {\"target\": \"wrsit\"})",
        ),
        4,
        114,
        "did you mean `wrist`",
    );
    expect(
        &at(
            "Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": 1.0}, remap: {\"target\": \"flag\"})",
        ),
        4,
        104,
        "the subtree's key is a Pose, the outer key a Bool",
    );
    expect(
        &at("Subtree(file: \"sub_ok.ron\", remap: {\"target\": \"wrist\"})"),
        4,
        57,
        "`hold_s` has no default",
    );
    expect(
        &at("Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": 1.0})"),
        7,
        9,
        "which nothing writes",
    );
    expect(
        &tree("Hold(duration_s: Param(\"hold_s\"))"),
        4,
        26,
        "no parameter `hold_s`",
    );
}

#[test]
fn every_error_is_reported_not_only_the_first() {
    let ds = diags(&tree(
        "Sequence(memory: true, children: [Aproach(target: \"wrist\"), Grasp(stiffness_z_n_per_m: -1.0), Hold(duration: 1.0)])",
    ));
    assert_eq!(ds.len(), 3, "{ds:#?}");
    assert!(
        ds[0].message.contains("Aproach")
            && ds[1].message.contains("out of range")
            && ds[2].message.contains("duration")
    );
}

#[test]
fn hostile_inputs_give_errors_not_panics() {
    // 10,000-deep nesting.
    let deep = format!(
        "Tree(root: {}Hold{})",
        "Inverter(child: ".repeat(10_000),
        ")".repeat(10_000)
    );
    let ds = diags(&deep);
    assert!(
        ds[0].message.contains("nesting deeper than 128"),
        "{}",
        ds[0]
    );
    // A 10 MB file.
    let big = format!("Tree(root: Hold)\n//{}\n", "x".repeat(10_000_000));
    let ds = diags(&big);
    assert!(ds[0].message.contains("10.0 MB"), "{}", ds[0]);
    // Not UTF-8, and a missing file, through load_file.
    let dir = std::env::temp_dir().join(format!("mocaman-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("bin.ron");
    std::fs::write(&bin, [b'T', b'r', 0xff, 0xfe]).unwrap();
    let ds = load_file(&bin, &Registry).unwrap_err();
    assert!(ds[0].message.contains("not UTF-8"), "{}", ds[0]);
    let ds = load_file(&dir.join("nope.ron"), &Registry).unwrap_err();
    assert!(ds[0].message.contains("cannot read"), "{}", ds[0]);
    std::fs::remove_dir_all(&dir).ok();
    // Every prefix of a shipped task: an error or a tree, never a panic.
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tasks/co_carry.ron"))
        .unwrap();
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tasks"));
    for cut in (0..src.len()).step_by(7) {
        if src.is_char_boundary(cut) {
            let _ = load_str("cut.ron", &src[..cut], dir, &Registry);
        }
    }
}

#[test]
fn a_good_subtree_loads() {
    let t = tree(
        "Sequence(memory: true, children: [Subtree(file: \"sub_ok.ron\", params: {\"hold_s\": 1.5}, remap: {\"target\": \"wrist\"})])",
    );
    let spec = load_str("t.ron", &t, fixtures(), &Registry).unwrap();
    // The remapped key is shared, the unmapped one private to the include.
    assert!(spec.key("wrist").is_some());
    assert!(spec.keys.iter().any(|k| k.name == "sub_ok#1/flag"));
    let approach = spec
        .leaves
        .iter()
        .find(|l| l.manifest.name == "Approach")
        .unwrap();
    assert_eq!(approach.float("max_speed_m_per_s"), Some(0.2));
    assert_eq!(approach.port("target"), spec.key("wrist"));
    let hold = spec
        .leaves
        .iter()
        .find(|l| l.manifest.name == "Hold")
        .unwrap();
    assert_eq!(hold.float("duration_s"), Some(1.5));
}
