//! Malformed and implausible scenarios: each refused with its place (file:line:col, the quoted
//! line, the field) and the reason; a byte-order mark accepted; the start checked against the
//! robot's joint limits.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mocaman_sim::Scenario;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scenario with `extra` fields after the worker.
fn scen(human: &str, extra: &str) -> String {
    format!(
        "Scenario(\n    seed: 1,\n    duration_s: 5.0,\n    human: (path: [{human}]),\n{extra})\n"
    )
}

const WRIST: &str = "(t_s: 0.0, xyz_m: (1.1, 0.25, 0.96))";

fn err(text: &str) -> String {
    Scenario::parse("s.ron", text).unwrap_err().to_string()
}

/// The arm's limits from the shipped MOCA description.
fn arm_limits() -> Vec<(String, f64, f64)> {
    let cfg = mocaman_robot::RobotConfig::from_file(&root().join("robots/moca/moca.ron")).unwrap();
    let model = cfg
        .load_model(&root().join("robots/moca/moca.urdf"))
        .unwrap();
    model
        .joints
        .iter()
        .skip(4)
        .map(|j| (j.name.clone(), j.limits.lower, j.limits.upper))
        .collect()
}

#[test]
fn the_shipped_scenarios_pass_every_check() {
    let limits = arm_limits();
    assert_eq!(limits.len(), 7);
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in ["tasks", "tasks/walks"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.to_string_lossy().ends_with(".scenario.ron") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 2, "{files:?}");
    for p in files {
        let f = p.display().to_string();
        let text = std::fs::read_to_string(&p).unwrap();
        let s = Scenario::parse(&f, &text).unwrap_or_else(|e| panic!("{e}"));
        s.check_robot(&f, &text, &limits)
            .unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn errors_are_placed_and_quoted_like_the_task_loaders() {
    // A syntax error: ron's position, and the line quoted with a caret.
    let e = err(&scen(
        WRIST,
        "    gestures: [(t_s: 1.0, gesture: \"fist\"),, ],\n",
    ));
    assert!(e.starts_with("s.ron:5:"), "{e}");
    assert!(e.contains("\n5 |     gestures: [(t_s: 1.0"), "{e}");
    assert!(e.contains("^"), "{e}");
    // A range error: at the value itself, not only the field's name.
    let e = err(&scen(WRIST, "").replace("duration_s: 5.0", "duration_s: -5.0"));
    assert!(
        e.starts_with("s.ron:3:17: `duration_s`: -5 is not in (0, 3600] s"),
        "{e}"
    );
    assert!(
        e.contains("3 |     duration_s: -5.0,\n  |                 ^^^^"),
        "{e}"
    );
    // Inside a list of tuples.
    let e = err(&scen(
        "(t_s: 1.0, xyz_m: (1.1, 0.25, 0.96)), (t_s: 0.5, xyz_m: (1.1, 0.25, 0.96))",
        "",
    ));
    assert!(e.starts_with("s.ron:4:64: `human.path[1].t_s`"), "{e}");
}

#[test]
fn implausible_values_are_refused() {
    // The wrist at 1e300 m ran with exit 0 before.
    let e = err(&scen("(t_s: 0.0, xyz_m: (1e300, 0.25, 0.96))", ""));
    assert!(
        e.contains("`human.path[0].xyz_m[0]`: x = 1e300 m is farther than 100 m"),
        "{e}"
    );
    assert!(e.starts_with("s.ron:4:39:"), "{e}");
    let e = err(&scen("(t_s: 0.0, xyz_m: (1.1, 0.25, -4.0))", ""));
    assert!(e.contains("z = -4 m is outside [0, 3] m"), "{e}");
    // Degrees where radians are meant.
    let e = err(&scen(
        "(t_s: 0.0, xyz_m: (1.1, 0.25, 0.96), rpy_rad: (180.0, 0.0, 0.0))",
        "",
    ));
    assert!(
        e.contains("angles are in radians (degrees? 180 deg is 3.1416 rad)"),
        "{e}"
    );
    // A wrist that would teleport.
    let e = err(&scen(
        "(t_s: 0.0, xyz_m: (1.1, 0.25, 0.96)), (t_s: 0.1, xyz_m: (9.1, 0.25, 0.96))",
        "",
    ));
    assert!(e.contains("80.0 m/s on average"), "{e}");
    // A wrist passing a waypoint at 30 m/s.
    let e = err(&scen(
        "(t_s: 0.0, xyz_m: (1.1, 0.25, 0.96), twist: (30.0, 0, 0, 0, 0, 0))",
        "",
    ));
    assert!(e.contains("`human.path[0].twist`: 30 m/s"), "{e}");
    // Objects, pulls, the sensor's bias, the start.
    for (extra, want) in [
        (
            "    objects: [(name: \"x\", mass_kg: 1.0, size_m: (0.1, 0.1, 0.1), xyz_m: (0.8, -0.2, 1e9))],\n",
            "`objects[0].xyz_m[2]`",
        ),
        (
            "    objects: [(name: \"x\", mass_kg: 0.0, size_m: (0.1, 0.1, 0.1), xyz_m: (0.8, -0.2, 0.7))],\n",
            "`objects[0].mass_kg`",
        ),
        (
            "    pulls: [(t_s: 1.0, duration_s: 1.0, force_n: (5000.0, 0.0, 0.0))],\n",
            "`pulls[0].force_n`: 5000.0 N is more than 1000 N",
        ),
        ("    ft: (bias: (1e6, 0, 0, 0, 0, 0)),\n", "`ft.bias`"),
        (
            "    start: (base: (0.0, 0.0, 90.0)),\n",
            "`start.base[2]`: 90 rad is more than two turns",
        ),
        ("    start: (base: (500.0, 0.0, 0.0)),\n", "`start.base[0]`"),
        (
            "    clamp: [(t_s: 1.0, closed: true, within_m: Some(0.0))],\n",
            "`clamp[0].within_m`: 0 is not in (0, 1] m",
        ),
        (
            "    clamp: [(t_s: 1.0, closed: true, within_m: Some(5.0))],\n",
            "`clamp[0].within_m`: 5 is not in (0, 1] m",
        ),
    ] {
        let e = err(&scen(WRIST, extra));
        assert!(e.contains(want), "{extra}: {e}");
    }
}

#[test]
fn the_start_is_checked_against_the_robots_joint_limits() {
    let limits = arm_limits();
    // panda_joint4 is in [-3.0718, -0.0698] rad: 0.5 is outside.
    let text = scen(
        WRIST,
        "    start: (arm_rad: (0.0, -0.785, 0.0, 0.5, 0.0, 1.571, 0.785)),\n",
    );
    let s = Scenario::parse("s.ron", &text).unwrap();
    let e = s
        .check_robot("s.ron", &text, &limits)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "s.ron:5:41: `start.arm_rad[3]`: 0.5 rad is outside joint `panda_joint4`'s limits"
        ),
        "{e}"
    );
    // Through the command line: exit 2, nothing recorded.
    let dir = std::env::temp_dir().join(format!("mocaman-scen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("s.ron");
    std::fs::write(&p, &text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mocaman"))
        .args(["run", "tasks/co_carry.ron", "--scenario"])
        .arg(&p)
        .arg("--out")
        .arg(dir.join("o"))
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`start.arm_rad[3]`") && err.contains("panda_joint4"),
        "{err}"
    );
    assert!(!dir.join("o").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_byte_order_mark_is_accepted_and_look_alikes_are_named() {
    let text = format!("\u{feff}{}", scen(WRIST, ""));
    Scenario::parse("s.ron", &text).unwrap();
    let dir = std::env::temp_dir().join(format!("mocaman-scen-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.ron"), &text).unwrap();
    Scenario::load(&dir.join("s.ron")).unwrap();
    let e = err(&scen(
        WRIST,
        "    gestures: [(t_s: 1.0, gesture: \u{201C}fist\u{201D})],\n",
    ));
    assert!(e.contains("a typographic double quote, U+201C"), "{e}");
    // A named pipe as the scenario: refused, not waited on.
    let fifo = dir.join("pipe.ron");
    assert!(mocaman_testkit::mkfifo(&fifo));
    let e = Scenario::load(Path::new(&fifo)).unwrap_err().to_string();
    assert!(e.contains("not a regular file (a named pipe)"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
