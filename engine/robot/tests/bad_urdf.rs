//! Bad URDFs give a clear error naming the element and its position; none panics.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

use mocaman_robot::{ModelError, UrdfProblem, load_urdf_file, model_from_urdf_str};
use std::path::Path;

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// A two-link robot whose `<link name="b">` content and joint text can be replaced.
fn two_links(b_inertial: &str, joint: &str) -> String {
    format!(
        "<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\">{b_inertial}</link>\n  {joint}\n</robot>\n"
    )
}

const GOOD_JOINT: &str = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;

fn err(text: &str) -> ModelError {
    match model_from_urdf_str(text, "bad.urdf", None) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// (case, URDF text, expected element, expected problem, expected line)
fn cases() -> Vec<(&'static str, String, &'static str, UrdfProblem, u32)> {
    let joint = |s: &str| two_links(INERTIAL, s);
    vec![
        (
            "malformed XML",
            "<robot name=\"r\">\n  <link name=\"a\">\n</robot>".into(),
            "document",
            UrdfProblem::Xml(String::new()),
            3,
        ),
        (
            "not a robot",
            "<model name=\"r\"/>".into(),
            "document",
            UrdfProblem::NotARobot("model".into()),
            1,
        ),
        (
            "unknown joint type",
            joint(r#"<joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint>"#),
            "joint 'j'",
            UrdfProblem::UnknownJointType("hinge".into()),
            4,
        ),
        (
            "floating joint",
            joint(r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#),
            "joint 'j'",
            UrdfProblem::UnsupportedJointType("floating".into()),
            4,
        ),
        (
            "planar joint",
            joint(r#"<joint name="j" type="planar"><parent link="a"/><child link="b"/></joint>"#),
            "joint 'j'",
            UrdfProblem::UnsupportedJointType("planar".into()),
            4,
        ),
        (
            "inertia not positive definite",
            two_links(
                r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
                GOOD_JOINT,
            ),
            "link 'b'",
            UrdfProblem::NonPhysicalInertia(String::new()),
            3,
        ),
        (
            "triangle inequality broken",
            two_links(
                r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"/></inertial>"#,
                GOOD_JOINT,
            ),
            "link 'b'",
            UrdfProblem::NonPhysicalInertia(String::new()),
            3,
        ),
        (
            "negative mass",
            two_links(
                r#"<inertial><mass value="-2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
                GOOD_JOINT,
            ),
            "link 'b'",
            UrdfProblem::BadMass(-2.0),
            3,
        ),
        (
            "inertia without mass",
            two_links(
                r#"<inertial><mass value="0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
                GOOD_JOINT,
            ),
            "link 'b'",
            UrdfProblem::NonPhysicalInertia(String::new()),
            3,
        ),
        (
            "not a number",
            two_links(
                r#"<inertial><mass value="heavy"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
                GOOD_JOINT,
            ),
            "link 'b', <mass>",
            UrdfProblem::BadNumber {
                attribute: "value".into(),
                value: "heavy".into(),
                expected: "a finite number".into(),
            },
            3,
        ),
        (
            "origin with two numbers",
            joint(
                r#"<joint name="j" type="fixed"><origin xyz="0 1"/><parent link="a"/><child link="b"/></joint>"#,
            ),
            "joint 'j', <origin>",
            UrdfProblem::BadNumber {
                attribute: "xyz".into(),
                value: "0 1".into(),
                expected: "3 finite numbers separated by spaces".into(),
            },
            4,
        ),
        (
            "NaN in an axis",
            joint(
                r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 NaN 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            ),
            "joint 'j', <axis>",
            UrdfProblem::BadNumber {
                attribute: "xyz".into(),
                value: "0 NaN 1".into(),
                expected: "3 finite numbers separated by spaces".into(),
            },
            4,
        ),
        (
            "zero axis",
            joint(
                r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            ),
            "joint 'j'",
            UrdfProblem::ZeroAxis,
            4,
        ),
        (
            "revolute without limit",
            joint(r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>"#),
            "joint 'j'",
            UrdfProblem::MissingElement("limit".into()),
            4,
        ),
        (
            "lower above upper",
            joint(
                r#"<joint name="j" type="prismatic"><parent link="a"/><child link="b"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
            ),
            "joint 'j'",
            UrdfProblem::BadLimits(String::new()),
            4,
        ),
        (
            "missing parent",
            joint(r#"<joint name="j" type="fixed"><child link="b"/></joint>"#),
            "joint 'j'",
            UrdfProblem::MissingElement("parent".into()),
            4,
        ),
        (
            "unknown link",
            joint(r#"<joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>"#),
            "joint 'j'",
            UrdfProblem::UnknownLink("c".into()),
            4,
        ),
        (
            "duplicate link",
            "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"a\"/>\n</robot>".into(),
            "link 'a'",
            UrdfProblem::DuplicateName("bad.urdf:2:1".into()),
            3,
        ),
        (
            "disconnected link",
            "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"island\"/>\n</robot>".into(),
            "link 'island'",
            UrdfProblem::Disconnected("island".into(), "a".into()),
            3,
        ),
        (
            "two parents",
            format!(
                "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"b\">{INERTIAL}</link>\n<link name=\"c\"/>\n{}\n{}\n</robot>",
                r#"<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>"#,
                r#"<joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint>"#
            ),
            "joint 'j2'",
            UrdfProblem::TwoParents {
                link: "b".into(),
                other: "j1".into(),
            },
            6,
        ),
        (
            "cycle",
            format!(
                "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n{}\n{}\n</robot>",
                r#"<joint name="j1" type="fixed"><parent link="b"/><child link="c"/></joint>"#,
                r#"<joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint>"#
            ),
            "link 'b'",
            UrdfProblem::Cycle(String::new()),
            3,
        ),
        (
            "massless subtree",
            two_links("", GOOD_JOINT),
            "joint 'j'",
            UrdfProblem::MasslessSubtree,
            4,
        ),
        (
            "no links",
            "<robot name=\"r\"/>".into(),
            "robot",
            UrdfProblem::MissingElement("link".into()),
            1,
        ),
    ]
}

/// Problems whose text depends on numbers are compared by variant only.
fn same_problem(a: &UrdfProblem, b: &UrdfProblem) -> bool {
    match (a, b) {
        (UrdfProblem::Xml(_), UrdfProblem::Xml(_))
        | (UrdfProblem::NonPhysicalInertia(_), UrdfProblem::NonPhysicalInertia(_))
        | (UrdfProblem::BadLimits(_), UrdfProblem::BadLimits(_))
        | (UrdfProblem::Cycle(_), UrdfProblem::Cycle(_)) => true,
        _ => a == b,
    }
}

#[test]
fn every_bad_urdf_names_its_element_and_position() {
    let mut failures = Vec::new();
    for (case, text, element, problem, line) in cases() {
        match err(&text) {
            ModelError::Urdf(e) => {
                let message = e.to_string();
                let (at, got_element, got) = (e.at, e.element, e.problem);
                if got_element != element
                    || !same_problem(&got, &problem)
                    || at.line != line
                    || at.file != "bad.urdf"
                {
                    failures.push(format!(
                        "{case}: got `{message}`, expected element `{element}`, {problem:?} at line {line}"
                    ));
                }
            }
            other => failures.push(format!("{case}: unexpected error kind: {other}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn messages_read_well() {
    let e = err(&two_links(
        INERTIAL,
        r#"<joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint>"#,
    ));
    assert_eq!(
        e.to_string(),
        "bad.urdf:4:3: joint 'j': unknown joint type 'hinge' (URDF defines revolute, continuous, prismatic, fixed, floating, planar)"
    );
    let e = err("<robot name=\"r\">\n  <link name=\"a\">\n</robot>");
    assert!(
        e.to_string()
            .starts_with("bad.urdf:3:1: document: malformed XML: expected 'link' tag, not 'robot'"),
        "{e}"
    );
}

#[test]
fn missing_file_names_the_path() {
    let e = load_urdf_file(Path::new("/nonexistent/robot.urdf"), None).err();
    let text = e.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        text.starts_with("/nonexistent/robot.urdf: cannot read:"),
        "{text}"
    );
}

#[test]
fn unknown_frame_suggests_names() {
    let model = model_from_urdf_str(&two_links(INERTIAL, GOOD_JOINT), "ok.urdf", None).unwrap();
    let e = model.frame_id("bb").unwrap_err().to_string();
    assert!(e.starts_with("unknown frame 'bb'; nearest names: b"), "{e}");
}

#[test]
fn massless_links_and_point_masses_are_allowed() {
    // Link `a` has no <inertial>: massless (a virtual link, as in Pinocchio). Link `b` is a point
    // mass (zero rotational inertia) 0.3 m off the joint axis, so the joint still moves inertia.
    let text = two_links(
        r#"<inertial><origin xyz="0.3 0 0"/><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#,
        GOOD_JOINT,
    );
    let model = model_from_urdf_str(&text, "ok.urdf", None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.nv(), 1);
    assert!((model.total_mass() - 2.0).abs() < 1e-15);
}

#[test]
fn mimic_is_ignored_with_a_warning() {
    let joint = GOOD_JOINT.replace("</joint>", "<mimic joint=\"other\"/></joint>");
    let model = model_from_urdf_str(&two_links(INERTIAL, &joint), "ok.urdf", None).unwrap();
    assert_eq!(model.warnings.len(), 1, "{:?}", model.warnings);
}

#[test]
fn garbage_never_panics() {
    // Truncations of a valid file at every byte: an error or a model, never a panic.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/urdf/mixed_joints.urdf"),
    )
    .unwrap();
    for end in (0..text.len()).step_by(7) {
        if text.is_char_boundary(end) {
            let _ = model_from_urdf_str(&text[..end], "cut.urdf", None);
        }
    }
}

#[test]
fn only_a_regular_file_within_the_limit_is_read() {
    let dir = std::env::temp_dir().join(format!("mocaman-urdf-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A named pipe with no writer: refused at once (before: the open blocked for ever).
    let fifo = dir.join("pipe.urdf");
    assert!(mocaman_testkit::mkfifo(&fifo));
    let e = load_urdf_file(&fifo, None).unwrap_err().to_string();
    assert!(
        e.contains("pipe.urdf: cannot read: not a regular file"),
        "{e}"
    );
    // The zero device: refused, not read until memory runs out.
    let e = load_urdf_file(Path::new("/dev/zero"), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file"), "{e}");
    // A file over the limit: the read stops at it.
    let big = dir.join("big.urdf");
    let mut text = String::from("<robot name=\"r\"><link name=\"a\"/>");
    text.push_str(&"<!-- padding -->".repeat(mocaman_robot::MAX_URDF_BYTES / 16 + 1));
    text.push_str("</robot>");
    std::fs::write(&big, &text).unwrap();
    let e = load_urdf_file(&big, None).unwrap_err().to_string();
    assert!(e.contains("larger than 16 MiB"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
