//! The static check `written_before_read`: a key read by a leaf must be written on every path to
//! the read, across `Fallback` and `Parallel` (the loader's check follows depth-first order only).

use mocaman_behaviours::Registry;
use mocaman_tree::load_str;
use mocaman_verify::checks::written_before_read;
use std::path::Path;

/// The names of the nodes flagged in a tree whose `root` is given, with a key `p` (a pose).
fn flagged(root: &str) -> Vec<String> {
    let src =
        format!(r#"Tree(name: "t", blackboard: {{ "p": Pose(doc: "a pose") }}, root: {root})"#);
    let spec = load_str("t.ron", &src, Path::new("."), &Registry)
        .unwrap_or_else(|d| panic!("{root}: {d:?}"));
    written_before_read::check(&spec)
        .iter()
        .map(|f| spec.node(f.node).name.clone())
        .collect()
}

const RECORD: &str = r#"RecordPose(name: "rec", pose: "p")"#;
const READ: &str = r#"MoveTo(name: "read", target: "p")"#;

#[test]
fn a_write_in_sequence_before_the_read_is_enough() {
    let t = format!(r#"Sequence(name: "s", memory: true, children: [{RECORD}, {READ}])"#);
    assert!(flagged(&t).is_empty());
    // Under a decorator that succeeds only when its child does, too.
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [Timeout(name: "t", timeout_s: 1.0, child: {RECORD}), {READ}])"#
    );
    assert!(flagged(&t).is_empty());
}

#[test]
fn a_write_in_one_fallback_branch_is_not() {
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [
            Fallback(name: "f", memory: true, children: [Hold(name: "h", duration_s: 0.5), {RECORD}]),
            {READ}])"#
    );
    assert_eq!(flagged(&t), vec!["read"]);
    // Written in every branch that can succeed: enough.
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [
            Fallback(name: "f", memory: true, children: [{RECORD}, RecordPose(name: "rec2", pose: "p")]),
            {READ}])"#
    );
    assert!(flagged(&t).is_empty());
}

#[test]
fn a_write_in_a_sibling_parallel_branch_or_under_an_inverter_is_not() {
    let t = format!(r#"Parallel(name: "par", policy: SuccessOnAll, children: [{RECORD}, {READ}])"#);
    assert_eq!(flagged(&t), vec!["read"]);
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [
            Parallel(name: "par", policy: SuccessOnOne, children: [{RECORD}, Hold(name: "h", duration_s: 1.0)]),
            {READ}])"#
    );
    assert_eq!(flagged(&t), vec!["read"]);
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [
            Parallel(name: "par", policy: SuccessOnAll, children: [{RECORD}, Hold(name: "h", duration_s: 1.0)]),
            {READ}])"#
    );
    assert!(flagged(&t).is_empty());
    let t = format!(
        r#"Sequence(name: "s", memory: true, children: [ForceSuccess(name: "fs", child: {RECORD}), {READ}])"#
    );
    assert_eq!(flagged(&t), vec!["read"]);
}
